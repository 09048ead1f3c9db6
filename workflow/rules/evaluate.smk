# Evaluation: cross-subject folds and retrieval. A step-sweep point is its own job (rule
# evaluate); the C and window sweeps run one job per (dataset, sweep point) over every main
# representation (evaluate_sweep); the other evaluations run in two jobs per dataset, one for
# the representations and one for the combinations (evaluate_representations,
# evaluate_combinations). Each job is one `srbp evaluate` process: its ~1 s start-up
# (scikit-learn) outweighs an evaluation's work on small datasets.


rule evaluate:
    input:
        unpack(eval_inputs),
    output:
        metrics=eval_file("{dataset}", "{evaluation}", "metrics"),
        predictions=eval_file("{dataset}", "{evaluation}", "predictions"),
    log:
        LAYOUT.log("evaluate", "{dataset}", "{evaluation}"),
    benchmark:
        LAYOUT.benchmark("evaluate", "{dataset}", "{evaluation}")
    wildcard_constraints:
        evaluation=SINGLE_EVALUATIONS,
    conda:
        "../envs/srbp.yaml"
    params:
        matrices=lambda wc: jobs.eval_matrix_args(PLAN, wc.dataset, wc.evaluation),
        options=lambda wc: jobs.evaluate_options(PLAN, wc.evaluation),
        code=PLAN.code.evaluate,
    shell:
        "srbp evaluate --index {input.index:q} {params.matrices} "
        "--name {wildcards.evaluation} {params.options} "
        "--out-predictions {output.predictions:q} --out-metrics {output.metrics:q} "
        "> {log:q} 2>&1"


# Every representation but the step sweep's own points (rule evaluate_representations), and
# every combination (evaluate_combinations): one process each, C and the RBF width chosen by
# inner CV.
for _batch in PLAN.batches:

    rule:
        name:
            f"evaluate_{_batch}"
        input:
            unpack(lambda wc, b=_batch: targets.many_inputs(PLAN, wc.dataset, PLAN.batches[b])),
        output:
            metrics=batch_outputs(_batch, "metrics"),
            predictions=batch_outputs(_batch, "predictions"),
        log:
            LAYOUT.log(f"evaluate_{_batch}", "{dataset}"),
        benchmark:
            LAYOUT.benchmark(f"evaluate_{_batch}", "{dataset}")
        conda:
            "../envs/srbp.yaml"
        params:
            many=lambda wc, b=_batch: jobs.many_json(PLAN, wc.dataset, PLAN.batches[b]),
            options=jobs.evaluate_options(PLAN),
            code=PLAN.code.evaluate,
        shell:
            "srbp evaluate --index {input.index:q} --many {params.many} {params.options} "
            "> {log:q} 2>&1"


# One rule per people protocol (evaluate_sweep: people in file order, jd.C0.1; and
# evaluate_sweep_unordered: jd.unordered.C0.1, on datasets that run that protocol).
for _people, _suffix in (("ordered", ""), ("unordered", "_unordered")):
    if not sweep_points(_people):
        continue

    rule:
        # One sweep point (a fixed C, or a DTW window) for every representation of
        # evaluation.main, in one process: the point's evaluations share its options, and one
        # interpreter and scikit-learn start-up serves them all. Adding a value to a sweep adds
        # one job; adding a representation to evaluation.main reruns every point.
        name:
            f"evaluate_sweep{_suffix}"
        input:
            unpack(lambda wc, p=_people: sweep_inputs(wc, p)),
        output:
            metrics=sweep_outputs("metrics", _people),
            predictions=sweep_outputs("predictions", _people),
        log:
            LAYOUT.log(f"evaluate_sweep{_suffix}", "{dataset}", "{point}"),
        benchmark:
            LAYOUT.benchmark(f"evaluate_sweep{_suffix}", "{dataset}", "{point}")
        conda:
            "../envs/srbp.yaml"
        params:
            many=lambda wc, p=_people: jobs.many_json(PLAN, wc.dataset, sweep_points(p)[wc.point]),
            options=lambda wc, p=_people: jobs.evaluate_options(PLAN, sweep_points(p)[wc.point][0]),
            code=PLAN.code.evaluate,
        shell:
            "srbp evaluate --index {input.index:q} --many {params.many} {params.options} "
            "> {log:q} 2>&1"


rule select:
    # Nested model selection: per outer fold, the evaluation and classifier with the best
    # inner-CV score on the training folds; its accuracy on that fold is the selection's.
    input:
        lambda wc: [
            eval_file(wc.dataset, e, "metrics") for e in PLAN.selection_candidates_of(wc.dataset)
        ],
    output:
        targets.selected_file(PLAN, "{dataset}"),
    log:
        LAYOUT.log("select", "{dataset}"),
    conda:
        "../envs/srbp.yaml"
    params:
        code=PLAN.code.evaluate,
    shell:
        "srbp select --metrics {input:q} --out {output:q} > {log:q} 2>&1"


if PLAN.preregistered is not None:

    rule select_preregistered:
        # The honest best figure: nested selection over exactly the pre-registered candidate
        # set (evaluation.preregistered, fixed before its first run), whatever it gives.
        input:
            [eval_file("{dataset}", e, "metrics") for e in PLAN.preregistered["evaluations"]],
        output:
            targets.preregistered_file(PLAN, "{dataset}"),
        log:
            LAYOUT.log("select_preregistered", "{dataset}"),
        conda:
            "../envs/srbp.yaml"
        params:
            classifiers=" ".join(PLAN.preregistered["classifiers"]),
            code=PLAN.code.evaluate,
        shell:
            "srbp select --name selected_preregistered --classifiers {params.classifiers} "
            "--metrics {input:q} --out {output:q} > {log:q} 2>&1"


rule eval_all:
    # Target: every evaluation of every dataset (without the report).
    input:
        [eval_file(d, e, "metrics") for d in PLAN.datasets for e in PLAN.evaluations_of(d)],
