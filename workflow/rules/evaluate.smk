# Evaluation: one job per (dataset, evaluation): cross-subject folds and retrieval.


rule evaluate:
    input:
        unpack(eval_inputs),
    output:
        metrics=f"{RESULTS}/eval/{{dataset}}/{{evaluation}}/metrics.json",
        predictions=f"{RESULTS}/eval/{{dataset}}/{{evaluation}}/predictions.parquet",
    params:
        options=eval_options,
        code=EVAL_CODE,
    log:
        f"{RESULTS}/logs/evaluate/{{dataset}}/{{evaluation}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/evaluate/{{dataset}}/{{evaluation}}.tsv"
    conda:
        "../envs/srbp.yaml"
    shell:
        "srbp evaluate --index {input.index} --matrix {input.matrices} "
        "--name {wildcards.evaluation} {params.options} "
        "--out-predictions {output.predictions} --out-metrics {output.metrics} > {log} 2>&1"
