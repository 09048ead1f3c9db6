"""The study plan: the workflow's logic as one tested, Snakemake-free module.

``build_plan(config) -> Plan`` turns the validated configuration into one immutable
:class:`Plan`: the datasets in use (and those skipped, with their reason), the capture groups
of each, the feature sets and representations (the configured ones and those the step sweep
generates), every evaluation, the C / window sweep points, the evaluation batches, the
candidates of the nested selection, Figure 3's dataset and representations, and the code
digest of every stage. The files of each job come from :mod:`srbp.study.targets` (inputs and
outputs, every path the plan's :class:`srbp.layout.Layout`'s), their command-line arguments
from :mod:`srbp.study.jobs` (every path shell-quoted). ``workflow/rules/common.smk`` builds the
plan once; the rules only read it (and run the ``srbp`` of the interpreter that runs Snakemake,
:func:`put_srbp_on_path`)::

    from srbp.study import build_plan
    plan = build_plan(yaml.safe_load(open("config/config.yaml")))
    plan.datasets["synthetic"].groups      # ('p01p02', 'p01p03', ...)
    plan.step_sweep                        # {0.03: 'srbp_paper_3cm', ..., 0.09: 'srbp_paper'}
    plan.batches["representations"]        # evaluations of one `srbp evaluate --many` job

Every configuration error it detects (a name the step sweep would take, an unknown feature
set or representation, ``scales`` with ``weights: train``, an unknown dataset setting, ...)
is a one-line :class:`~srbp.errors.ConfigError` naming the key.

**Adding a dataset kind** (a capture format or generator): write one module, say
``srbp/datasets/bvh.py``, that defines a subclass of :class:`srbp.datasets.kind.DatasetKind`
with its settings' JSON schema (``settings``), the settings that decide only which groups exist
or their folds (``layout_settings``; all others decide a group's content and go to its ingest
job), the package files that read it (``sources``, keying its ingest digest), and the methods
``groups``, ``group_inputs``, ``read_group``, ``folds`` and, if it can be absent,
``unavailable``; end the module with ``KIND = BVHKind()``. Then add one line to
:data:`srbp.datasets.registry.KINDS` (``"bvh": "srbp.datasets.bvh"``). Nothing under
``workflow/`` changes; ``config/README.md`` documents its settings (a test checks it).

**Adding a per-dataset property** that every kind takes (e.g. ``people: ordered``): add it to
:data:`srbp.datasets.kind.COMMON_SETTINGS` (its schema, with a default), to
``COMMON_LAYOUT_SETTINGS`` unless it changes what a group's frames hold, and read it here from
``DatasetPlan.entry`` (the config entry as given) or ``DatasetPlan.spec`` where the plan needs it
(e.g. to leave a dataset out of the evaluations); document it in ``config/README.md``. A
property of one kind only goes into that kind's ``settings`` instead.
"""

from srbp.errors import ConfigError
from srbp.study.build import build_plan
from srbp.study.environment import put_srbp_on_path, srbp_scripts_dir
from srbp.study.plan import (
    DEFAULTS,
    CodeDigests,
    DatasetPlan,
    Evaluation,
    Figure3,
    Plan,
    SkippedDataset,
    step_name,
)

__all__ = [
    "DEFAULTS",
    "CodeDigests",
    "ConfigError",
    "DatasetPlan",
    "Evaluation",
    "Figure3",
    "Plan",
    "SkippedDataset",
    "build_plan",
    "put_srbp_on_path",
    "srbp_scripts_dir",
    "step_name",
]
