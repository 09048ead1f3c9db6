"""Building the study plan from the validated configuration (:func:`build_plan`)."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import replace
from types import MappingProxyType
from typing import Any

from srbp.datasets.registry import DatasetSpec, kind_of
from srbp.errors import ConfigError
from srbp.layout import results_folder
from srbp.study import digests
from srbp.study import plan as sp
from srbp.study.plan import DEFAULTS, UNORDERED, Plan, frozen, step_name, unordered_twin
from srbp.study.profile import apply_profile
from srbp.topology import load as load_topology


def _datasets(config: Mapping[str, Any]
              ) -> tuple[dict[str, sp.DatasetPlan], tuple[sp.SkippedDataset, ...], tuple[str, ...]]:
    """The datasets in use (with their schema defaults and groups), those skipped, warnings."""
    active: dict[str, sp.DatasetPlan] = {}
    skipped: list[sp.SkippedDataset] = []
    warnings: list[str] = []
    for name, entry in (config.get("datasets") or {}).items():
        entry = dict(entry or {})
        spec = DatasetSpec.from_dict(name, entry)
        if not entry.get("enabled", True):
            skipped.append(sp.SkippedDataset(name, "enabled: false", disabled=True))
            continue
        kind = kind_of(spec.kind)
        # the schema's defaults (as Snakemake's validation sets them for the other keys)
        for key, prop in kind.schema()["properties"].items():
            if "default" in prop:
                entry.setdefault(key, prop["default"])
        why = kind.unavailable(spec)
        if why is not None:
            skipped.append(sp.SkippedDataset(name, why))
            warnings.append(f"dataset {name!r} is not used: {why}")
            continue
        groups, refused = _groups(spec)
        for g, why in refused.items():
            warnings.append(f"dataset {name!r}: group {g!r} is quarantined: {why}")
        active[name] = sp.DatasetPlan(name=name, kind=spec.kind, spec=spec, entry=frozen(entry),
                                      groups=groups, not_evaluated=_not_evaluated(spec, groups),
                                      refused=MappingProxyType(refused))
    if not active:
        raise ConfigError("no dataset is enabled in the configuration")
    if all(kind_of(d.kind).embedded for d in active.values()):
        warnings.append(
            f"this run uses the embedded {', '.join(active)} dataset only (no real data "
            "configured); to add SBU, download its release and set datasets.sbu.root in "
            "config/config.yaml (see README)")
    return active, tuple(skipped), tuple(warnings)


def _groups(spec: DatasetSpec) -> tuple[tuple[str, ...], dict[str, str]]:
    """The dataset's capture groups, and the names refused (the kind's, and any name that is
    not a :data:`~srbp.study.plan.GROUP_NAME`) -> their one-line error."""
    refused = dict(spec.refused_groups())
    groups = []
    for g in spec.groups():
        if sp.GROUP_NAME.fullmatch(g):
            groups.append(g)
        else:
            refused[g] = (f"datasets.{spec.name}: group {g!r} may hold only letters, digits, "
                          "'_', '.' and '-'")
    return tuple(groups), dict(sorted(refused.items()))


def _not_evaluated(spec: DatasetSpec, groups: tuple[str, ...]) -> str | None:
    """Why ``spec`` cannot be evaluated, or ``None``: unlabelled, or (when its kind lists the
    classes of its groups before ingest) no class in two or more folds, or one class only."""
    if not spec.labelled:
        return ("unlabelled (labelled: false): ingested and featurised, answered against the "
                "labelled datasets' models, not evaluated")
    labels = spec.group_labels()
    if labels is None:  # only the ingest can tell
        return None
    folds = spec.fold_map()
    where: dict[str, set[int]] = {}
    for g in groups:
        if folds.get(g) is not None:
            for c in labels.get(g, ()):
                where.setdefault(c, set()).add(folds[g])
    n_groups = sum(folds.get(g) is not None for g in groups)
    if len(where) < 2:
        return (f"fewer than two classes in its {n_groups} group(s) with a fold: no "
                "classification")
    if not any(len(f) >= 2 for f in where.values()):
        return (f"no class is in two or more folds ({n_groups} groups with a fold, "
                f"{len(where)} classes, each class in one fold): cross-group classification "
                "is impossible")
    return None


def _plain(rep: Mapping[str, Any]) -> tuple:
    """A representation's definition up to defaults (no scales, all transforms none, fixed)."""
    transforms = rep.get("transforms")
    return (tuple(rep["features"]), tuple(rep.get("scales") or ()),
            tuple(transforms) if transforms and set(transforms) != {"none"} else (),
            rep.get("weights", "fixed"))


