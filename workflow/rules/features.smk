# Features: one job per (dataset, feature set) over all capture groups, writing one file per
# group into the job's folder; Dask inside the job. A process per group would cost more than
# the features themselves (see docs/pipeline/index.md, "Granularity"), so groups share a job, and a cache keyed
# by each group's frames file, the feature set and the code serves the unchanged groups: a new
# capture group costs only its own features.


rule features:
    input:
        frames_files,
    output:
        directory(LAYOUT.features("{dataset}", "{fset}")),
    log:
        LAYOUT.log("features", "{dataset}", "{fset}"),
    benchmark:
        LAYOUT.benchmark("features", "{dataset}", "{fset}")
    conda:
        "../envs/srbp.yaml"
    threads: PLAN.threads
    params:
        spec=lambda wc: jobs.feature_spec_json(PLAN, wc.fset),
        outs=lambda wc, output: targets.feature_outputs(PLAN, wc.dataset, output[0]),
        cache=lambda wc: LAYOUT.features_cache(wc.dataset, wc.fset),
        code=lambda wc: PLAN.feature_code(wc.fset),
        scheduler=jobs.scheduler_arg(PLAN),
    shell:
        "srbp features --frames {input:q} --out {params.outs:q} --name {wildcards.fset} "
        "--spec {params.spec:q} --cache {params.cache:q} --cache-key {params.code} "
        "--threads {threads} {params.scheduler} > {log:q} 2>&1"
