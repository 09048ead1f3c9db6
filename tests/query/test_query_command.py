"""``srbp query`` on the real mini library: neighbours, prediction, outputs, bad captures."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import duckdb
import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from srbp.cli import main
from srbp.query.engine import Engine

PNG = b"\x89PNG\r\n\x1a\n"


def test_a_library_sequence_finds_itself_and_is_classified(library, sbu_root):
    """A capture that is in the library: distance 0 to itself, its distances equal the
    stored DTW matrix's row, and the model's decision is the model's on that row."""
    eng = Engine(library, "sbu", "jd+rp", k=5)
    seq = "sbu/s01s02/04/001"
    a = eng.answer(sbu_root / "s01s02" / "04" / "001")
    assert a.neighbours[0]["sequence_id"] == seq and a.neighbours[0]["distance"] == 0.0
    assert a.neighbours[0]["label"] == "pushing" and a.neighbours[0]["group"] == "s01s02"
    from srbp.evaluate.inputs import read_matrix

    for r, d in zip(eng.reps, a.distances, strict=True):
        ids, D = read_matrix(library / "dtw" / "sbu" / r.rep.name)
        np.testing.assert_allclose(d, D[ids.index(seq)], rtol=1e-9, atol=1e-9)
    dec, _ = eng.model.decide([D_row[eng.train_pos][None, :] for D_row in a.distances])
    assert a.predictions["svm_linear"]["decision"] == dict(zip(eng.model.classes,
                                                               dec[0].tolist(), strict=True))
    assert set(a.predictions) == {"svm_linear", "svm_rbf_dtw", "nn1"}


def test_query_command_outputs(library, sbu_root, tmp_path, capsys):
    caps = [str(sbu_root / "s03s04" / "01" / "001"),
            str(sbu_root / "s03s04" / "06" / "001" / "skeleton_pos.txt")]
    out = tmp_path / "a.parquet"
    rc = main(["query", *caps, "--library", str(library), "--dataset", "sbu", "--model", "jd",
               "--k", "4", "--out", str(out), "--plot", str(tmp_path / "q.png")])
    assert rc == 0
    text = capsys.readouterr().out
    assert "rank" in text and "svm_linear" in text
    t = pq.read_table(out)
    assert t.num_rows == 8 and pq.read_schema(out).field("distance").metadata
    df = duckdb.sql(f"select capture, count(*) n, min(distance) d from '{out}' "
                    "group by capture").df()
    assert sorted(df["n"]) == [4, 4] and (df["d"] > 0).all()
    assert (tmp_path / "q.png").read_bytes()[:8] == PNG
    assert (tmp_path / "q-2.png").read_bytes()[:8] == PNG
    js = tmp_path / "a.json"
    assert main(["query", caps[0], "--library", str(library), "--dataset", "sbu",
                 "--model", "jd", "--out", str(js)]) == 0
    got = json.loads(js.read_text())
    assert got[0]["neighbours"][0]["rank"] == 1 and len(got[0]["neighbours"]) == 10
    assert got[0]["prediction"] in got[0]["predictions"]["svm_linear"]["decision"]
    prq = pd.read_parquet(out)
    first = prq[prq["capture"] == caps[0]].sort_values("rank")
    assert [n["sequence_id"] for n in got[0]["neighbours"][:4]] == list(first["sequence_id"])


def test_a_rejected_capture_gets_one_line_and_the_others_are_answered(
        library, sbu_root, tmp_path, capsys):
    bad = tmp_path / "bad" / "001"
    shutil.copytree(sbu_root / "s03s04" / "02" / "001", bad)
    lines = (bad / "skeleton_pos.txt").read_text().splitlines(keepends=True)
    parts = lines[6].split(",")
    parts[20] = "nan"
    lines[6] = ",".join(parts)
    (bad / "skeleton_pos.txt").write_text("".join(lines))
    out = tmp_path / "a.json"
    rc = main(["query", str(bad), str(sbu_root / "s03s04" / "02" / "001"),
               "--library", str(library), "--dataset", "sbu", "--model", "jd",
               "--out", str(out)])
    assert rc == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if "error" in ln]
    assert err == [f"srbp query: error: {bad / 'skeleton_pos.txt'}:7: value 21 is not finite "
                   "(nan)"]
    assert len(json.loads(out.read_text())) == 1


