# Models: for each evaluated dataset, every evaluation of evaluation.main (and the nested
# selection's winner, `selected`) trained on every labelled sequence (C and the RBF width by
# the same inner CV over the folds) and persisted as data: results/models/<dataset>/<model>/
# (srbp model; srbp query answers with them). Under the dataset's people protocol: SBU's are
# trained on the <representation>.unordered matrices.


rule model:
    input:
        unpack(lambda wc: PLAN.model_inputs(wc.dataset, wc.model)),
    output:
        directory(f"{RESULTS}/models/{{dataset}}/{{model}}"),
    log:
        f"{RESULTS}/logs/models/{{dataset}}/{{model}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/models/{{dataset}}/{{model}}.tsv"
    wildcard_constraints:
        model=MAIN_MODELS,
    conda:
        "../envs/srbp.yaml"
    # one LIBSVM fit at a time (srbp model is single-threaded)
    threads: 1
    params:
        spec=lambda wc: PLAN.model_spec_json(wc.dataset, wc.model),
        options=PLAN.evaluate_options(),
        code=PLAN.code.models,
    shell:
        "srbp model --index {input.index:q} --spec {params.spec} {params.options} "
        "--out {output:q} > {log:q} 2>&1"


rule model_selected:
    # The nested selection's winner (evaluation and classifier chosen in the most outer folds),
    # retrained on every labelled sequence.
    input:
        unpack(lambda wc: PLAN.model_inputs(wc.dataset, "selected")),
    output:
        directory(f"{RESULTS}/models/{{dataset}}/selected"),
    log:
        f"{RESULTS}/logs/models/{{dataset}}/selected.log",
    benchmark:
        f"{RESULTS}/benchmarks/models/{{dataset}}/selected.tsv"
    conda:
        "../envs/srbp.yaml"
    threads: 1
    params:
        spec=lambda wc: PLAN.model_spec_json(wc.dataset, "selected"),
        options=PLAN.evaluate_options(),
        code=PLAN.code.models,
    shell:
        "srbp model --index {input.index:q} --spec {params.spec} --selected "
        "{input.selection:q} {params.options} --out {output:q} > {log:q} 2>&1"


rule models_all:
    # Target: every model of every evaluated dataset.
    input:
        PLAN.model_outputs(),
