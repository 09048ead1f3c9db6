# Features: one job per (dataset, feature set) over all capture groups, writing one file per
# group into the job's folder; Dask inside the job. A process per group would cost more than
# the features themselves (see README, "Granularity"), so groups share a job, and a cache keyed
# by each group's frames file, the feature set and the code serves the unchanged groups: a new
# capture group costs only its own features.


rule features:
    input:
        frames_files,
    output:
        directory(f"{RESULTS}/features/{{dataset}}/{{fset}}"),
    log:
        f"{RESULTS}/logs/features/{{dataset}}/{{fset}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/features/{{dataset}}/{{fset}}.tsv"
    conda:
        "../envs/srbp.yaml"
    threads: PLAN.threads
    params:
        spec=lambda wc: PLAN.feature_spec_json(wc.fset),
        outs=lambda wc, output: PLAN.feature_outputs(wc.dataset, output[0]),
        cache=lambda wc: f"{RESULTS}/cache/features/{wc.dataset}/{wc.fset}",
        code=lambda wc: PLAN.feature_code(wc.fset),
        scheduler=PLAN.scheduler_arg(),
    shell:
        "srbp features --frames {input:q} --out {params.outs:q} --name {wildcards.fset} "
        "--spec {params.spec:q} --cache {params.cache:q} --cache-key {params.code} "
        "--threads {threads} {params.scheduler} > {log:q} 2>&1"
