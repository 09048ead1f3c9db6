# Ingest: one job per capture group (raw files -> frames Parquet), one index per dataset. A
# group whose capture cannot be read is quarantined (srbp.quarantine): its job writes the
# group's quarantine record instead of frames and succeeds, the other groups go on, and the
# index lists it with its one-line error (with the group names the plan refused).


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
        "--group {wildcards.group} --quarantine --out {output:q} > {log:q} 2>&1"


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
        quarantined=lambda wc: jobs.quarantined_args(PLAN, wc.dataset),
        code=lambda wc: PLAN.ingest_code(wc.dataset),
    shell:
        "srbp index --dataset {wildcards.dataset} --spec {params.spec:q} "
        "--frames {input:q} {params.quarantined} --out {output:q} > {log:q} 2>&1"


rule ingest_all:
    # Target: every dataset's frames and index (the ingest stage alone).
    input:
        [LAYOUT.index(name) for name in PLAN.datasets],
