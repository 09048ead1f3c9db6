# Evaluation: cross-subject folds and retrieval. A step-sweep point is its own job (rule
# evaluate); the C and window sweeps run one job per (dataset, sweep point) over every main
# representation (evaluate_sweep); the other evaluations run in two jobs per dataset, one for
# the representations and one for the combinations (evaluate_representations,
# evaluate_combinations). Each job is one
# `srbp evaluate` process: its ~1 s start-up (scikit-learn) outweighs an evaluation's work on
# small datasets.


rule evaluate:
    wildcard_constraints:
        evaluation=SINGLE_EVALUATIONS,
    input:
        unpack(eval_inputs),
    output:
        metrics=f"{RESULTS}/eval/{{dataset}}/{{evaluation}}/metrics.json",
        predictions=f"{RESULTS}/eval/{{dataset}}/{{evaluation}}/predictions.parquet",
    params:
        matrices=eval_matrix_args,
        options=eval_options,
        code=EVAL_CODE,
    log:
        f"{RESULTS}/logs/evaluate/{{dataset}}/{{evaluation}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/evaluate/{{dataset}}/{{evaluation}}.tsv"
    conda:
        "../envs/srbp.yaml"
    shell:
        "srbp evaluate --index {input.index} {params.matrices} "
        "--name {wildcards.evaluation} {params.options} "
        "--out-predictions {output.predictions} --out-metrics {output.metrics} > {log} 2>&1"


if "representations" in BATCHES:

    rule evaluate_representations:
        # Every representation but the step sweep's own points, in one process; C and the
        # RBF width chosen by inner CV.
        input:
            unpack(lambda wc: many_inputs(wc.dataset, BATCHES["representations"])),
        output:
            metrics=batch_outputs("representations", "metrics"),
            predictions=batch_outputs("representations", "predictions"),
        params:
            many=lambda wc: many_json(wc.dataset, BATCHES["representations"]),
            options=_options({}),
            code=EVAL_CODE,
        log:
            f"{RESULTS}/logs/evaluate_representations/{{dataset}}.log",
        benchmark:
            f"{RESULTS}/benchmarks/evaluate_representations/{{dataset}}.tsv"
        conda:
            "../envs/srbp.yaml"
        shell:
            "srbp evaluate --index {input.index} --many {params.many} {params.options} "
            "> {log} 2>&1"


if "combinations" in BATCHES:

    rule evaluate_combinations:
        # Every combination, in one process; C and the RBF width chosen by inner CV.
        input:
            unpack(lambda wc: many_inputs(wc.dataset, BATCHES["combinations"])),
        output:
            metrics=batch_outputs("combinations", "metrics"),
            predictions=batch_outputs("combinations", "predictions"),
        params:
            many=lambda wc: many_json(wc.dataset, BATCHES["combinations"]),
            options=_options({}),
            code=EVAL_CODE,
        log:
            f"{RESULTS}/logs/evaluate_combinations/{{dataset}}.log",
        benchmark:
            f"{RESULTS}/benchmarks/evaluate_combinations/{{dataset}}.tsv"
        conda:
            "../envs/srbp.yaml"
        shell:
            "srbp evaluate --index {input.index} --many {params.many} {params.options} "
            "> {log} 2>&1"


rule evaluate_sweep:
    # One sweep point (a fixed C, or a DTW window) for every representation of evaluation.main,
    # in one process: the point's evaluations share its options, and one interpreter and
    # scikit-learn start-up serves them all. Adding a value to a sweep adds one job; adding a
    # representation to evaluation.main reruns every point (each job covers all of main).
    input:
        unpack(sweep_inputs),
    output:
        metrics=sweep_outputs("metrics"),
        predictions=sweep_outputs("predictions"),
    params:
        many=sweep_many,
        options=sweep_options,
        code=EVAL_CODE,
    log:
        f"{RESULTS}/logs/evaluate_sweep/{{dataset}}/{{point}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/evaluate_sweep/{{dataset}}/{{point}}.tsv"
    conda:
        "../envs/srbp.yaml"
    shell:
        "srbp evaluate --index {input.index} --many {params.many} {params.options} "
        "> {log} 2>&1"


rule select:
    # Nested model selection: per outer fold, the evaluation and classifier with the best
    # inner-CV score on the training folds; its accuracy on that fold is the selection's.
    input:
        lambda wc: [eval_file(wc.dataset, e, "metrics") for e in SELECTION_CANDIDATES],
    output:
        f"{RESULTS}/eval/{{dataset}}/selected.json",
    params:
        code=EVAL_CODE,
    log:
        f"{RESULTS}/logs/select/{{dataset}}.log",
    conda:
        "../envs/srbp.yaml"
    shell:
        "srbp select --metrics {input} --out {output} > {log} 2>&1"


rule eval_all:
    # Target: every evaluation of every dataset (without the report).
    input:
        [eval_file(d, e, "metrics") for d in DATASETS for e in EVALUATIONS],
