# DTW: one distance matrix per (dataset, representation); tiles are Dask tasks inside the job.
# A reusable copy is kept under results/cache/ so new captures only cost their new pairs.


rule dtw:
    input:
        unpack(dtw_inputs),
    output:
        directory(LAYOUT.matrix("{dataset}", "{matrix}")),
    log:
        LAYOUT.log("dtw", "{dataset}", "{matrix}"),
    benchmark:
        LAYOUT.benchmark("dtw", "{dataset}", "{matrix}")
    conda:
        "../envs/srbp.yaml"
    threads: PLAN.threads
    params:
        features=lambda wc: jobs.dtw_feature_args(PLAN, wc.dataset, wc.matrix),
        options=lambda wc: jobs.dtw_options(PLAN, wc.matrix, wc.dataset),
        tile=PLAN.dtw_tile_size,
        cache=lambda wc: LAYOUT.dtw_cache(wc.dataset, wc.matrix),
        scheduler=jobs.scheduler_arg(PLAN),
        code=PLAN.code.dtw,
    shell:
        "srbp dtw {params.features} {params.options} --out {output:q} "
        "--cache {params.cache:q} --tile-size {params.tile} "
        "--threads {threads} {params.scheduler} > {log:q} 2>&1"


rule dtw_folds:
    # Representations with `weights: train`: one matrix per outer fold, each block weighted to
    # equal variance on that fold's training sequences only.
    input:
        unpack(dtw_inputs),
        index=LAYOUT.index("{dataset}"),
    output:
        directory(LAYOUT.matrix("{dataset}", "{matrix}", foldwise=True)),
    log:
        LAYOUT.log("dtw_folds", "{dataset}", "{matrix}"),
    benchmark:
        LAYOUT.benchmark("dtw_folds", "{dataset}", "{matrix}")
    conda:
        "../envs/srbp.yaml"
    threads: PLAN.threads
    params:
        features=lambda wc: jobs.dtw_feature_args(PLAN, wc.dataset, wc.matrix),
        options=lambda wc: jobs.dtw_options(PLAN, wc.matrix, wc.dataset),
        tile=PLAN.dtw_tile_size,
        scheduler=jobs.scheduler_arg(PLAN),
        code=PLAN.code.dtw,
    shell:
        "srbp dtw-folds --index {input.index:q} {params.features} {params.options} "
        "--out {output:q} --tile-size {params.tile} --threads {threads} {params.scheduler} "
        "> {log:q} 2>&1"
