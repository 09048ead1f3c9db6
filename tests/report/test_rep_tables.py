"""Table 1 beside the paper, confusion counts by hand, benchmark timings, summary skeleton."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from srbp.report.tables import (
    confusion_matrix,
    read_benchmarks,
    stage_timings,
    summary_markdown,
    table1_frame,
    table1_markdown,
)


def _metrics(rep: str, dataset: str, per_fold: dict[str, float]) -> dict:
    n = {f: 10 for f in per_fold}
    mean = float(np.mean(list(per_fold.values())))
    return {
        "representation": rep, "dataset": dataset, "n_sequences": 50, "n_tested": 50,
        "sequences_without_fold": [], "matrices": [f"{rep}.dtw"],
        "parameters": {"classifiers": ["svm_linear"], "C_select": "fixed", "C": 1.0},
        "classifiers": {"svm_linear": {
            "accuracy_per_fold": per_fold, "n_test_per_fold": n,
            "n_correct_per_fold": {f: round(10 * a) for f, a in per_fold.items()},
            "accuracy_mean_of_folds": mean, "accuracy_std_of_folds": 0.0,
            "accuracy_pooled": mean, "parameters": {"C_select": "fixed", "C": 1.0}}},
        "retrieval": {"mAP": 0.5, "P@1": 0.6, "P@5": 0.4, "P@10": 0.3},
        "step": None,
    }


def test_confusion_matrix_by_hand():
    cm = confusion_matrix(["a", "a", "b", "c", "c"], ["a", "b", "b", "a", "c"], ["a", "b", "c"])
    np.testing.assert_array_equal(cm, [[1, 1, 0], [0, 1, 0], [1, 0, 1]])
    assert np.trace(cm) / cm.sum() == pytest.approx(3 / 5)
    with pytest.raises(ValueError):
        confusion_matrix(["a"], ["q"], ["a", "b"])


def test_table1_rows_paper_numbers_and_gaps():
    ms = [_metrics("extra_rep", "sbu", {"1": 0.5, "2": 0.7}),
          _metrics("jd+srbp_paper", "sbu", {"1": 0.9, "2": 1.0}),
          _metrics("jd", "sbu_noisy", {"1": 0.8, "2": 0.9}),
          _metrics("jd", "sbu", {"1": 0.8, "2": 1.0}),
          _metrics("srbp_paper", "synthetic", {"1": 1.0, "2": 1.0})]
    t = table1_frame(ms)
    assert list(t["representation"]) == ["jd", "jd", "srbp_paper", "jd+srbp_paper", "extra_rep"]
    jd1 = t[(t.representation == "jd") & (t.dataset == "sbu")].iloc[0]
    assert jd1["paper_row"] == "JD" and jd1["paper_set"] == "Set 1"
    assert jd1["accuracy_pct"] == pytest.approx(90.0)
    assert jd1["paper_pct"] == 88.89
    assert jd1["gap_pct"] == pytest.approx(90.0 - 88.89)
    assert jd1["fold_1_pct"] == pytest.approx(80.0) and jd1["fold_2_pct"] == pytest.approx(100)
    jd2 = t[(t.representation == "jd") & (t.dataset == "sbu_noisy")].iloc[0]
    assert jd2["paper_pct"] == 89.75 and jd2["paper_set"] == "Set 2"
    both = t[t.representation == "jd+srbp_paper"].iloc[0]
    assert both["paper_pct"] == 93.90 and both["gap_pct"] == pytest.approx(95.0 - 93.90)
    syn = t[t.dataset == "synthetic"].iloc[0]
    assert syn["paper_row"] == "SRBP only" and np.isnan(syn["paper_pct"])
    assert pd.isna(t[t.representation == "extra_rep"].iloc[0]["paper_row"])
    # the mapping is a parameter
    t2 = table1_frame(ms, row_map={"extra_rep": "SRBP only"})
    assert t2[t2.representation == "extra_rep"].iloc[0]["paper_pct"] == 92.17
    md = table1_markdown(t)
    assert "Joint distance (JD) [Yun et al. 2012]" in md and "88.89" in md and "(extra)" in md
    assert "Set 1 (sbu): ours" in md and "Set 2 (sbu_noisy): paper" in md
    assert "90.00" in md and "1.11" in md  # ours and the gap for JD on Set 1


def test_benchmarks_and_summary(tmp_path):
    (tmp_path / "bench" / "dtw").mkdir(parents=True)
    (tmp_path / "bench" / "ingest").mkdir(parents=True)
    hdr = "s\th:m:s\tmax_rss\n"
    (tmp_path / "bench" / "dtw" / "jd.tsv").write_text(hdr + "10.5\t0:00:10\t100\n")
    (tmp_path / "bench" / "dtw" / "srbp.tsv").write_text(hdr + "2.0\t0:00:02\t300\n"
                                                         "4.0\t0:00:04\t200\n")
    (tmp_path / "bench" / "ingest" / "s01s02.tsv").write_text(hdr + "1.0\t0:00:01\t50\n")
    b = read_benchmarks(tmp_path / "bench")
    assert len(b) == 3
    st = stage_timings(b).set_index("stage")
    assert st.loc["dtw", "jobs"] == 2
    assert st.loc["dtw", "total_s"] == pytest.approx(10.5 + 3.0)  # repeats averaged
    assert st.loc["dtw", "max_rss_mb"] == 300
    ms = [_metrics("jd", "sbu", {"1": 0.8, "2": 1.0})]
    md = summary_markdown(ms, table1_frame(ms), "svm_linear", stage_timings(b),
                          notes="Our note.", outputs=["table1.md"])
    assert "Our note." in md and "| dtw | 2 | 13.50 |" in md and "88.89" in md
    assert "_(to be written by the lead)_" in summary_markdown(ms, table1_frame(ms),
                                                               "svm_linear")


def test_table1_both_people_protocols_side_by_side():
    un = _metrics("jd.unordered", "sbu", {"1": 0.9, "2": 1.0})
    un["people"] = "unordered"
    un_extra = _metrics("srbp_limb.unordered", "sbu", {"1": 0.7, "2": 0.8})
    un_extra["people"] = "unordered"
    ms = [un, _metrics("jd", "sbu", {"1": 0.8, "2": 1.0}), un_extra,
          _metrics("srbp_limb", "sbu", {"1": 0.6, "2": 0.7})]
    t = table1_frame(ms)
    assert list(t["representation"]) == ["jd", "jd.unordered", "srbp_limb",
                                         "srbp_limb.unordered"]
    assert list(t["people"]) == ["ordered", "unordered", "ordered", "unordered"]
    ju = t[t.representation == "jd.unordered"].iloc[0]
    assert ju["paper_row"] == "JD" and ju["base"] == "jd"
    assert ju["gap_pct"] == pytest.approx(95.0 - 88.89)
    md = table1_markdown(t)
    assert "people unordered" in md and "people in file order" in md
    row = next(line for line in md.splitlines() if line.startswith("| Joint distance"))
    assert row.split(" | ")[2:5] == ["90.00", "95.00", "88.89"]
    extra = next(line for line in md.splitlines() if "| srbp_limb |" in line)
    assert "65.00" in extra and "75.00" in extra
    # without unordered rows the table keeps its one-protocol layout
    assert "people unordered" not in table1_markdown(table1_frame(ms[1:2]))
