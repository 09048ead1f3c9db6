# Report: Table 1, confusion matrices, Figure 2 (step sweep), Figure 3 (similarity), summary.


rule figure3:
    # Figure 3 needs features and matrices only: drawn while the evaluations run.
    input:
        unpack(figure3_inputs),
    output:
        ratios=FIGURE3_RATIOS,
        table=f"{RESULTS}/report/figure3_ratios.csv",
        **{
            f"figure3_{kind}_{rep}": report(
                f"{RESULTS}/report/figure3_{kind}_{rep}.png",
                caption="../report/figure3.rst",
                category="Figure 3",
                subcategory=kind,
            )
            for kind in ("pose", "sequence")
            for rep in FIGURE3_REPS
        },
    params:
        figure3=figure3_args,
        out=lambda wc, output: os.path.dirname(output.ratios),
        code=REPORT_CODE,
    log:
        f"{RESULTS}/logs/figure3/figure3.log",
    benchmark:
        f"{RESULTS}/benchmarks/figure3/figure3.tsv"
    conda:
        "../envs/srbp.yaml"
    shell:
        "srbp figure3 {params.figure3} --out {params.out} > {log} 2>&1"


rule report:
    input:
        **report_inputs(),
        notes=str(REPO / "workflow" / "report" / "notes.md"),
    output:
        summary=report(
            f"{RESULTS}/report/summary.md",
            caption="../report/summary.rst",
            category="Summary",
        ),
        table=report(
            f"{RESULTS}/report/table1.csv",
            caption="../report/table1.rst",
            category="Table 1",
        ),
        figure2=report(
            f"{RESULTS}/report/figure2_accuracy_vs_step.png",
            caption="../report/figure2.rst",
            category="Figure 2",
        ),
        **{
            f"confusion_{d}_{e}": report(
                f"{RESULTS}/report/confusion_{d}_{e}.png",
                caption="../report/confusion.rst",
                category="Confusion matrices",
                subcategory=d,
            )
            for d in DATASETS
            for e in config["evaluation"]["main"]
        },
    params:
        benchmarks=f"{RESULTS}/benchmarks",
        out=lambda wc, output: os.path.dirname(output.summary),
        code=REPORT_CODE,
    log:
        f"{RESULTS}/logs/report/report.log",
    conda:
        "../envs/srbp.yaml"
    shell:
        "srbp report --metrics {input.metrics} --predictions {input.predictions} "
        "--sweep-metrics {input.sweep} --param-sweep-metrics {input.param_sweep} "
        "--figure3-ratios {input.figure3} --benchmarks {params.benchmarks} "
        "--notes {input.notes} --out {params.out} > {log} 2>&1"