def _point_name(what: str, base: str, step: float, taken: Mapping[str, Any]) -> str:
    """The name the step sweep gives the ``step`` (m) point of ``base``; a configured ``what``
    (feature set, representation) of that name is a :class:`ConfigError`."""
    name = f"{base}_{step_name(step)}"
    if name in taken:
        raise ConfigError(f"{what} {name!r} is the name the step sweep gives its {step} m point; "
                          "rename it")
    return name


def _step_sweep(config: Mapping[str, Any], features: dict[str, dict], reps: dict[str, dict]
                ) -> tuple[dict[float, str], str]:
    """Add the feature sets and representations of the step sweep; step -> representation.

    A sweep point whose feature set equals a configured one reuses it, and one whose
    representation equals a configured one is that representation (no duplicate jobs).
    """
    sweeps = config.get("sweeps") or {}
    steps = sweeps.get("step") or []
    base_rep = sweeps.get("step_representation") or DEFAULTS["step_representation"]
    base_fs = sweeps.get("step_feature_set") or DEFAULTS["step_feature_set"]
    if not steps:
        return {}, base_rep
    if base_rep not in reps:
        raise ConfigError(f"sweeps.step_representation: unknown representation {base_rep!r}")
    if base_fs not in reps[base_rep]["features"]:
        raise ConfigError(f"sweeps.step_feature_set: {base_fs!r} is not a feature set of "
                          f"representation {base_rep!r} (sweeps.step_representation)")
    if features.get(base_fs, {}).get("kind") != "srbp":
        raise ConfigError(f"sweeps.step_feature_set: feature set {base_fs!r} has no step "
                          "(only kind srbp samples its bones)")
    by_spec = {json.dumps(v, sort_keys=True): k for k, v in features.items()}
    template = reps[base_rep]
    sweep: dict[float, str] = {}
    for step in steps:
        spec = {**features[base_fs], "step": float(step)}
        key = json.dumps(spec, sort_keys=True)
        fname = by_spec.get(key)
        if fname is None:
            fname = _point_name("feature set", base_fs, step, features)
            features[fname] = spec
            by_spec[key] = fname
        rep = {"features": [fname if f == base_fs else f for f in template["features"]]}
        for k in ("scales", "transforms"):
            if template.get(k) is not None:
                rep[k] = list(template[k])
        if template.get("weights", "fixed") != "fixed":
            rep["weights"] = template["weights"]
        rname = next((k for k, v in reps.items() if _plain(v) == _plain(rep)), None)
        if rname is None:
            rname = _point_name("representation", base_rep, step, reps)
            reps[rname] = rep
        sweep[float(step)] = rname
    return sweep, base_rep


def _check_representations(features: Mapping[str, Any], reps: Mapping[str, Any]) -> None:
    """Each representation's feature sets exist, its scales/transforms fit, and ``scales`` is
    not combined with ``weights: train``."""
    for rname, rep in reps.items():
        for f in rep["features"]:
            if f not in features:
                raise ConfigError(f"representation {rname!r} names unknown feature set {f!r}")
        for key in ("scales", "transforms"):
            if rep.get(key) is not None and len(rep[key]) != len(rep["features"]):
                raise ConfigError(f"representation {rname!r}: {len(rep[key])} {key} for "
                                  f"{len(rep['features'])} feature sets")
        if rep.get("weights") == "train" and rep.get("scales") is not None:
            raise ConfigError(f"representation {rname!r}: `scales` cannot be combined with "
                              "`weights: train` (the weights fitted per fold replace the scales)")


