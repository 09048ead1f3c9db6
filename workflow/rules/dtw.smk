# DTW: one distance matrix per (dataset, representation); tiles are Dask tasks inside the job.
# A reusable copy is kept under results/cache/ so new captures only cost their new pairs.


rule dtw:
    input:
        unpack(dtw_inputs),
    output:
        directory(f"{RESULTS}/dtw/{{dataset}}/{{matrix}}"),
    log:
        f"{RESULTS}/logs/dtw/{{dataset}}/{{matrix}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/dtw/{{dataset}}/{{matrix}}.tsv"
    conda:
        "../envs/srbp.yaml"
    threads: PLAN.threads
    params:
        features=lambda wc: PLAN.dtw_feature_args(wc.dataset, wc.matrix),
        options=lambda wc: PLAN.dtw_options(wc.matrix, wc.dataset),
        tile=PLAN.dtw_tile_size,
        cache=lambda wc: f"{RESULTS}/cache/dtw/{wc.dataset}/{wc.matrix}",
        scheduler=PLAN.scheduler_arg(),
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
        index=f"{RESULTS}/index/{{dataset}}.parquet",
    output:
        directory(f"{RESULTS}/dtw_folds/{{dataset}}/{{matrix}}"),
    log:
        f"{RESULTS}/logs/dtw_folds/{{dataset}}/{{matrix}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/dtw_folds/{{dataset}}/{{matrix}}.tsv"
    conda:
        "../envs/srbp.yaml"
    threads: PLAN.threads
    params:
        features=lambda wc: PLAN.dtw_feature_args(wc.dataset, wc.matrix),
        options=lambda wc: PLAN.dtw_options(wc.matrix, wc.dataset),
        tile=PLAN.dtw_tile_size,
        scheduler=PLAN.scheduler_arg(),
        code=PLAN.code.dtw,
    shell:
        "srbp dtw-folds --index {input.index:q} {params.features} {params.options} "
        "--out {output:q} --tile-size {params.tile} --threads {threads} {params.scheduler} "
        "> {log:q} 2>&1"
