"""``srbp query`` reads only regular files: a FIFO or ``/dev/zero`` as a capture (or as a
``--frames`` file) is one line, never a wait, and the other captures are still answered."""

from __future__ import annotations

import os
import shutil

import pytest

from srbp.cli import main


@pytest.mark.parametrize("kind", ["fifo-file", "fifo-in-folder", "dev-zero"])
def test_a_capture_that_is_not_a_regular_file(library, sbu_root, tmp_path, capsys, kind):
    folder = tmp_path / "cap" / "001"
    shutil.copytree(sbu_root / "s03s04" / "02" / "001", folder)
    target = folder / "skeleton_pos.txt"
    target.unlink()
    if kind == "dev-zero":
        target.symlink_to("/dev/zero")
    else:
        os.mkfifo(target)  # nobody writes it: a blocking read would wait for ever
    named = target if kind == "fifo-file" else folder
    rc = main(["query", str(named), str(sbu_root / "s03s04" / "02" / "001"),
               "--library", str(library), "--dataset", "sbu", "--model", "jd"])
    assert rc == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if "error" in ln]
    what = "a character device" if kind == "dev-zero" else "a FIFO (named pipe)"
    assert err == [f"srbp query: error: {target}: cannot read file: not a regular file "
                   f"({what}); only regular files are read"]


def test_frames_file_that_is_a_fifo(library, tmp_path, capsys):
    fifo = tmp_path / "frames.parquet"
    os.mkfifo(fifo)
    rc = main(["query", "--library", str(library), "--dataset", "sbu", "--model", "jd",
               "--frames", str(fifo)])
    assert rc == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if "error" in ln]
    assert err == [f"srbp query: error: {fifo}: not a regular file (a FIFO (named pipe)); "
                   "only regular files are read"]
