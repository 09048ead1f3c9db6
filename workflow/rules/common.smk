# The study plan (srbp.study: datasets, groups, feature sets, representations, evaluations,
# sweeps, batches, code digests) built once from the validated config; the rules read it, every
# path from its layout (srbp.layout: LAYOUT), the inputs from srbp.study.targets, the
# command-line arguments from srbp.study.jobs.
# Every path in a shell command is quoted ({output:q}, or shlex.quote in the jobs' arguments).

import os
import shlex
import re
from pathlib import Path

from snakemake.logging import logger as LOG
from snakemake.settings.types import DeploymentMethod

from srbp.study import build_plan, jobs, put_srbp_on_path, targets

# the results folder: the config's `results`, else results/<name> (srbp.layout.results_folder)
PLAN = build_plan(config, workflow.overwrite_configfiles)
RESULTS = PLAN.results
LAYOUT = PLAN.layout
# Snakemake's own logger: these messages also go to the run's log in .snakemake/log/
for _message in PLAN.warnings:
    LOG.warning(_message)

# Jobs run the `srbp` of the environment whose interpreter runs Snakemake, whether or not that
# environment is activated (e.g. `.venv/bin/snakemake --cores 2`): its scripts folder goes first
# on the jobs' PATH. With --sdm conda (or apptainer) the job's own environment provides `srbp`.
_ISOLATED = {DeploymentMethod.CONDA, DeploymentMethod.APPTAINER}
if not _ISOLATED & set(workflow.deployment_settings.deployment_method):
    put_srbp_on_path()


wildcard_constraints:
    dataset="[A-Za-z0-9_]+",
    group="[A-Za-z0-9_.-]+",
    fset="[A-Za-z0-9_]+",
    matrix=r"[A-Za-z0-9_]+(\.unordered)?(\.w[0-9]+)?",
    evaluation=r"[A-Za-z0-9_+]+(\.[A-Za-z0-9.]+)?",
    point=r"C[0-9.e+-]+|w[0-9]+",


#: the notes pasted into the summary (workflow/report/notes.md)
NOTES = str(Path(workflow.current_basedir).parent / "report" / "notes.md")
#: what the `evaluate` rule runs, the step sweep's own points (a regex; none matches nothing)
SINGLE_EVALUATIONS = "|".join(re.escape(e) for e in PLAN.step_only) or "(?!)"
#: the main evaluations, which the model rule trains (a regex; model_selected trains `selected`)
MAIN_MODELS = "|".join(re.escape(e) for e in PLAN.main if e != "selected") or "(?!)"


def eval_file(dataset, evaluation, kind):
    return LAYOUT.evaluation(dataset, evaluation, kind)


def group_inputs(wc):
    return targets.group_inputs(PLAN, wc.dataset, wc.group)


def frames_files(wc):
    return targets.frames_files(PLAN, wc.dataset)


def dtw_inputs(wc):
    return targets.dtw_inputs(PLAN, wc.dataset, wc.matrix)


def eval_inputs(wc):
    return targets.many_inputs(PLAN, wc.dataset, [wc.evaluation])


def sweep_points(people):
    """C / window sweep point -> its evaluations, of one people protocol."""
    return PLAN.sweep_points_unordered if people == "unordered" else PLAN.sweep_points


def sweep_inputs(wc, people="ordered"):
    return targets.many_inputs(PLAN, wc.dataset, sweep_points(people)[wc.point])


def sweep_outputs(kind, people="ordered"):
    """Output pattern of a sweep-point job: `kind` of every main representation at {point}
    (people unordered: `<name>.unordered.{point}`)."""
    suffix = ".unordered" if people == "unordered" else ""
    return [eval_file("{dataset}", f"{name}{suffix}.{{point}}", kind) for name in PLAN.main]


def batch_outputs(batch, kind):
    """Output pattern of a batch job: `kind` of every evaluation of the batch."""
    return [eval_file("{dataset}", e, kind) for e in PLAN.batches[batch]]


def report_figure(path, caption, category, **kw):
    """A report output with its caption (workflow/report/<caption>.rst)."""
    return report(path, caption=f"../report/{caption}.rst", category=category, **kw)


def all_outputs():
    return targets.all_outputs(PLAN)