def test_missing_or_tampered_model_is_one_line(library, tmp_path, capsys):
    assert main(["query", "x", "--library", str(library), "--dataset", "sbu",
                 "--model", "nope"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no such model" in err[0]
    lib = tmp_path / "results"
    shutil.copytree(library, lib)
    arr = next((lib / "models" / "sbu" / "jd" / "arrays").glob("svm_linear.xtr.npy"))
    arr.write_bytes(arr.read_bytes()[:100])
    assert main(["query", "x", "--library", str(lib), "--dataset", "sbu",
                 "--model", "jd"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "truncated" in err[0]


def test_library_features_other_than_the_model_are_refused(library, tmp_path, capsys):
    lib = tmp_path / "results"
    shutil.copytree(library, lib)
    f = next((lib / "features" / "sbu" / "jd").glob("*.parquet"))
    t = pq.read_table(f)
    meta = json.loads(t.schema.metadata[b"srbp"])
    meta["params_digest"] = "0" * 16
    for g in (lib / "features" / "sbu" / "jd").glob("*.parquet"):
        tg = pq.read_table(g)
        pq.write_table(tg.replace_schema_metadata({b"srbp": json.dumps(meta).encode()}), g)
    assert main(["query", "x", "--library", str(lib), "--dataset", "sbu",
                 "--model", "jd"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "retrain the model" in err[0]


@pytest.mark.parametrize("bad", ["missing", "folder"])
def test_bad_capture_paths(library, tmp_path, capsys, bad):
    p = tmp_path / "nothing"
    if bad == "folder":
        p.mkdir()
    assert main(["query", str(p), "--library", str(library), "--dataset", "sbu",
                 "--model", "jd"]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if "error" in ln]
    assert len(err) == 1 and str(p) in err[0]
    assert Path(p).name in err[0]


def test_frames_input_and_previous_answers_are_reused(library, tmp_path, capsys):
    """--frames answers every ingested sequence; --previous copies the unchanged ones."""
    frames = sorted((library / "frames" / "sbu").glob("*.parquet"))
    out1, out2 = tmp_path / "a1.parquet", tmp_path / "a2.parquet"
    base = ["query", "--library", str(library), "--dataset", "sbu", "--model", "jd", "--k", "3"]
    assert main([*base, "--frames", str(frames[0]), "--out", str(out1)]) == 0
    first = pd.read_parquet(out1)
    n0 = first["capture"].nunique()
    assert n0 == len(first) // 3 and (first["checksum"].str.len() == 64).all()
    assert (first.groupby("capture")["distance"].min() == 0.0).all()  # each finds itself
    capsys.readouterr()
    assert main([*base, "--frames", str(frames[0]), str(frames[1]), "--previous", str(out1),
                 "--out", str(out2)]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    second = pd.read_parquet(out2)
    assert summary["reused"] == n0 and summary["answered"] == second["capture"].nunique() - n0
    from srbp.io.parquet import read_metadata

    meta = read_metadata(out2)
    assert meta["new"] == summary["answered"] and meta["reused"] == n0
    again = second[second["capture"].isin(first["capture"])].reset_index(drop=True)
    pd.testing.assert_frame_equal(again, first.sort_values(["capture", "rank"],
                                                           ignore_index=True))
    # another model: nothing is reused
    capsys.readouterr()
    assert main(["query", "--library", str(library), "--dataset", "sbu", "--model", "jd+rp",
                 "--k", "3", "--frames", str(frames[0]), "--previous", str(out1),
                 "--out", str(tmp_path / "a3.parquet")]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["reused"] == 0


def test_packed_library_copy_is_used_and_renewed(library, sbu_root, tmp_path):
    """The second engine reads the packed copy; a changed feature file makes a new one."""
    lib = tmp_path / "results"
    shutil.copytree(library, lib)
    capture = sbu_root / "s03s04" / "04" / "001"
    first = Engine(lib, "sbu", "jd").answer(capture)
    copies = sorted((lib / "cache" / "query" / "sbu").glob("jd.*.npz"))
    assert len(copies) == 1
    second = Engine(lib, "sbu", "jd").answer(capture)
    assert second.neighbours == first.neighbours
    np.testing.assert_array_equal(second.distances[0], first.distances[0])
    f = next((lib / "features" / "sbu" / "jd").glob("*.parquet"))
    f.write_bytes(f.read_bytes())  # same content, new modification time
    third = Engine(lib, "sbu", "jd").answer(capture)
    assert third.neighbours == first.neighbours
    now = sorted((lib / "cache" / "query" / "sbu").glob("jd.*.npz"))
    assert len(now) == 1 and now != copies


def test_packed_library_copy_edited_in_place_is_rebuilt(library, sbu_root, tmp_path, caplog):
    """Rewriting the packed copy's ``.npz`` in place (same name, other frames) does not match
    the digest its ``.json`` records: one log line, the copy rebuilt, the same answer; a
    ``.json`` without the digest likewise."""
    lib = tmp_path / "results"
    shutil.copytree(library, lib)
    capture = sbu_root / "s03s04" / "04" / "001"
    first = Engine(lib, "sbu", "jd").answer(capture)
    (npz,) = (lib / "cache" / "query" / "sbu").glob("jd.*.npz")
    with np.load(npz) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["frames"] = arrays["frames"] * 1.5
    np.savez(npz, **arrays)
    caplog.clear()
    second = Engine(lib, "sbu", "jd").answer(capture)
    assert [r.getMessage() for r in caplog.records if "query library copy" in r.getMessage()
            ] == [f"{npz}: repaired: query library copy does not match its recorded digest, "
           "rebuilt"]
    assert second.neighbours == first.neighbours
    np.testing.assert_array_equal(second.distances[0], first.distances[0])
    meta = npz.with_suffix(".json")
    info = json.loads(meta.read_text())
    del info["npz_sha256"]
    meta.write_text(json.dumps(info))
    caplog.clear()
    third = Engine(lib, "sbu", "jd").answer(capture)
    assert any("does not match its recorded digest" in r.getMessage() for r in caplog.records)
    np.testing.assert_array_equal(third.distances[0], first.distances[0])


def test_library_copy_key_does_not_depend_on_the_library_path(library, tmp_path):
    """The same feature files reached through another path (a copy keeping names, sizes and
    modification times, as a bind mount does) have the same key, so querying through the
    second path does not replace (delete) the first path's copy."""
    from srbp.query.library_cache import cache_key

    src = sorted((library / "features" / "sbu" / "jd").glob("*.parquet"))
    other = tmp_path / "mnt" / "features" / "sbu" / "jd"
    other.mkdir(parents=True)
    for f in src:
        shutil.copy2(f, other / f.name)
    twin = [other / f.name for f in src]
    assert cache_key({"name": "jd"}, [src]) == cache_key({"name": "jd"}, [twin])
    (lib2 := tmp_path / "link").symlink_to(library)
    eng = Engine(lib2, "sbu", "jd")
    assert eng.reps[0].ids
    assert len(list((library / "cache" / "query" / "sbu").glob("jd.*.npz"))) == 1


def test_querying_through_a_bind_mount_keeps_the_first_paths_copy(library, tmp_path):
    """The library queried at its path, then through a bind mount of it (a private mount
    namespace: ``unshare -m``; skipped where that is not permitted): the first path's packed
    copy is still there, and the second query used it (no second copy)."""
    import subprocess
    import sys

    lib = tmp_path / "results"
    shutil.copytree(library, lib)
    Engine(lib, "sbu", "jd")
    cache = lib / "cache" / "query" / "sbu"
    first = sorted(p.name for p in cache.iterdir())
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    code = (f"from srbp.query.engine import Engine; Engine({str(mnt)!r}, 'sbu', 'jd')")
    try:
        res = subprocess.run(["unshare", "-m", "sh", "-c",
                              f"mount --bind '{lib}' '{mnt}' && '{sys.executable}' -c \"{code}\""],
                             capture_output=True, text=True, timeout=300)
    except FileNotFoundError:
        pytest.skip("no unshare")
    if res.returncode != 0 and ("mount" in res.stderr or "unshare" in res.stderr):
        pytest.skip(f"bind mounts not permitted: {res.stderr.strip()[-200:]}")
    assert res.returncode == 0, res.stderr[-2000:]
    assert sorted(p.name for p in cache.iterdir()) == first


def test_plotted_poses_share_one_scale(library, sbu_root):
    """``--plot``: every pose panel has the same width and height in metres (the capture and
    its neighbours compared at one scale), in the plane of the two people, heights along the
    vertical axis."""
    import matplotlib

    matplotlib.use("Agg")
    from unittest import mock

    from srbp.query import plot as qplot

    eng = Engine(library, "sbu", "jd", k=3)
    a = eng.answer(sbu_root / "s01s02/04/001")
    seen = []
    real = qplot._draw_pose

    def spy(ax, xy, topology, title, limits):
        real(ax, xy, topology, title, limits)
        seen.append((ax.get_xlim(), ax.get_ylim()))

    with mock.patch.object(qplot, "_draw_pose", spy):
        qplot.plot_answer(eng, a, library.parent / "plot-scale.png")
    widths = {round(x1 - x0, 9) for (x0, x1), _ in seen}
    heights = {round(y1 - y0, 9) for _, (y0, y1) in seen}
    assert len(seen) == 4 and len(widths) == 1 and len(heights) == 1
    xy = qplot.project_pose(a.features.capture.positions[0], eng.topology)
    pos = a.features.capture.positions[0]
    np.testing.assert_allclose(xy[..., 1], pos[..., eng.topology.vertical_axis]
                               * eng.topology.vertical_sign)
