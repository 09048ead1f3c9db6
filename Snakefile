# srbp: the entry point (`snakemake --cores 2` from this folder). The workflow is defined in
# workflow/Snakefile, the Snakemake workflow catalog's standard layout.

from snakemake.logging import logger as LOG

from srbp.io.lock import hold_results_lock, remember_results
from srbp.io.yamlfile import check_yaml_files
from srbp.logbridge import forward_warnings
from srbp.runargs import report_command, write_run_record

# the package's warnings while the workflow is built (e.g. a skipped SBU folder) go to
# Snakemake's log too (.snakemake/log/), not only to the terminal
forward_warnings(LOG.warning)
# a duplicate key or a syntax error in a config file: one line naming the file and line
# (Snakemake itself keeps the last of two equal keys, and its YAML errors name no file)
check_yaml_files(["config/config.yaml", *workflow.overwrite_configfiles])


include: "workflow/Snakefile"


# an included file's default target does not carry over to the including one
workflow.default_target = "all"


onstart:
    # one workflow per results folder: Snakemake's lock is per working folder, so a second
    # run (another checkout or working folder) on the same results would delete what this
    # one reads; it is refused with one message naming this run (see srbp.io.lock)
    hold_results_lock(RESULTS)
    # for `srbp run`: the results folder whose lock tells a dead run's Snakemake lock (stale)
    # from a live one's
    remember_results(RESULTS)
    # for `srbp summary`: the command that builds this run's HTML report into its report
    # folder, as it works in the folder the run was started in
    write_run_record(
        RESULTS,
        report_command(
            RESULTS,
            workflow.main_snakefile,
            workflow.overwrite_configfiles,
            workflow.config_settings.config,
        ),
    )
