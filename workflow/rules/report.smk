# Report: Table 1, confusion matrices, Figure 2 (step sweep), Figure 3 (similarity), summary.


rule figure3:
    # Figure 3 needs features and matrices only: drawn while the evaluations run.
    input:
        **PLAN.figure3_inputs(),
    output:
        **{
            f"figure3_{kind}_{rep}": report_figure(
                f"{RESULTS}/report/figure3_{kind}_{rep}.png",
                "figure3",
                "Figure 3",
                subcategory=kind,
            )
            for kind in ("pose", "sequence")
            for rep in PLAN.figure3.names
        },
        ratios=PLAN.figure3_ratios,
        table=f"{RESULTS}/report/figure3_ratios.csv",
    log:
        f"{RESULTS}/logs/figure3/figure3.log",
    benchmark:
        f"{RESULTS}/benchmarks/figure3/figure3.tsv"
    conda:
        "../envs/srbp.yaml"
    params:
        figure3=PLAN.figure3_args(),
        out=lambda wc, output: os.path.dirname(output.ratios),
        code=PLAN.code.report,
    shell:
        "srbp figure3 {params.figure3} --out {params.out:q} > {log:q} 2>&1"


rule report:
    input:
        **PLAN.report_inputs(),
        notes=NOTES,
    output:
        # Figure 2 exists only when the step sweep has points (on an evaluated dataset)
        **(
            {
                "figure2": report_figure(
                    f"{RESULTS}/report/figure2_accuracy_vs_step.png", "figure2", "Figure 2"
                )
            }
            if PLAN.report_inputs()["sweep"]
            else {}
        ),
        **(
            {
                "sweeps": report(
                    f"{RESULTS}/report/sweeps.md",
                    caption="../report/sweeps.rst",
                    category="Sweeps",
                )
            }
            if PLAN.report_inputs()["param_sweep"]
            else {}
        ),
        **{
            f"confusion_{d}_{e}": report_figure(
                f"{RESULTS}/report/confusion_{d}_{e}.png",
                "confusion",
                "Confusion matrices",
                subcategory=d,
            )
            for d in PLAN.datasets
            for e in PLAN.confusion_names(d)
        },
        summary=report_figure(f"{RESULTS}/report/summary.md", "summary", "Summary"),
        table=report_figure(f"{RESULTS}/report/table1.csv", "table1", "Table 1"),
    log:
        f"{RESULTS}/logs/report/report.log",
    conda:
        "../envs/srbp.yaml"
    params:
        benchmarks=f"{RESULTS}/benchmarks",
        out=lambda wc, output: os.path.dirname(output.summary),
        not_evaluated=PLAN.not_evaluated_args(),
        code=PLAN.code.report,
    shell:
        "srbp report --metrics {input.metrics:q} --predictions {input.predictions:q} "
        "{params.not_evaluated} --queries {input.queries:q} "
        "--sweep-metrics {input.sweep:q} --param-sweep-metrics {input.param_sweep:q} "
        "--figure3-ratios {input.figure3:q} --benchmarks {params.benchmarks:q} "
        "--notes {input.notes:q} --out {params.out:q} > {log:q} 2>&1"


onsuccess:
    # The end of the run on the terminal: where the report is, Table 1's main rows and every
    # warning of the job logs (srbp summary); it never fails the run.
    shell(f"srbp summary --results {shlex.quote(str(RESULTS))} || true")
