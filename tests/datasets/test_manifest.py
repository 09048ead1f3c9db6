"""The dataset manifest: parsing, validation (one-line errors naming file and line), folds."""

from __future__ import annotations

from pathlib import Path

import pytest

from srbp.datasets import manifest as mf
from srbp.errors import CaptureError


def _write(tmp_path: Path, text: str, files: tuple[str, ...] = ("a.csv", "b.csv")) -> Path:
    for name in files:
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("x\n")
    path = tmp_path / "manifest.csv"
    path.write_text(text)
    return path


def test_per_person_files_offsets_segments_and_folds(tmp_path):
    path = _write(tmp_path, (
        "sequence,group,label,fold,file_A,offset_A,file_B,offset_B,participant_B,start,stop\n"
        "t1,g1,wave,2,a.csv,0,b.csv,1,s19,1,\n"
        "\n"
        "t2,g1,shake,,a.csv,,b.csv,,,10,20\n"
        "t3,g2,shake,,a.csv,,b.csv,,,,\n"
    ))
    m = mf.load(path)
    assert m.groups() == ["g1", "g2"]
    r1, r2, r3 = m.rows
    assert r1.persons == ("A", "B") and r1.files[1].offset == 1 and r1.files[0].offset == 0
    assert r1.files[0].path == tmp_path / "a.csv"
    assert r1.participants == ("", "s19")
    assert (r1.start, r1.stop, r2.start, r2.stop) == (1, None, 10, 20)
    assert r2.line == 4 and r2.fold == 2          # the group's fold holds for all its rows
    assert r3.fold is None
    assert r1.sequence_id("mine") == "mine/g1/t1"
    assert r1.segment(50) == slice(1, 50) and r2.segment(20) == slice(10, 20)
    assert m.fold_map() == {"g1": 2}
    assert m.files_of("g1") == [tmp_path / "a.csv", tmp_path / "b.csv"]
    assert m.labels() == ["shake", "wave"]


def test_one_file_per_sequence_base_and_unlabelled(tmp_path):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "rec.csv").write_text("x\n")
    path = tmp_path / "m.csv"
    path.write_text("group,sequence,file,fps\ng1,s1,rec.csv,30\n")
    m = mf.load(path, base=tmp_path / "data", labelled=False)
    (row,) = m.rows
    assert row.label == "" and row.files[0].person is None and row.fps == 30.0
    assert row.files[0].path == tmp_path / "data" / "rec.csv"


def test_segment_outside_its_recording_names_the_manifest_line(tmp_path):
    path = _write(tmp_path, "sequence,group,label,file_A,file_B,start,stop\n"
                            "s1,g1,wave,a.csv,b.csv,100,250\n")
    (row,) = mf.load(path).rows
    with pytest.raises(CaptureError) as exc:
        row.segment(200)
    assert str(exc.value) == (f"{path}:2: segment 100..250 of sequence 's1' is outside its "
                              "recording (200 frames: 0..200)")


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        ("", None, "manifest is empty"),
        ("sequence,group,label,file\n", None, "lists no sequences"),
        ("sequence,label,file\ns1,wave,a.csv\n", 1, "missing column 'group'"),
        ("sequence,group,file\ns1,g1,a.csv\n", 1, "missing column 'label'"),
        ("sequence,group,label\ns1,g1,wave\n", 1, "missing column 'file'"),
        ("sequence,group,label,file,file_A\ns1,g1,w,a.csv,a.csv\n", 1, "both 'file' and"),
        ("sequence,group,label,file,lable\ns1,g1,w,a.csv,x\n", 1, "unknown column 'lable'"),
        ("sequence,group,label,file,file\ns1,g1,w,a.csv,a.csv\n", 1, "appears twice"),
        ("sequence,group,label,file_A,offset_B\ns1,g1,w,a.csv,1\n", 1,
         "'offset_B' without 'file_B'"),
        ("sequence,group,label,file\ns1,g1,wave,missing.csv\n", 2,
         "file 'missing.csv'"),
        ("sequence,group,label,file\ns1,g1,,a.csv\n", 2, "column 'label' is empty"),
        ("sequence,group,label,file\ns1,g 1,w,a.csv\n", 2, "may hold only letters"),
        ("sequence,group,label,file\ns1,g1,w,a.csv\ns1,g1,v,b.csv\n", 3,
         "already listed on line 2"),
        ("sequence,group,label,fold,file\ns1,g1,w,1,a.csv\ns2,g1,w,2,b.csv\n", 3,
         "group 'g1' has fold 2 here and fold 1 on line 2"),
        ("sequence,group,label,fold,file\ns1,g1,w,one,a.csv\n", 2, "'one' is not an integer"),
        ("sequence,group,label,fold,file\ns1,g1,w,0,a.csv\n", 2, "0 is below 1"),
        ("sequence,group,label,file,start,stop\ns1,g1,w,a.csv,5,5\n", 2, "segment 5..5 is empty"),
        ("sequence,group,label,file_A,offset_A\ns1,g1,w,a.csv,-1\n", 2, "-1 is below 0"),
        ("sequence,group,label,file,fps\ns1,g1,w,a.csv,nan\n", 2, "not a positive number"),
        ("sequence,group,label,file\ns1,g1,w,a.csv,extra\n", 2, "5 cells, the header has 4"),
    ],
)
def test_bad_manifests(tmp_path, text, line, message):
    path = _write(tmp_path, text)
    with pytest.raises(CaptureError) as exc:
        mf.load(path)
    err = str(exc.value)
    where = f"{path}:{line}: " if line else f"{path}: "
    assert err.startswith(where), err
    assert message in err, err
    assert "\n" not in err


