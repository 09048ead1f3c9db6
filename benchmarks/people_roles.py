"""Who acts, per class and set, and which classes gain when people are unordered.

Reads a finished workflow run (``--results``, the folder holding ``frames/``, ``eval/``,
``dtw/``) for one dataset (``--dataset``, default ``sbu``):

1. **Who moves.** Per sequence, the path length of each person's torso, feet and hands over
   the sequence (sum of frame-to-frame displacements, metres); the person whose torso (for
   approaching / departing), feet (kicking) or hands (other classes) travel farther is taken
   as the actor. Per class: how often the actor is person A and person B, and per capture
   set whether one participant always acts.
2. **Who gains.** Per class, the accuracy (pooled over the folds, %) of each ``--evaluations``
   entry (default the Table 1 rows) with people in file order and unordered (the
   ``<name>.unordered`` evaluation of the same run), for ``--classifier``.
3. **Which order wins.** Per class, among the pairs of sequences of that class, the fraction
   whose unordered JD distance came from the exchanged person order (the matrix's
   ``permutation`` column).
4. **Recorded roles** (``--role-column leader``: a per-sequence metadata column of the index,
   from a manifest, naming the person, ``A`` / ``B``, or the participant who leads). Per class:
   how often the recorded role is the actor told from motion.

Prints a markdown summary and writes it with the numbers to
``benchmarks/results/people_roles.json``. Run:
``python benchmarks/people_roles.py --results <results>``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "benchmarks" / "results" / "people_roles.json"
TRAVEL_JOINT = {"approaching": ("torso",), "departing": ("torso",),
                "kicking": ("l_foot", "r_foot")}
HANDS = ("l_hand", "r_hand")


def travel(frames: pd.DataFrame) -> pd.DataFrame:
    """Per (sequence, person, joint): path length (m) of the joint over the sequence."""
    f = frames.sort_values(["sequence_id", "person", "joint", "frame"])
    xyz = f[["x", "y", "z"]].to_numpy(np.float64)
    same = ((f["sequence_id"].to_numpy() == np.roll(f["sequence_id"].to_numpy(), 1))
            & (f["person"].to_numpy() == np.roll(f["person"].to_numpy(), 1))
            & (f["joint"].to_numpy() == np.roll(f["joint"].to_numpy(), 1)))
    step = np.linalg.norm(xyz - np.roll(xyz, 1, axis=0), axis=1)
    step[~same] = 0.0
    f = f.assign(step=step)
    return f.groupby(["sequence_id", "label", "group", "person", "joint"], observed=True)[
        "step"].sum().reset_index(name="path_m")


def actors(paths: pd.DataFrame) -> pd.DataFrame:
    """Per sequence: class, set, path of A and B (the class's joints), the actor."""
    rows = []
    for (sid, label, group), g in paths.groupby(["sequence_id", "label", "group"],
                                                observed=True):
        joints = TRAVEL_JOINT.get(str(label), HANDS)
        per = g[g["joint"].isin(joints)].groupby("person", observed=True)["path_m"].sum()
        a, b = float(per.get("A", 0.0)), float(per.get("B", 0.0))
        rows.append({"sequence_id": sid, "label": str(label), "group": str(group),
                     "path_A_m": a, "path_B_m": b, "actor": "A" if a >= b else "B",
                     "ratio": max(a, b) / max(min(a, b), 1e-9)})
    return pd.DataFrame(rows)


def per_class_accuracy(pred: pd.DataFrame, classifier: str) -> pd.Series:
    sub = pred[pred["classifier"] == classifier]
    return (sub["true_label"] == sub["predicted_label"]).groupby(sub["true_label"]).mean() * 100


def actor_section(act: pd.DataFrame, dataset: str) -> tuple[list[str], dict, int, int]:
    """Markdown lines of who acts per class, the per-class counts, the number of capture sets
    in which both participants act and the number of sets."""
    lines = [f"# Who acts and who gains ({dataset})", "",
             "## Actor = the person whose torso (approaching, departing), feet (kicking) or "
             "hands (other classes) travel farther (in the mutual classes, shaking hands, "
             "hugging and exchanging an object, the one who moves more)", "",
             "| class | sequences | actor A | actor B | median path ratio actor/other |",
             "|---|---|---|---|---|"]
    by_class = {}
    for label, g in act.groupby("label", sort=False):
        n_a = int((g["actor"] == "A").sum())
        by_class[label] = {"sequences": len(g), "actor_A": n_a, "actor_B": len(g) - n_a,
                           "median_ratio": float(g["ratio"].median())}
        lines.append(f"| {label} | {len(g)} | {n_a} | {len(g) - n_a} | "
                     f"{g['ratio'].median():.2f} |")
    sets = act.groupby("group")["actor"].agg(lambda s: (s == "A").mean())
    mixed = int(((sets > 0) & (sets < 1)).sum())
    lines += ["", f"Capture sets in which both participants act in some sequence: {mixed} of "
              f"{len(sets)} (share of sequences with actor A per set: min "
              f"{sets.min():.2f}, median {sets.median():.2f}, max {sets.max():.2f})."]
    return lines, by_class, mixed, len(sets)


def gains_section(res: Path, args: argparse.Namespace, by_class: dict) -> tuple[list[str], dict]:
    """Markdown lines and figures of the per-class accuracy under both protocols."""
    gains: dict = {}
    header = "| class | " + " | ".join(f"{e}: file order → unordered" for e in args.evaluations)
    lines = ["", f"## Per-class accuracy (%, pooled over folds, `{args.classifier}`)", "",
             header + " |", "|---|" + "---|" * len(args.evaluations)]
    accs = {}
    for e in args.evaluations:
        po = res / "eval" / args.dataset / e / "predictions.parquet"
        pu = res / "eval" / args.dataset / f"{e}.unordered" / "predictions.parquet"
        if not (po.exists() and pu.exists()):
            print(f"{e}: predictions of both protocols not found; skipped", file=sys.stderr)
            continue
        accs[e] = (per_class_accuracy(pd.read_parquet(po), args.classifier),
                   per_class_accuracy(pd.read_parquet(pu), args.classifier))
    for label in by_class:
        cells = []
        for e, (o, u) in accs.items():
            cells.append(f"{o.get(label, np.nan):.1f} → {u.get(label, np.nan):.1f}")
            gains.setdefault(e, {})[label] = {"ordered": float(o.get(label, np.nan)),
                                              "unordered": float(u.get(label, np.nan))}
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines, gains


def recorded_roles_section(act: pd.DataFrame, index: pd.DataFrame, column: str
                           ) -> tuple[list[str], dict]:
    """Markdown lines and counts: per class, the sequences whose ``column`` (a person id, or
    a participant of ``index``'s ``participants``) names someone, and how often that person
    is the actor told from motion."""
    if column not in index.columns:
        print(f"the index has no column {column!r}; recorded roles skipped", file=sys.stderr)
        return [], {}
    rows = index.set_index("sequence_id")
    lines = ["", f"## Recorded roles (`{column}`) against the actor told from motion", "",
             "| class | sequences with a role | role = actor |", "|---|---|---|"]
    out: dict = {}
    for label, g in act.groupby("label", sort=False):
        n = same = 0
        for sid, actor in zip(g["sequence_id"], g["actor"], strict=True):
            role = str(rows[column].get(sid) or "") if sid in rows.index else ""
            people = str(rows["participants"].get(sid) or "").split(",")
            person = {p: "AB"[k] for k, p in enumerate(people[:2]) if p}.get(role, role)
            if person in ("A", "B"):
                n, same = n + 1, same + (person == actor)
        out[label] = {"with_role": n, "role_is_actor": same}
        lines.append(f"| {label} | {n} | {same} |")
    return lines, out


def _percent(share: float | None) -> str:
    return "—" if share is None else f"{100 * share:.0f} %"


def swap_section(mpath: Path, matrix: str, act: pd.DataFrame,
                 by_class: dict) -> tuple[list[str], dict]:
    """Markdown lines and figures of how often the exchanged order wins, per class, from the
    unordered matrix ``mpath`` (nothing when it is absent)."""
    swap: dict = {}
    if not mpath.exists():
        return [], swap
    from srbp.dtw.store import read_permutations

    ids, W, _ = read_permutations(mpath)
    lab = act.set_index("sequence_id")["label"]
    actor = act.set_index("sequence_id")["actor"]
    labels = np.array([lab.get(i, "") for i in ids], dtype=object)
    who = np.array([actor.get(i, "") for i in ids], dtype=object)
    lines = ["", f"## Pairs of one class whose `{matrix}` distance came from the "
             "exchanged person order", "",
             "| class | pairs | exchanged order wins | actors differ: exchanged wins | "
             "actors agree: exchanged wins |", "|---|---|---|---|---|"]
    for label in by_class:
        idx = np.flatnonzero(labels == label)
        iu = np.triu_indices(len(idx), 1)
        i, j = idx[iu[0]], idx[iu[1]]
        won = W[i, j] != 0
        differ = who[i] != who[j]
        swap[label] = {"pairs": len(i), "exchanged_wins": float(won.mean()),
                       "actors_differ_exchanged_wins": float(won[differ].mean())
                       if differ.any() else None,
                       "actors_agree_exchanged_wins": float(won[~differ].mean())
                       if (~differ).any() else None}
        s = swap[label]
        lines.append(f"| {label} | {len(i)} | {100 * s['exchanged_wins']:.0f} % | "
                     f"{_percent(s['actors_differ_exchanged_wins'])} | "
                     f"{_percent(s['actors_agree_exchanged_wins'])} |")
    return lines, swap


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, required=True)
    ap.add_argument("--dataset", default="sbu")
    ap.add_argument("--evaluations", nargs="+",
                    default=["jd", "srbp_paper", "jd+srbp_paper", "jd+jd_vel"])
    ap.add_argument("--classifier", default="svm_linear")
    ap.add_argument("--matrix", default="jd", help="representation whose permutations are read")
    ap.add_argument("--role-column", default=None,
                    help="per-sequence metadata column of the index naming who leads (A / B "
                         "or a participant), compared with the actor told from motion")
    args = ap.parse_args()
    res = args.results

    frames = pd.read_parquet(res / "frames" / args.dataset,
                             columns=["sequence_id", "label", "group", "frame", "person",
                                      "joint", "x", "y", "z"])
    act = actors(travel(frames[frames["joint"].isin(["torso", "l_foot", "r_foot", *HANDS])]))
    lines, by_class, mixed, n_sets = actor_section(act, args.dataset)
    gain_lines, gains = gains_section(res, args, by_class)
    mpath = res / "dtw" / args.dataset / f"{args.matrix}.unordered"
    swap_lines, swap = swap_section(mpath, args.matrix, act, by_class)
    role_lines, roles = [], {}
    if args.role_column:
        index = pd.read_parquet(res / "index" / f"{args.dataset}.parquet")
        role_lines, roles = recorded_roles_section(act, index, args.role_column)
    text = "\n".join(lines + gain_lines + swap_lines + role_lines) + "\n"
    print(text)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps({
        "command": f"python benchmarks/people_roles.py --results {res}",
        "dataset": args.dataset, "classifier": args.classifier, "actors": by_class,
        "sets_with_both_acting": mixed, "n_sets": n_sets, "accuracy_per_class": gains,
        "exchanged_order_wins": swap, **({"recorded_roles": roles} if roles else {}),
        "markdown": text}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
