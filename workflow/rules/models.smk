# Models: for each evaluated dataset, every evaluation of evaluation.main (and the nested
# selection's winner, `selected`) trained on every labelled sequence (C and the RBF width by
# the same inner CV over the folds) and persisted as data: results/models/<dataset>/<model>/
# (srbp model; srbp query answers with them). Under the dataset's people protocol: SBU's are
# trained on the <representation>.unordered matrices.


rule model:
    input:
        unpack(lambda wc: targets.model_inputs(PLAN, wc.dataset, wc.model)),
    output:
        directory(LAYOUT.model("{dataset}", "{model}")),
    log:
        LAYOUT.log("models", "{dataset}", "{model}"),
    benchmark:
        LAYOUT.benchmark("models", "{dataset}", "{model}")
    wildcard_constraints:
        model=MAIN_MODELS,
    conda:
        "../envs/srbp.yaml"
    # one LIBSVM fit at a time (srbp model is single-threaded)
    threads: 1
    params:
        spec=lambda wc: jobs.model_spec_json(PLAN, wc.dataset, wc.model),
        options=jobs.evaluate_options(PLAN),
        code=PLAN.code.models,
    shell:
        "srbp model --index {input.index:q} --spec {params.spec} {params.options} "
        "--out {output:q} > {log:q} 2>&1"


rule model_selected:
    # The nested selection's winner (evaluation and classifier chosen in the most outer folds),
    # retrained on every labelled sequence.
    input:
        unpack(lambda wc: targets.model_inputs(PLAN, wc.dataset, "selected")),
    output:
        directory(LAYOUT.model("{dataset}", "selected")),
    log:
        LAYOUT.log("models", "{dataset}", "selected"),
    benchmark:
        LAYOUT.benchmark("models", "{dataset}", "selected")
    conda:
        "../envs/srbp.yaml"
    threads: 1
    params:
        spec=lambda wc: jobs.model_spec_json(PLAN, wc.dataset, "selected"),
        options=jobs.evaluate_options(PLAN),
        code=PLAN.code.models,
    shell:
        "srbp model --index {input.index:q} --spec {params.spec} --selected "
        "{input.selection:q} {params.options} --out {output:q} > {log:q} 2>&1"


rule models_all:
    # Target: every model of every evaluated dataset.
    input:
        targets.model_outputs(PLAN),
