"""``srbp query`` reads captures in every dataset kind's format, with the library dataset's
settings as its index records them: the real CMU BVH takes against a library of kind ``bvh``
built from them (``config/cmu_pairs.yaml``), the same takes written as joint tables against a
library of kind ``table``, a BVH capture against the table library (``--capture-spec``), and the
readers' one-line errors (a truncated BVH, a table with a missing column) while the other
captures are still answered."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from srbp.cli import main
from srbp.frames import read_captures
from srbp.io.parquet import read_metadata
from srbp.query.captures import library_dataset, read_capture
from srbp.query.engine import Engine
from tests.cmu_tables import MB_TAKES, table_options, write_take_tables

REPO = Path(__file__).resolve().parents[2]


def cmu_entry(root: Path) -> dict:
    """The shipped CMU dataset (config/cmu_pairs.yaml), root pointed at ``root``."""
    entry = yaml.safe_load((REPO / "config" / "cmu_pairs.yaml").read_text())["datasets"]["cmu"]
    return {**entry, "root": str(root)}


def build_library(res: Path, dataset: str, entry: dict, groups: list[str]) -> Path:
    """``res`` = a study's results folder for ``dataset`` by the CLI: frames, index, JD
    features, the JD matrix and the model ``jd``."""
    spec = json.dumps(entry)
    frames = []
    for g in groups:
        out = res / "frames" / dataset / f"{g}.parquet"
        assert main(["ingest", "--dataset", dataset, "--spec", spec, "--group", g,
                     "--out", str(out)]) == 0
        frames.append(str(out))
    assert main(["index", "--dataset", dataset, "--spec", spec, "--frames", *frames,
                 "--out", str(res / "index" / f"{dataset}.parquet")]) == 0
    feats = [str(res / "features" / dataset / "jd" / f"{g}.parquet") for g in groups]
    assert main(["features", "--frames", *frames, "--out", *feats, "--name", "jd",
                 "--kind", "jd"]) == 0
    matrix = res / "dtw" / dataset / "jd"
    assert main(["dtw", "--features", *feats, "--name", "jd", "--quiet",
                 "--out", str(matrix)]) == 0
    model = {"dataset": dataset, "evaluation": "jd", "people": "ordered",
             "representations": [{"name": "jd", "matrix": str(matrix),
                                  "features": [{"name": "jd", "spec": {"kind": "jd"}}]}]}
    assert main(["model", "--index", str(res / "index" / f"{dataset}.parquet"),
                 "--spec", json.dumps(model), "--out", str(res / "models" / dataset / "jd"),
                 "--C-grid", "1", "--sigma-grid", "1"]) == 0
    return res


@pytest.fixture(scope="module")
def bvh_library(cmu_root: Path, tmp_path_factory) -> Path:
    return build_library(tmp_path_factory.mktemp("bvhlib") / "results", "cmu",
                         cmu_entry(cmu_root), ["s18s19", "s20s21", "s22s23"])


@pytest.fixture(scope="module")
def tables(cmu_root: Path, tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("tables")
    write_take_tables(cmu_root, root)
    return root


@pytest.fixture(scope="module")
def table_library(tables: Path, tmp_path_factory) -> Path:
    entry = table_options(tables, map_to="kinect15", fps_out=15)
    return build_library(tmp_path_factory.mktemp("tablib") / "results", "cmu_table", entry,
                         sorted(MB_TAKES))


def _answers(capsys, argv: list[str], out: Path) -> tuple[int, list[str], list[dict]]:
    capsys.readouterr()
    rc = main(["query", *argv, "--out", str(out)])
    err = [ln for ln in capsys.readouterr().err.splitlines() if ": error: " in ln]
    return rc, err, json.loads(out.read_text()) if out.exists() else []


def test_the_index_records_the_dataset_settings(bvh_library, cmu_root):
    meta = read_metadata(bvh_library / "index" / "cmu.parquet")
    entry = cmu_entry(cmu_root)
    assert meta["dataset_kind"] == "bvh"
    assert meta["dataset_settings"] == {k: v for k, v in entry.items() if k != "kind"}
    spec = library_dataset(bvh_library, "cmu")
    assert spec.kind == "bvh" and spec.options["map_to"] == "kinect15"


@pytest.mark.parametrize(("files", "sequence"), [
    (("20_11", "21_11"), "cmu/s20s21/high_five"),
    (("18_01", "19_01"), "cmu/s18s19/handshake"),  # 18_01's own fps and drop_frames
])
def test_bvh_takes_read_with_the_librarys_settings_find_themselves(
        bvh_library, cmu_root, files, sequence):
    """A take read as the library's ingest read it (CMU units, T-pose dropped, the per-file
    quirks of 18_01, kinect15, 15 fps): the very frames of the library; distance 0."""
    name = "+".join(str(cmu_root / f"{f}.bvh") for f in files)
    eng = Engine(bvh_library, "cmu", "jd", k=3)
    cap = read_capture(name, eng.reader)
    stored = {c.sequence_id: c for f in (bvh_library / "frames" / "cmu").glob("*.parquet")
              for c in read_captures(f)}
    np.testing.assert_array_equal(cap.positions, stored[sequence].positions)
    assert cap.sequence_id == f"query/{files[0]}.bvh+{files[1]}.bvh" and cap.fps == 15
    a = eng.answer(name)
    assert a.neighbours[0]["sequence_id"] == sequence
    assert a.neighbours[0]["distance"] == 0.0
    assert all(n["distance"] > 0 for n in a.neighbours[1:])
    assert a.predictions["svm_linear"]["label"] in eng.model.classes


def test_a_truncated_bvh_gets_one_line_and_the_others_are_answered(
        bvh_library, cmu_root, tmp_path, capsys):
    bad = tmp_path / "21_11.bvh"
    text = (cmu_root / "21_11.bvh").read_bytes()
    bad.write_bytes(text[: len(text) - 300])  # cut inside the last frame line
    good = f"{cmu_root / '22_07.bvh'}+{cmu_root / '23_07.bvh'}"
    rc, err, answers = _answers(capsys, [f"{cmu_root / '20_11.bvh'}+{bad}", good,
                                         "--library", str(bvh_library), "--dataset", "cmu"],
                                tmp_path / "a.json")
    assert rc == 2
    assert len(err) == 1, err
    assert err[0].startswith(f"srbp query: error: {bad}:")
    assert "truncated MOTION section: last frame 232 holds" in err[0]
    assert [a["capture"] for a in answers] == [good]
    assert answers[0]["neighbours"][0]["sequence_id"] == "cmu/s22s23/comforting"
    assert answers[0]["neighbours"][0]["distance"] == 0.0


def test_table_captures_against_a_table_library(table_library, tables, tmp_path, capsys):
    """Per-person table files read with the table library's settings (columns, cm, time
    column, cmu31_mb mapped to kinect15, 15 fps): each take finds itself at distance 0."""
    args = []
    for group, (label, _, _) in MB_TAKES.items():
        folder = tables / group / label
        args.append(f"{folder / f'{label}-A.csv'}+{folder / f'{label}-B.csv'}")
    rc, err, answers = _answers(capsys, [*args, "--library", str(table_library),
                                         "--dataset", "cmu_table"], tmp_path / "a.json")
    assert rc == 0 and err == []
    assert [a["neighbours"][0]["sequence_id"] for a in answers] == [
        f"cmu_table/{g}/{label}/{label}" for g, (label, _, _) in MB_TAKES.items()]
    assert [a["neighbours"][0]["distance"] for a in answers] == [0.0, 0.0]


def test_a_bvh_capture_against_the_table_library_with_capture_spec(
        table_library, cmu_root, tmp_path, capsys):
    """--capture-spec reads BVH takes for the table library: the same take (the tables were
    written from it) is nearest, at a distance of float rounding only."""
    spec = {"kind": "bvh", "topology": "cmu31_mb", "map_to": "kinect15", "units": "cmu",
            "drop_frames": [0], "fps_out": 15}
    take = f"{cmu_root / '20_11.bvh'}+{cmu_root / '21_11.bvh'}"
    rc, err, answers = _answers(capsys, [take, "--library", str(table_library),
                                         "--dataset", "cmu_table", "--capture-spec",
                                         json.dumps(spec)], tmp_path / "a.json")
    assert rc == 0 and err == []
    first, second = answers[0]["neighbours"][:2]
    assert first["sequence_id"] == "cmu_table/s20s21/high_five/high_five"
    assert first["distance"] < 1e-3 * second["distance"]
    # without map_to the captures are on another skeleton than the library's: one line
    rc, err, _ = _answers(capsys, [take, "--library", str(table_library), "--dataset",
                                   "cmu_table", "--capture-spec",
                                   json.dumps({**spec, "map_to": None})], tmp_path / "b.json")
    assert rc == 2 and len(err) == 1
    assert "are on topology cmu31_mb, the library 'cmu_table' on kinect15" in err[0]


def test_a_table_with_a_missing_column_gets_one_line(table_library, tables, tmp_path, capsys):
    folder = tmp_path / "bad"
    shutil.copytree(tables / "s20s21" / "high_five", folder)
    path = folder / "high_five-A.csv"
    lines = path.read_text().splitlines()
    k = lines[0].split(",").index("Head_z")
    path.write_text("\n".join(",".join(c for i, c in enumerate(ln.split(",")) if i != k)
                              for ln in lines) + "\n")
    good_dir = tables / "s22s23" / "comforting"
    good = f"{good_dir / 'comforting-A.csv'}+{good_dir / 'comforting-B.csv'}"
    rc, err, answers = _answers(capsys, [f"{path}+{folder / 'high_five-B.csv'}", good,
                                         "--library", str(table_library), "--dataset",
                                         "cmu_table"], tmp_path / "a.json")
    assert rc == 2
    assert err == [f"srbp query: error: {path}: missing column 'Head_z' (joint 'Head', axis z, "
                   "person 'A')"]
    assert [a["capture"] for a in answers] == [good]


def test_an_index_of_another_format_is_one_line(
        bvh_library, tmp_path):
    """An index whose metadata records no dataset kind and settings: one line asking for a
    rerun or --capture-spec (with which an SBU one still reads SBU captures, below)."""
    import pyarrow.parquet as pq

    lib = tmp_path / "results"
    shutil.copytree(bvh_library, lib)
    index = lib / "index" / "cmu.parquet"
    t = pq.read_table(index)
    meta = json.loads(t.schema.metadata[b"srbp"])
    del meta["dataset_kind"], meta["dataset_settings"]
    pq.write_table(t.replace_schema_metadata({b"srbp": json.dumps(meta).encode()}), index)
    from srbp.errors import ConfigError

    with pytest.raises(ConfigError, match=r"another format \(no dataset_kind, dataset_settings "
                                          r".*of dataset 'cmu'.*--capture-spec"):
        library_dataset(lib, "cmu")


def test_an_sbu_index_of_another_format_reads_sbu_captures_with_a_capture_spec(
        library, sbu_root, tmp_path):
    import pyarrow.parquet as pq

    from srbp.errors import ConfigError

    lib = tmp_path / "results"
    shutil.copytree(library, lib)
    index = lib / "index" / "sbu.parquet"
    t = pq.read_table(index)
    meta = json.loads(t.schema.metadata[b"srbp"])
    assert meta.pop("dataset_kind") == "sbu" and meta.pop("dataset_settings")["root"]
    pq.write_table(t.replace_schema_metadata({b"srbp": json.dumps(meta).encode()}), index)
    with pytest.raises(ConfigError, match=r"another format .*--capture-spec"):
        Engine(lib, "sbu", "jd")
    a = Engine(lib, "sbu", "jd", capture_spec={"kind": "sbu"}).answer(
        sbu_root / "s01s02" / "04" / "001")
    assert a.neighbours[0]["sequence_id"] == "sbu/s01s02/04/001"
    assert a.neighbours[0]["distance"] == 0.0


def test_a_capture_at_another_frame_rate_is_refused_or_resampled(
        bvh_library, cmu_root, tmp_path, capsys):
    """The real 120 fps takes against the 15 fps library: read without ``fps_out`` they are
    refused in one line naming both rates (the other capture still answered); ingested at
    120 fps and given as ``--frames``, they are resampled by the library's ``fps_out: 15``
    (the library's own frames: distance 0), and refused when the settings do not resample."""
    entry = cmu_entry(cmu_root)
    raw = {k: v for k, v in entry.items() if k != "fps_out"}
    take = f"{cmu_root / '20_11.bvh'}+{cmu_root / '21_11.bvh'}"
    good = f"{cmu_root / '22_07.bvh'}+{cmu_root / '23_07.bvh'}"
    lib = ["--library", str(bvh_library), "--dataset", "cmu"]
    capsys.readouterr()
    assert main(["query", take, *lib, "--capture-spec", json.dumps(raw),
                 "--out", str(tmp_path / "a.parquet")]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ": error: " in ln]
    assert len(err) == 1, err
    assert err[0].startswith(f"srbp query: error: {cmu_root / '20_11.bvh'}")
    assert "recorded at 120 fps, the library 'cmu' at 15 fps" in err[0]
    frames = tmp_path / "frames" / "s20s21.parquet"
    assert main(["ingest", "--dataset", "inbox", "--spec", json.dumps(raw), "--group",
                 "s20s21", "--out", str(frames)]) == 0
    assert read_metadata(frames)["fps"] == [120.0]
    capsys.readouterr()
    assert main(["query", "--frames", str(frames), *lib, "--out", str(tmp_path / "b.parquet")]
                ) == 0
    first = pd.read_parquet(tmp_path / "b.parquet").query("rank == 1")
    assert first["sequence_id"].tolist() == ["cmu/s20s21/high_five"]
    assert first["distance"].tolist() == [0.0]
    capsys.readouterr()
    assert main(["query", "--frames", str(frames), *lib, "--capture-spec", json.dumps(raw),
                 "--out", str(tmp_path / "c.parquet")]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ": error: " in ln]
    assert len(err) == 1 and "recorded at 120 fps, the library 'cmu' at 15 fps" in err[0], err
    rc, err, answers = _answers(capsys, [good, *lib], tmp_path / "d.json")
    assert rc == 0 and answers[0]["neighbours"][0]["distance"] == 0.0


# --------------------------------------------------------------- --capture-spec files, hints
def test_capture_spec_files_and_config_datasets(tmp_path, monkeypatch):
    """--capture-spec words: a config's dataset (its kind defaulting to the name, as in the
    workflow), a YAML file of an entry, KEY=VALUE merged after them; one line for a config
    without a dataset named, an unknown dataset or a missing file."""
    from srbp.errors import ConfigError
    from srbp.query.captures import capture_spec

    monkeypatch.chdir(REPO)
    cmu = capture_spec(["config/cmu_pairs.yaml:cmu", "fps_out=30"])
    assert cmu["kind"] == "bvh" and cmu["files"] == {"18_01.bvh": {"fps": 120,
                                                                   "drop_frames": []}}
    assert cmu["fps_out"] == 30 and cmu["topology"] == ["cmu31_mb", "cmu31_amc"]
    assert capture_spec(["config/config.yaml:sbu"])["kind"] == "sbu"
    entry = tmp_path / "takes.yaml"
    entry.write_text("kind: bvh\nunits: cmu\nmap_to: kinect15\n")
    assert capture_spec([str(entry), "{fps_out: 15}"]) == {"kind": "bvh", "units": "cmu",
                                                           "map_to": "kinect15", "fps_out": 15}
    for words, message in (
            (["config/cmu_pairs.yaml"], r"a configuration; name one of its datasets "
                                        r"\(synthetic, cmu\): --capture-spec "
                                        r"config/cmu_pairs\.yaml:NAME"),
            (["config/cmu_pairs.yaml:cmu2"], r"has no dataset 'cmu2' \(datasets: synthetic, "
                                             r"cmu\)"),
            (["nowhere.yaml"], r"--capture-spec nowhere\.yaml: no such file")):
        with pytest.raises(ConfigError, match=message):
            capture_spec(words)


@pytest.mark.slow
def test_a_cmu_take_against_the_sbu_library_in_one_command(library, cmu_root, tmp_path,
                                                            capsys, monkeypatch):
    """The README's recipe (from the repository's folder): the CMU handshake (18_01 with its
    own frame rate and no T-pose, 19_01) against the SBU library with --capture-spec
    config/cmu_pairs.yaml:cmu is answered; without it, one line suggesting the option; the
    entry as a YAML file without its topology (recognised from the joint names) gives the same
    answer."""
    monkeypatch.chdir(REPO)
    take = f"{cmu_root / '18_01.bvh'}+{cmu_root / '19_01.bvh'}"
    lib = ["--library", str(library), "--dataset", "sbu"]
    capsys.readouterr()
    rc = main(["query", take, *lib])
    err = [ln for ln in capsys.readouterr().err.splitlines() if ": error: " in ln]
    assert rc == 2 and len(err) == 1, err
    assert err[0].startswith(f"srbp query: error: {cmu_root / '18_01.bvh'}: a BVH file, but the "
                             "library's settings read kind sbu")
    assert ("--capture-spec '{kind: bvh, units: cmu, map_to: kinect15, fps_out: 15}'" in err[0]
            and "--capture-spec config/cmu_pairs.yaml:cmu" in err[0])
    rc, err, answers = _answers(capsys, [take, *lib, "--capture-spec",
                                         "config/cmu_pairs.yaml:cmu"], tmp_path / "a.json")
    assert rc == 0 and err == []
    (a,) = answers
    assert a["n_frames"] == 38  # 303 frames at 120 fps, at the library's 15 fps
    assert all(n["sequence_id"].startswith("sbu/") for n in a["neighbours"])
    entry = cmu_entry(cmu_root)
    del entry["topology"], entry["sequences"]
    spec = tmp_path / "cmu.yaml"
    spec.write_text(yaml.safe_dump(entry))
    rc, err, again = _answers(capsys, [take, *lib, "--capture-spec", str(spec)],
                              tmp_path / "b.json")
    assert rc == 0 and again[0]["neighbours"] == a["neighbours"]
    assert again[0]["predictions"] == a["predictions"]


def test_a_capture_in_another_format_is_refused_with_a_hint(cmu_root, sbu_root, tmp_path):
    """The format of a capture is told from its name and first line; one of another kind than
    the settings read is one line suggesting --capture-spec with an example."""
    from srbp.datasets.registry import DatasetSpec
    from srbp.errors import CaptureError
    from srbp.query.captures import read_capture, sniff_kind

    sbu_seq = sbu_root / "s01s02" / "04" / "001"
    notes = tmp_path / "notes.txt"
    notes.write_text("1,2,3\n")
    assert [sniff_kind(p) for p in (cmu_root / "18_01.bvh", sbu_seq, notes,
                                    tmp_path / "a.parquet")] == ["bvh", "sbu", None, None]
    (tmp_path / "a.csv").write_text("frame,x\n")
    assert sniff_kind(tmp_path / "a.csv") == "table"
    sbu = DatasetSpec.from_dict("sbu", {"kind": "sbu"})
    take = f"{cmu_root / '20_11.bvh'}+{cmu_root / '21_11.bvh'}"
    with pytest.raises(CaptureError, match=r"20_11\.bvh: a BVH file, but the library's settings "
                                           r"read kind sbu .*'\{kind: bvh, units: cmu, map_to: "
                                           r"kinect15, fps_out: 15\}'"):
        read_capture(take, sbu, [15.0])
    with pytest.raises(CaptureError, match=r"not 2 files; captures in another format need "
                                           r"--capture-spec"):
        read_capture(f"{notes}+{notes}", sbu)
    bvh = DatasetSpec.from_dict("cmu", cmu_entry(cmu_root))
    with pytest.raises(CaptureError, match=r"001: an SBU skeleton_pos\.txt or its folder, but "
                                           r"the library's settings read kind bvh .*"
                                           r"--capture-spec kind=sbu"):
        read_capture(sbu_seq, bvh)
