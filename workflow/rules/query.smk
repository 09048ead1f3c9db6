# The inbox: every unlabelled dataset (labelled: false, new captures) answered against each
# labelled library dataset's model: the k nearest library sequences and the predicted class of
# every new capture (srbp query). The answers of the last run are kept under cache/ and reused
# while the library's model is unchanged, so k new captures cost k x N DTW distances.


rule query_inbox:
    input:
        unpack(lambda wc: targets.query_inputs(PLAN, wc.dataset, wc.library)),
    output:
        LAYOUT.answers("{dataset}", "{library}"),
    log:
        LAYOUT.log("query_inbox", "{dataset}", "{library}"),
    benchmark:
        LAYOUT.benchmark("query_inbox", "{dataset}", "{library}")
    wildcard_constraints:
        library="[A-Za-z0-9_]+",
    conda:
        "../envs/srbp.yaml"
    threads: PLAN.threads
    params:
        options=lambda wc: jobs.query_args(PLAN, wc.dataset, wc.library),
        code=PLAN.code.query,
    shell:
        "srbp query --frames {input.frames:q} {params.options} --threads {threads} "
        "--out {output:q} > {log:q} 2>&1"
