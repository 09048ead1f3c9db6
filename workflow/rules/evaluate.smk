# Evaluation: one job per (dataset, evaluation): cross-subject folds and retrieval.


rule evaluate:
    input:
        unpack(eval_inputs),
    output:
        metrics=f"{RESULTS}/eval/{{dataset}}/{{evaluation}}/metrics.json",
        predictions=f"{RESULTS}/eval/{{dataset}}/{{evaluation}}/predictions.parquet",
    params:
        matrices=eval_matrix_args,
        options=eval_options,
        code=EVAL_CODE,
    log:
        f"{RESULTS}/logs/evaluate/{{dataset}}/{{evaluation}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/evaluate/{{dataset}}/{{evaluation}}.tsv"
    conda:
        "../envs/srbp.yaml"
    shell:
        "srbp evaluate --index {input.index} {params.matrices} "
        "--name {wildcards.evaluation} {params.options} "
        "--out-predictions {output.predictions} --out-metrics {output.metrics} > {log} 2>&1"


rule select:
    # Nested model selection: per outer fold, the evaluation and classifier with the best
    # inner-CV score on the training folds; its accuracy on that fold is the selection's.
    input:
        lambda wc: [eval_file(wc.dataset, e, "metrics") for e in SELECTION_CANDIDATES],
    output:
        f"{RESULTS}/eval/{{dataset}}/selected.json",
    params:
        code=EVAL_CODE,
    log:
        f"{RESULTS}/logs/select/{{dataset}}.log",
    conda:
        "../envs/srbp.yaml"
    shell:
        "srbp select --metrics {input} --out {output} > {log} 2>&1"


rule eval_all:
    # Target: every evaluation of every dataset (without the report).
    input:
        [eval_file(d, e, "metrics") for d in DATASETS for e in EVALUATIONS],
