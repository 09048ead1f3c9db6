# Ingest: one job per capture group (raw files -> frames Parquet), one index per dataset.


rule ingest:
    input:
        group_inputs,
    output:
        LAYOUT.frames("{dataset}", "{group}"),
    log:
        LAYOUT.log("ingest", "{dataset}", "{group}"),
    benchmark:
        LAYOUT.benchmark("ingest", "{dataset}", "{group}")
    conda:
        "../envs/srbp.yaml"
    params:
        spec=lambda wc: jobs.ingest_spec_json(PLAN, wc.dataset),
        code=lambda wc: PLAN.ingest_code(wc.dataset),
    shell:
        "srbp ingest --dataset {wildcards.dataset} --spec {params.spec:q} "
        "--group {wildcards.group} --out {output:q} > {log:q} 2>&1"


rule index:
    input:
        frames_files,
    output:
        LAYOUT.index("{dataset}"),
    log:
        LAYOUT.log("index", "{dataset}"),
    conda:
        "../envs/srbp.yaml"
    params:
        spec=lambda wc: jobs.dataset_spec_json(PLAN, wc.dataset),
        code=lambda wc: PLAN.ingest_code(wc.dataset),
    shell:
        "srbp index --dataset {wildcards.dataset} --spec {params.spec:q} "
        "--frames {input:q} --out {output:q} > {log:q} 2>&1"


rule ingest_all:
    # Target: every dataset's frames and index (the ingest stage alone).
    input:
        [LAYOUT.index(name) for name in PLAN.datasets],
