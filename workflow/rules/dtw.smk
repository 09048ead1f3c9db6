# DTW: one distance matrix per (dataset, representation); tiles are Dask tasks inside the job.
# A reusable copy is kept under results/cache/ so new captures only cost their new pairs.


rule dtw:
    input:
        unpack(dtw_inputs),
    output:
        directory(f"{RESULTS}/dtw/{{dataset}}/{{rep}}"),
    params:
        features=dtw_feature_args,
        scales=dtw_scales,
        window=f"--window {config['dtw']['window']}" if config["dtw"].get("window") else "",
        tile=config["dtw"]["tile_size"],
        cache=lambda wc: f"{RESULTS}/cache/dtw/{wc.dataset}/{wc.rep}",
        scheduler=scheduler_arg(),
        code=DTW_CODE,
    threads: config["threads"]
    log:
        f"{RESULTS}/logs/dtw/{{dataset}}/{{rep}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/dtw/{{dataset}}/{{rep}}.tsv"
    conda:
        "../envs/srbp.yaml"
    shell:
        "srbp dtw {params.features} {params.scales} --name {wildcards.rep} --out {output} "
        "--cache {params.cache} {params.window} --tile-size {params.tile} "
        "--threads {threads} {params.scheduler} > {log} 2>&1"