def test_unknown_person_column(tmp_path):
    path = _write(tmp_path, "sequence,group,label,file_A,file_C\ns1,g1,w,a.csv,b.csv\n")
    with pytest.raises(CaptureError, match=r"manifest.csv:1: column 'file_C' names unknown "
                                           r"person 'C' \(the dataset's persons are A, B\)"):
        mf.load(path, persons=["A", "B"])


def test_resolve_fold_map_order_of_precedence():
    groups = ["g2", "g1", "g3"]
    assert mf.resolve_fold_map(groups) == {"g1": 1, "g2": 2, "g3": 3}      # leave-one-group-out
    assert mf.resolve_fold_map(groups, config_folds={"g1": 1, "g2": 1}) == {"g1": 1, "g2": 1}
    assert mf.resolve_fold_map(groups, {"g1": 4}, {"g1": 1, "g3": 2}) == {"g1": 4, "g3": 2}


def test_non_strict_keeps_a_rows_problem_for_its_group(tmp_path):
    path = _write(tmp_path, "sequence,group,label,fold,file\n"
                            "s1,g1,wave,1,a.csv\n"
                            "s2,g2,wave,2,gone.csv\n"
                            "s3,g2,wave,2,b.csv\n"
                            "s4,g3,,3,b.csv\n")
    with pytest.raises(CaptureError, match=r"manifest.csv:3: file 'gone.csv'"):
        mf.load(path)
    m = mf.load(path, strict=False)
    assert m.groups() == ["g1", "g2", "g3"] and m.fold_map() == {"g1": 1}
    m.check("g1")
    with pytest.raises(CaptureError, match=r"manifest.csv:3: file 'gone.csv'"):
        m.check("g2")
    with pytest.raises(CaptureError, match=r"manifest.csv:5: column 'label' is empty"):
        m.check("g3")
    bad_group = _write(tmp_path, "sequence,group,label,file\ns1,g 1,wave,a.csv\n")
    with pytest.raises(CaptureError, match=r"manifest.csv:2: column 'group'"):
        mf.load(bad_group, strict=False)


# ------------------------------------------------------------------ reliability (issue 20)
def test_files_outside_the_root_are_refused_unless_allowed(tmp_path):
    root = tmp_path / "data"
    (root / "g").mkdir(parents=True)
    (root / "g" / "in.csv").write_text("x\n")
    (tmp_path / "secret.csv").write_text("x\n")
    (root / "g" / "link.csv").symlink_to(tmp_path / "secret.csv")
    (root / "g" / "inner.csv").symlink_to(root / "g" / "in.csv")  # a link inside: fine
    for name, what in [("../secret.csv", f"is outside the dataset root {root}"),
                       ("../../../../../../etc/passwd", "is outside the dataset root"),
                       (str(tmp_path / "secret.csv"), "is outside the dataset root"),
                       ("g/link.csv", f"is a link to {tmp_path / 'secret.csv'}, outside the "
                                      "dataset root")]:
        path = tmp_path / "m.csv"
        path.write_text(f"sequence,group,label,file\ns1,g,wave,g/in.csv\ns2,g,wave,{name}\n")
        with pytest.raises(CaptureError, match=rf"^{path}:3: column 'file': file '{name}' "
                           rf"{what}.*; set allow_outside_root: true to read it$"):
            mf.load(path, base=root)
        m = mf.load(path, base=root, allow_outside_root=True)
        assert m.rows[1].files[0].path.resolve().name in ("secret.csv", "passwd")
        kept = mf.load(path, base=root, strict=False)  # the row's group's problem
        with pytest.raises(CaptureError, match=f"{path}:3: column 'file'"):
            kept.check("g")
    path.write_text("sequence,group,label,file\ns1,g,wave,g/in.csv\ns2,g,wave,g/inner.csv\n")
    assert len(mf.load(path, base=root).rows) == 2


def test_manifest_folder_is_the_root_without_base(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "a.csv").write_text("x\n")
    path = tmp_path / "sub" / "m.csv"
    path.write_text("sequence,group,label,file\ns1,g,wave,../a.csv\n")
    with pytest.raises(CaptureError, match=rf"is outside the dataset root {tmp_path / 'sub'}"):
        mf.load(path)


def test_a_fifo_is_not_a_file(tmp_path):
    import os

    os.mkfifo(tmp_path / "a.csv")
    path = tmp_path / "m.csv"
    path.write_text("sequence,group,label,file\ns1,g,wave,a.csv\n")
    with pytest.raises(CaptureError, match=r"m\.csv:2: file 'a\.csv' \(.*\): not a regular file "
                                           r"\(a FIFO"):
        mf.load(path)
    os.mkfifo(tmp_path / "fifo.csv")
    with pytest.raises(CaptureError, match="cannot read manifest: not a regular file"):
        mf.load(tmp_path / "fifo.csv")


@pytest.mark.parametrize(("cells", "message"), [
    ("1_0,,", r"column 'fold': '1_0' is not an integer"),
    (",0_1,", r"column 'start': '0_1' is not an integer"),
    (",,\u0661", r"column 'stop': '\u0661' is not an integer"),
])
def test_digit_separators_are_not_numbers(tmp_path, cells, message):
    path = _write(tmp_path, f"sequence,group,label,file,fold,start,stop\ns1,g,w,a.csv,{cells}\n")
    with pytest.raises(CaptureError, match=rf"manifest\.csv:2: {message}$"):
        mf.load(path)
    fps = _write(tmp_path, "sequence,group,label,file,fps\ns1,g,w,a.csv,3_0\n")
    with pytest.raises(CaptureError, match=r"column 'fps': '3_0' is not a positive number"):
        mf.load(fps)