def _evaluations(config: Mapping[str, Any], reps: Mapping[str, Any],
                 step_sweep: Mapping[float, str], dtw_window: int | None,
                 unordered: bool = False) -> dict[str, sp.Evaluation]:
    """Every evaluation: each representation's, each combination's, the C and window sweep
    points of the main ones, and (``unordered``) their people-unordered twins."""
    cfg = config["evaluation"]
    sweeps = config.get("sweeps") or {}
    ev: dict[str, dict[str, Any]] = {rep: {"reps": (rep,)} for rep in reps}
    for name, members in (cfg.get("combinations") or {}).items():
        if name in ev:
            raise ConfigError(f"combination {name!r} has the name of a representation; rename it")
        for rep in members:
            if rep not in reps:
                raise ConfigError(f"combination {name!r} names unknown representation {rep!r}")
        ev[name] = {"reps": tuple(members)}
    for step, rep in step_sweep.items():
        ev[rep]["step"] = step
    for name in cfg["main"]:
        if name not in ev:
            raise ConfigError(f"evaluation.main names unknown representation {name!r}")
    for name in cfg["main"]:
        for c in sweeps.get("C") or []:
            ev[f"{name}.C{c:g}"] = {"reps": ev[name]["reps"], "C": float(c), "sweep": "C",
                                    "point": f"C{c:g}"}
        for w in sweeps.get("window") or []:
            if w != dtw_window:
                ev[f"{name}.w{w}"] = {"reps": ev[name]["reps"], "window": int(w),
                                      "sweep": "window", "point": f"w{w}"}
    out = {name: sp.Evaluation(name=name, **v) for name, v in ev.items()}
    for e in out.values():
        if sum(reps[r].get("weights", "fixed") == "train" for r in e.reps) > 1:
            raise ConfigError(f"evaluation {e.name!r}: at most one per-fold representation "
                              "(weights: train) can be joined")
    if unordered:
        for e in list(out.values()):
            twin = unordered_twin(e)
            if twin in out:
                raise ConfigError(f"evaluation {twin!r} is the name of the people-unordered "
                                  f"twin of {e.name!r}; rename it")
            out[twin] = replace(e, name=twin, people="unordered")
    return out


def _preregistered(config: Mapping[str, Any], evaluations: Mapping[str, sp.Evaluation],
                   datasets: Mapping[str, sp.DatasetPlan]) -> Mapping[str, Any] | None:
    """``evaluation.preregistered`` checked: its candidates exist and were run (with C by
    inner CV) under its protocol, its classifiers are configured."""
    pre = (config["evaluation"] or {}).get("preregistered")
    if not pre:
        return None
    people = pre.get("people", "unordered")
    names = []
    for e in pre["evaluations"]:
        if e not in evaluations or evaluations[e].people != "ordered":
            raise ConfigError(f"evaluation.preregistered.evaluations: unknown evaluation {e!r}")
        if evaluations[e].C is not None:
            raise ConfigError(f"evaluation.preregistered.evaluations: {e!r} has a fixed C (no "
                              "inner-CV score to select on)")
        names.append(unordered_twin(evaluations[e]) if people == "unordered" else e)
    for c in pre["classifiers"]:
        if c not in config["evaluation"]["classifiers"]:
            raise ConfigError(f"evaluation.preregistered.classifiers: {c!r} is not among "
                              "evaluation.classifiers")
    if not any(people in d.spec.protocols for d in datasets.values()):
        return None  # no dataset in use runs its protocol
    return frozen({"people": people, "evaluations": names,
                    "classifiers": list(pre["classifiers"])})


