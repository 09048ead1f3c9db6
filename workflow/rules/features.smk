# Features: one job per (dataset, feature set) over all capture groups, writing one file per
# group into the job's folder; Dask inside the job. A process per group would cost more than
# the features themselves (see README, "Granularity"), so groups share a job, and a cache keyed
# by each group's frames file, the feature set and the code serves the unchanged groups: a new
# capture group costs only its own features.


rule features:
    input:
        lambda wc: frames_files(wc.dataset),
    output:
        directory(f"{RESULTS}/features/{{dataset}}/{{fset}}"),
    params:
        spec=lambda wc: json.dumps(FEATURES[wc.fset], sort_keys=True),
        outs=lambda wc, output: [f"{output[0]}/{g}.parquet" for g in GROUPS[wc.dataset]],
        cache=lambda wc: f"{RESULTS}/cache/features/{wc.dataset}/{wc.fset}",
        code=lambda wc: FEATURE_CODE[FEATURES[wc.fset]["kind"]],
        scheduler=scheduler_arg(),
    threads: config["threads"]
    log:
        f"{RESULTS}/logs/features/{{dataset}}/{{fset}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/features/{{dataset}}/{{fset}}.tsv"
    conda:
        "../envs/srbp.yaml"
    shell:
        "srbp features --frames {input} --out {params.outs} --name {wildcards.fset} "
        "--spec {params.spec:q} --cache {params.cache} --cache-key {params.code} "
        "--threads {threads} {params.scheduler} > {log} 2>&1"
