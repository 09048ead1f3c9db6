# Features: one job per (dataset, capture group, feature set); Dask inside the job.


rule features:
    input:
        f"{RESULTS}/frames/{{dataset}}/{{group}}.parquet",
    output:
        f"{RESULTS}/features/{{dataset}}/{{fset}}/{{group}}.parquet",
    params:
        spec=lambda wc: json.dumps(FEATURES[wc.fset], sort_keys=True),
        code=lambda wc: FEATURE_CODE[FEATURES[wc.fset]["kind"]],
        scheduler=scheduler_arg(),
    threads: config["threads"]
    log:
        f"{RESULTS}/logs/features/{{dataset}}/{{fset}}/{{group}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/features/{{dataset}}/{{fset}}/{{group}}.tsv"
    conda:
        "../envs/srbp.yaml"
    shell:
        "srbp features --frames {input} --out {output} --name {wildcards.fset} "
        "--spec {params.spec:q} --threads {threads} {params.scheduler} > {log} 2>&1"