def _figure3(config: Mapping[str, Any], datasets: Mapping[str, sp.DatasetPlan],
             reps: Mapping[str, Any]) -> sp.Figure3:
    """Figure 3's dataset (configured, else the first real labelled one) and representations."""
    report = config.get("report") or {}
    dataset = report.get("figure3_dataset")
    labelled = [d for d, p in datasets.items() if p.labelled]
    if dataset is None:
        real = [d for d in labelled if not kind_of(datasets[d].kind).embedded]
        dataset = (real or labelled or list(datasets))[0]
    elif dataset not in datasets:
        raise ConfigError(f"report.figure3_dataset: dataset {dataset!r} is not in use "
                          f"(in use: {', '.join(datasets)})")
    elif not datasets[dataset].labelled:
        raise ConfigError(f"report.figure3_dataset: dataset {dataset!r} is unlabelled "
                          "(labelled: false); Figure 3 compares classes")
    names = report.get("figure3_representations")
    if names is None:
        names = [r for r in DEFAULTS["figure3_representations"] if r in reps]
    if not labelled:  # no classes to compare
        names = []
    for r in names:
        if r not in reps:
            raise ConfigError(f"report.figure3_representations: unknown representation {r!r}")
        if reps[r].get("weights", "fixed") == "train":
            raise ConfigError(f"report.figure3_representations: {r!r} has per-fold matrices "
                              "(weights: train); Figure 3 needs one matrix")
    return sp.Figure3(dataset=dataset, representations=tuple(dict.fromkeys(names)),
                      protocols=tuple(datasets[dataset].spec.protocols))


def _topology_of(d: sp.DatasetPlan) -> tuple[str, str]:
    """``(name, digest)`` of the skeleton of the frames ``d``'s ingest writes."""
    topo = d.spec.kind_impl.frames_topology(d.spec) or load_topology("kinect15")
    return topo.name, topo.digest


def _inbox(config: Mapping[str, Any], plan: Plan
           ) -> tuple[dict[str, tuple[str, ...]], dict[str, str], list[str]]:
    """The inbox (unlabelled dataset -> libraries), each library's model, warnings.

    A library is an evaluated (labelled) dataset with models whose frames have the inbox's
    skeleton (same topology: e.g. both ``kinect15``, directly or by ``map_to``); an inbox
    whose skeleton no library has is a :class:`ConfigError`.
    """
    cfg = config.get("inbox") or {}
    wanted = cfg.get("libraries")
    with_models = [d for d in plan.datasets if plan.model_names(d)]
    for lib in wanted or []:
        if lib not in with_models:
            raise ConfigError(f"inbox.libraries: {lib!r} is not a dataset in use with models "
                              f"(those with models: {', '.join(with_models) or 'none'})")
    libraries = with_models if wanted is None else list(wanted)
    models: dict[str, str] = {}
    for lib in libraries:
        names = plan.model_names(lib)
        model = cfg.get("model") or ("selected" if "selected" in names else names[0])
        if model not in names:
            raise ConfigError(f"inbox.model: {model!r} is not a model of dataset {lib!r} "
                              f"({', '.join(names)})")
        models[lib] = model
    inbox: dict[str, tuple[str, ...]] = {}
    warnings: list[str] = []
    for name, d in plan.datasets.items():
        if d.labelled:
            continue
        if not d.groups:
            warnings.append(f"dataset {name!r} (unlabelled) has no captures yet")
            continue
        if not libraries:
            warnings.append(f"dataset {name!r} (unlabelled) is answered against no library: "
                            "no labelled dataset with models is in use")
            continue
        topo = _topology_of(d)
        fit = tuple(lib for lib in libraries if _topology_of(plan.datasets[lib]) == topo)
        if not fit:
            have = ", ".join(f"{lib}: {_topology_of(plan.datasets[lib])[0]}" for lib in libraries)
            raise ConfigError(
                f"datasets.{name}: its frames' skeleton {topo[0]!r} is not that of any library "
                f"dataset ({have}); set datasets.{name}.map_to to the library's topology (the "
                "query computes the library's features on the inbox's joints)")
        for lib in libraries:
            if lib not in fit:
                theirs = _topology_of(plan.datasets[lib])[0]
                warnings.append(f"dataset {name!r} is not answered against {lib!r}: other "
                                f"skeleton ({topo[0]} against {theirs})")
        inbox[name] = fit
    return inbox, models, warnings


def _code(kinds: set[str]) -> sp.CodeDigests:
    """The code digests of every stage (ingest: of the dataset kinds in use)."""
    return sp.CodeDigests(
        ingest=frozen({k: digests.code_digest((*digests.INGEST_COMMON, *kind_of(k).sources))
                        for k in kinds}),
        features=frozen({k: digests.code_digest((*digests.FEATURE_COMMON, *files))
                          for k, files in digests.FEATURE_KIND_FILES.items()}),
        dtw=digests.code_digest(digests.DTW_FILES),
        evaluate=digests.code_digest(digests.EVALUATE_FILES),
        report=digests.code_digest(digests.REPORT_FILES),
        models=digests.code_digest(digests.MODEL_FILES),
        query=digests.code_digest(digests.QUERY_FILES),
    )


