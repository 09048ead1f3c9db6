"""Study profiles: ``profile: full`` (every configured row, sweep and protocol) or
``profile: main`` (what to run first on a large dataset).

``main`` keeps, of the configuration:

* the evaluations of ``evaluation.main`` and of ``evaluation.preregistered`` (the paper's main
  rows JD, SRBP paper, JD + SRBP and the pre-registered candidates), the combinations among
  them, the representations they join (each also evaluated on its own, as every
  representation is) and the feature sets those read; every other representation,
  combination and feature set is dropped;
* one person-order protocol per dataset: the configured one when ``protocols`` names one, else
  the one its ``people`` setting names (``ordered``, or ``unordered`` for people unordered or
  groups of interchangeable people);
* no sweeps (``sweeps.step``, ``sweeps.C`` and ``sweeps.window`` empty);
* Figure 3 on the kept representations only.

The profile rewrites the configuration before the plan is built (:func:`apply_profile`), so
every other key keeps its meaning, and a row named in ``evaluation.main`` that does not exist
is the same error as without the profile.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

from srbp.datasets.registry import DatasetSpec

#: The profiles and what they are for.
PROFILES: dict[str, str] = {
    "full": "every configured representation, combination, sweep and person-order protocol",
    "main": "the main and pre-registered rows only, one person-order protocol, no sweeps",
}


def _kept_rows(config: Mapping[str, Any]) -> tuple[dict[str, list[str]], set[str]]:
    """``(combinations kept, representations kept)`` of ``profile: main``."""
    ev = config["evaluation"]
    pre = ev.get("preregistered") or {}
    wanted = [*ev["main"], *(pre.get("evaluations") or [])]
    combos = {k: list(v) for k, v in (ev.get("combinations") or {}).items() if k in wanted}
    reps = {n for n in wanted if n in (config.get("representations") or {})}
    reps |= {r for members in combos.values() for r in members}
    return combos, reps


def apply_profile(config: Mapping[str, Any]) -> dict[str, Any]:
    """The configuration as the plan sees it under its ``profile`` (default ``full``: a copy,
    unchanged). ``config`` is a validated configuration; it is not modified."""
    out = copy.deepcopy(dict(config))
    if out.get("profile", "full") == "full":
        return out
    combos, keep = _kept_rows(out)
    reps = {k: v for k, v in out["representations"].items() if k in keep}
    used = {f for rep in reps.values() for f in rep["features"]}
    out["representations"] = reps
    out["features"] = {k: v for k, v in out["features"].items() if k in used}
    out["evaluation"] = {**out["evaluation"], "combinations": combos}
    out["sweeps"] = {**(out.get("sweeps") or {}), "step": [], "C": [], "window": []}
    report = dict(out.get("report") or {})
    if report.get("figure3_representations") is not None:
        report["figure3_representations"] = [r for r in report["figure3_representations"]
                                             if r in reps]
    out["report"] = report
    datasets = {}
    for name, entry in (out.get("datasets") or {}).items():
        entry = dict(entry or {})
        spec = DatasetSpec.from_dict(name, dict(entry))
        if len(spec.protocols) > 1:
            entry["protocols"] = ["ordered" if spec.people == "ordered" else "unordered"]
        datasets[name] = entry
    out["datasets"] = datasets
    return out
