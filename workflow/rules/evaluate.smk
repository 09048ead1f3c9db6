# Evaluation: cross-subject folds and retrieval. One job per (dataset, evaluation), except the
# C and window sweeps: one job per (dataset, sweep point) over every main representation.


rule evaluate:
    wildcard_constraints:
        evaluation=r"[A-Za-z0-9_+]+",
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


rule evaluate_sweep:
    # One sweep point (a fixed C, or a DTW window) for every representation of evaluation.main,
    # in one process: the point's evaluations share its options, and one interpreter and
    # scikit-learn start-up serves them all. Adding a value to a sweep adds one job; adding a
    # representation to evaluation.main reruns every point (each job covers all of main).
    input:
        unpack(sweep_inputs),
    output:
        metrics=sweep_outputs("metrics"),
        predictions=sweep_outputs("predictions"),
    params:
        many=sweep_many,
        options=sweep_options,
        code=EVAL_CODE,
    log:
        f"{RESULTS}/logs/evaluate_sweep/{{dataset}}/{{point}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/evaluate_sweep/{{dataset}}/{{point}}.tsv"
    conda:
        "../envs/srbp.yaml"
    shell:
        "srbp evaluate --index {input.index} --many {params.many} {params.options} "
        "> {log} 2>&1"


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