def build_plan(config: Mapping[str, Any], configfiles: Sequence[str | os.PathLike] = ()
               ) -> Plan:
    """The plan of a validated configuration (see ``workflow/schemas/config.schema.yaml``);
    ``configfiles``: the run's ``--configfile`` list, which names the results folder when the
    config names none (:func:`srbp.layout.results_folder`).

    Lists the capture groups of every dataset in use (SBU: its set folders). Raises a one-line
    :class:`~srbp.errors.ConfigError` naming the key for a collision, an unknown reference or a
    combination that does not fit. The configuration is first rewritten by its ``profile``
    (:func:`srbp.study.profile.apply_profile`).
    """
    config = apply_profile(config)
    datasets, skipped, warnings = _datasets(config)
    features = {k: dict(v) for k, v in config["features"].items()}
    reps = {k: dict(v) for k, v in config["representations"].items()}
    step_sweep, step_series = _step_sweep(config, features, reps)
    _check_representations(features, reps)
    dtw = config.get("dtw") or {}
    dtw_window = dtw.get("window")
    unordered = any("unordered" in d.spec.protocols for d in datasets.values())
    evaluations = _evaluations(config, reps, step_sweep, dtw_window, unordered)
    main = tuple(dict.fromkeys(config["evaluation"]["main"]))
    points: dict[str, list[str]] = {}
    points_u: dict[str, list[str]] = {}
    for e, v in evaluations.items():
        if v.point is not None:
            (points_u if v.people == "unordered" else points).setdefault(v.point, []).append(e)
    step_only = tuple(r for r in step_sweep.values() if r not in config["representations"])
    ordered = {e: v for e, v in evaluations.items() if v.people == "ordered"}
    batches = {
        "representations": [e for e, v in ordered.items()
                            if v.sweep is None and e in reps and e not in step_only],
        "combinations": [e for e, v in ordered.items() if v.sweep is None and e not in reps],
    }
    if unordered:
        step_only += tuple(r + UNORDERED for r in step_only)
        batches["representations_unordered"] = [unordered_twin(evaluations[e])
                                                for e in batches["representations"]]
        batches["combinations_unordered"] = [unordered_twin(evaluations[e])
                                             for e in batches["combinations"]]
    plan = Plan(
        results=results_folder(config, configfiles),
        datasets=MappingProxyType(datasets),
        skipped=skipped,
        warnings=warnings,
        features=frozen(features),
        representations=frozen(reps),
        step_sweep=MappingProxyType(step_sweep),
        step_series=step_series,
        evaluations=MappingProxyType(evaluations),
        main=main,
        sweep_points=MappingProxyType({p: tuple(es) for p, es in points.items()}),
        step_only=step_only,
        batches=MappingProxyType({b: tuple(es) for b, es in batches.items() if es}),
        selection_candidates=tuple(e for e, v in ordered.items() if v.C is None),
        figure3=_figure3(config, datasets, reps),
        dtw_window=dtw_window,
        dtw_tile_size=(lambda t: t if t == "auto" else int(t))(dtw.get("tile_size", "auto")),
        threads=int(config.get("threads", 1)),
        dask_scheduler=config.get("dask_scheduler"),
        evaluation=frozen(dict(config["evaluation"])),
        code=_code({d.kind for d in datasets.values()}),
        sweep_points_unordered=MappingProxyType({p: tuple(es) for p, es in points_u.items()}),
        preregistered=_preregistered(config, evaluations, datasets),
    )
    inbox, models, more = _inbox(config, plan)
    return replace(plan, inbox=MappingProxyType(inbox), inbox_models=MappingProxyType(models),
                   inbox_k=int((config.get("inbox") or {}).get("k", 10)),
                   warnings=(*plan.warnings, *more))

