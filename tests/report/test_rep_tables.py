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


def _with_classifier(m: dict, clf: str, per_fold: dict[str, float]) -> dict:
    mean = float(np.mean(list(per_fold.values())))
    m["classifiers"][clf] = {**m["classifiers"]["svm_linear"], "accuracy_per_fold": per_fold,
                             "accuracy_mean_of_folds": mean, "accuracy_pooled": mean}
    return m


def test_extra_rows_sort_numerically():
    ms = [_metrics(f"srbp_paper_{cm}cm", "sbu", {"1": 0.5}) for cm in (11, 3, 5, 13)]
    assert list(table1_frame(ms)["representation"]) == [
        "srbp_paper_3cm", "srbp_paper_5cm", "srbp_paper_11cm", "srbp_paper_13cm"]
    from srbp.report.tables import natural_key

    assert sorted(["10", "inner CV", "0.1", "1"], key=natural_key) == ["0.1", "1", "10",
                                                                      "inner CV"]


def test_other_classifiers_are_compared_with_the_linear_svm_not_the_paper():
    m = _with_classifier(_metrics("jd", "sbu", {"1": 0.8, "2": 1.0}), "nn1",
                         {"1": 0.7, "2": 0.8})
    md = table1_markdown(table1_frame([m]))
    other = md[md.index("## Other classifiers"):]
    assert "| jd | sbu | nn1 | 75.00 | 75.00 | 90.00 | -15.00 |" in other
    assert "88.89" not in other  # the paper's linear-SVM figure is not set beside 1-NN


def test_synthetic_only_shows_only_what_applies():
    ms = [_metrics("jd", "synthetic", {"1": 0.8, "2": 1.0}),
          _metrics("srbp_paper", "synthetic", {"1": 0.9, "2": 1.0})]
    t = table1_frame(ms)
    md = table1_markdown(t)
    header = next(line for line in md.splitlines() if line.startswith("| Method"))
    assert header == "| Method | representation | synthetic: ours |"
    assert "| —" not in md.split("## Per fold")[0]
    summary = summary_markdown(ms, t, "svm_linear", notes="SBU: the gap is ...")
    assert "Paper vs ours" not in summary and "SBU: the gap is" not in summary
    assert "| jd | synthetic | 90.00 | 90.00 |" in summary
    sbu = [_metrics("jd", "sbu", {"1": 0.8, "2": 1.0})]
    assert "SBU: the gap is" in summary_markdown(sbu, table1_frame(sbu), "svm_linear",
                                                 notes="SBU: the gap is ...")


def test_a_dataset_with_an_added_set_is_flagged_beside_the_paper():
    from srbp.datasets.sbu import fold_map
    from srbp.report.tables import release_differences

    official = fold_map()
    ids = [f"sbu/{g}/01/001" for g in official] + ["sbu/s08s01/01/001"]
    folds = [official[g] for g in official] + [3]
    pred = pd.DataFrame({"sequence_id": ids, "dataset": "sbu", "fold": folds})
    m = _metrics("jd", "sbu", {"1": 0.8, "2": 1.0})
    assert release_differences([m], pred[:-1]) == []
    notes = release_differences([m], pred)
    assert len(notes) == 1 and "s08s01 in fold 3" in notes[0] and "Set 1" in notes[0]
    m["sequences_without_fold"] = ["sbu/s08s02/01/001"]
    notes = release_differences([m], pred[:-1])
    assert "s08s02 were ingested without a fold" in notes[0]
    md = table1_markdown(table1_frame([m]), release_notes=notes)
    assert "**Not the official release.**" in md
    assert "**Not the official release.**" in summary_markdown(
        [m], table1_frame([m]), "svm_linear", release_notes=notes)


def test_timings_are_rounded(tmp_path):
    (tmp_path / "features").mkdir()
    for k, s in enumerate((20.1, 20.95)):
        (tmp_path / "features" / f"j{k}.tsv").write_text(f"s\tmax_rss\n{s}\t100.123\n")
    st = stage_timings(read_benchmarks(tmp_path))
    assert st.loc[0, "total_s"] == 41.05 and "41.05," in st.to_csv(index=False)


def test_inbox_table_shows_the_answer_and_probability(tmp_path) -> None:
    """The inbox section shows each capture's answer (``unknown`` included) and calibrated
    probability; an answers file without those columns (written before them) still reads."""
    import pyarrow as pa

    from srbp.io.parquet import with_metadata, write_atomic
    from srbp.report.tables import inbox_markdown

    rows = {"capture": ["inbox/b1", "inbox/b2"], "rank": [1, 1],
            "predicted_label": ["hugging", "kicking"], "classifier": ["svm_linear"] * 2,
            "sequence_id": ["sbu/s01s02/06/001", "sbu/s03s04/02/001"],
            "label": ["hugging", "kicking"], "distance": [1.5, 9.25],
            "person_order": ["as recorded", "A=B"]}
    meta = {"dataset": "sbu", "model": "selected", "k": 1, "captures": 2, "new": 2,
            "reused": 0, "rejected": 0}
    old = write_atomic(with_metadata(pa.table(rows), meta), tmp_path / "old" / "sbu.parquet")
    new = write_atomic(with_metadata(pa.table({**rows, "answer": ["hugging", "unknown"],
                                               "probability": [0.91, None]}), meta),
                       tmp_path / "new" / "sbu.parquet")
    text = "\n".join(inbox_markdown([new]))
    assert "| capture | answer | predicted | classifier | probability |" in text
    assert "| inbox/b1 | hugging | hugging | svm_linear | 0.91 |" in text
    assert "| inbox/b2 | unknown | kicking | svm_linear | - |" in text
    text = "\n".join(inbox_markdown([old]))
    assert "| capture | predicted | classifier | nearest library sequence |" in text
    assert "| inbox/b2 | kicking | svm_linear | sbu/s03s04/02/001 |" in text
