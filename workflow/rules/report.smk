# Report: Table 1, confusion matrices, Figure 2 (step sweep), Figure 3 (similarity), summary.


rule figure3:
    # Figure 3 needs features and matrices only: drawn while the evaluations run.
    input:
        **targets.figure3_inputs(PLAN),
    output:
        **{
            f"figure3_{kind}_{rep}": report_figure(
                LAYOUT.report(f"figure3_{kind}_{rep}.png"),
                "figure3",
                "Figure 3",
                subcategory=kind,
            )
            for kind in ("pose", "sequence")
            for rep in PLAN.figure3.names
        },
        ratios=targets.figure3_ratios(PLAN),
        table=LAYOUT.report("figure3_ratios.csv"),
    log:
        LAYOUT.log("figure3", "figure3"),
    benchmark:
        LAYOUT.benchmark("figure3", "figure3")
    conda:
        "../envs/srbp.yaml"
    params:
        figure3=jobs.figure3_args(PLAN),
        out=lambda wc, output: os.path.dirname(output.ratios),
        code=PLAN.code.report,
    shell:
        "srbp figure3 {params.figure3} --out {params.out:q} > {log:q} 2>&1"


rule report:
    input:
        **targets.report_inputs(PLAN),
        notes=NOTES,
    output:
        # Figure 2 exists only when the step sweep has points (on an evaluated dataset)
        **(
            {
                "figure2": report_figure(
                    LAYOUT.report("figure2_accuracy_vs_step.png"), "figure2", "Figure 2"
                )
            }
            if targets.report_inputs(PLAN)["sweep"]
            else {}
        ),
        **(
            {
                "sweeps": report(
                    LAYOUT.report("sweeps.md"),
                    caption="../report/sweeps.rst",
                    category="Sweeps",
                )
            }
            if targets.report_inputs(PLAN)["param_sweep"]
            else {}
        ),
        **{
            f"confusion_{d}_{e}": report_figure(
                LAYOUT.report(f"confusion_{d}_{e}.png"),
                "confusion",
                "Confusion matrices",
                subcategory=d,
            )
            for d in PLAN.datasets
            for e in PLAN.confusion_names(d)
        },
        summary=report_figure(LAYOUT.report("summary.md"), "summary", "Summary"),
        table=report_figure(LAYOUT.report("table1.csv"), "table1", "Table 1"),
    log:
        LAYOUT.log("report", "report"),
    benchmark:
        LAYOUT.benchmark("report", "report")
    conda:
        "../envs/srbp.yaml"
    params:
        benchmarks=LAYOUT.benchmarks(),
        out=lambda wc, output: os.path.dirname(output.summary),
        not_evaluated=jobs.not_evaluated_args(PLAN),
        rows=" ".join(shlex.quote(e) for e in PLAN.main),
        code=PLAN.code.report,
    shell:
        "srbp report --metrics {input.metrics:q} --predictions {input.predictions:q} "
        "{params.not_evaluated} --queries {input.queries:q} "
        "--dataset-indexes {input.indexes:q} "
        "--sweep-metrics {input.sweep:q} --param-sweep-metrics {input.param_sweep:q} "
        "--figure3-ratios {input.figure3:q} --benchmarks {params.benchmarks:q} "
        "--notes {input.notes:q} --confusion-rows {params.rows} "
        "--out {params.out:q} --remove-others > {log:q} 2>&1"


onsuccess:
    # The end of the run on the terminal: where the report is, Table 1's main rows and every
    # warning of the job logs (srbp summary); it never fails the run.
    shell(f"srbp summary --results {shlex.quote(str(RESULTS))} || true")
