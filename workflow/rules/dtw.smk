# DTW: one distance matrix per (dataset, representation); tiles are Dask tasks inside the job.
# A reusable copy is kept under results/cache/ so new captures only cost their new pairs.


def _dtw_inputs(wildcards):
    return {
        f"block{k}": feature_files(wildcards.dataset, fset)
        for k, fset in enumerate(REPRESENTATIONS[wildcards.rep]["features"])
    }


def _dtw_feature_args(wildcards, input):
    return " ".join(
        "--features " + " ".join(input[f"block{k}"])
        for k in range(len(REPRESENTATIONS[wildcards.rep]["features"]))
    )


def _dtw_scales(wildcards):
    scales = REPRESENTATIONS[wildcards.rep].get("scales")
    return "--scales " + " ".join(str(s) for s in scales) if scales else ""


rule dtw:
    input:
        unpack(_dtw_inputs),
    output:
        directory(f"{RESULTS}/dtw/{{dataset}}/{{rep}}"),
    params:
        features=_dtw_feature_args,
        scales=_dtw_scales,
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
