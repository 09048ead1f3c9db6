# Ingest: one job per capture group (raw files -> frames Parquet), one index per dataset.


rule ingest:
    input:
        group_inputs,
    output:
        f"{RESULTS}/frames/{{dataset}}/{{group}}.parquet",
    log:
        f"{RESULTS}/logs/ingest/{{dataset}}/{{group}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/ingest/{{dataset}}/{{group}}.tsv"
    conda:
        "../envs/srbp.yaml"
    params:
        spec=lambda wc: PLAN.ingest_spec_json(wc.dataset),
        code=lambda wc: PLAN.ingest_code(wc.dataset),
    shell:
        "srbp ingest --dataset {wildcards.dataset} --spec {params.spec:q} "
        "--group {wildcards.group} --out {output:q} > {log:q} 2>&1"


rule index:
    input:
        frames_files,
    output:
        f"{RESULTS}/index/{{dataset}}.parquet",
    log:
        f"{RESULTS}/logs/index/{{dataset}}.log",
    conda:
        "../envs/srbp.yaml"
    params:
        spec=lambda wc: PLAN.dataset_spec_json(wc.dataset),
        code=lambda wc: PLAN.ingest_code(wc.dataset),
    shell:
        "srbp index --dataset {wildcards.dataset} --spec {params.spec:q} "
        "--frames {input:q} --out {output:q} > {log:q} 2>&1"


rule ingest_all:
    # Target: every dataset's frames and index (the ingest stage alone).
    input:
        [PLAN.index_file(name) for name in PLAN.datasets],
