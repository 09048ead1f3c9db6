# Ingest: one job per capture group (raw files -> frames Parquet), one index per dataset.


rule ingest:
    input:
        lambda wc: DATASETS[wc.dataset].group_inputs(wc.group),
    output:
        f"{RESULTS}/frames/{{dataset}}/{{group}}.parquet",
    params:
        spec=ingest_spec_json,
        code=ingest_code,
    log:
        f"{RESULTS}/logs/ingest/{{dataset}}/{{group}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/ingest/{{dataset}}/{{group}}.tsv"
    conda:
        "../envs/srbp.yaml"
    shell:
        "srbp ingest --dataset {wildcards.dataset} --spec {params.spec:q} "
        "--group {wildcards.group} --out {output} > {log} 2>&1"


rule index:
    input:
        lambda wc: frames_files(wc.dataset),
    output:
        f"{RESULTS}/index/{{dataset}}.parquet",
    params:
        spec=dataset_spec_json,
        code=ingest_code,
    log:
        f"{RESULTS}/logs/index/{{dataset}}.log",
    conda:
        "../envs/srbp.yaml"
    shell:
        "srbp index --dataset {wildcards.dataset} --spec {params.spec:q} "
        "--frames {input} --out {output} > {log} 2>&1"


rule ingest_all:
    # Target: every dataset's frames and index (the ingest stage alone).
    input:
        [f"{RESULTS}/index/{name}.parquet" for name in DATASETS],
