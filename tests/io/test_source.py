"""Only regular files are read (:mod:`srbp.io.source`): a FIFO or a device is one line at once."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import pytest

from srbp.errors import CaptureError, ConfigError
from srbp.io.source import (
    NotRegularFileError,
    check_regular,
    plain_number,
    read_config_text,
    read_regular,
    read_source,
)


@pytest.fixture
def fifo(tmp_path: Path) -> Path:
    path = tmp_path / "skeleton_pos.txt"
    os.mkfifo(path)  # nobody writes it: a blocking open would wait for ever
    return path


def _in_thread(fn, *args):
    """Run ``fn(*args)`` in a daemon thread; what it raised (or returned) within 10 s."""
    out: list = []

    def run() -> None:
        try:
            out.append(fn(*args))
        except BaseException as exc:
            out.append(exc)

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(10)
    assert out, f"{fn.__name__} blocked on {args[0]}"
    return out[0]


def test_regular_file_is_read(tmp_path: Path) -> None:
    path = tmp_path / "a.txt"
    path.write_bytes(b"1,2,3\n")
    assert read_regular(path) == b"1,2,3\n"
    assert read_source(path) == b"1,2,3\n"
    check_regular(path)
    link = tmp_path / "link.txt"
    link.symlink_to(path)  # a symlink to a regular file is a regular file
    assert read_regular(link) == b"1,2,3\n"


def test_fifo_is_refused_without_blocking(fifo: Path) -> None:
    exc = _in_thread(read_source, fifo)
    assert isinstance(exc, CaptureError)
    assert str(exc) == (f"{fifo}: cannot read file: not a regular file (a FIFO (named pipe)); "
                        "only regular files are read")
    exc = _in_thread(read_config_text, fifo, "configuration file")
    assert isinstance(exc, ConfigError)
    assert str(exc).startswith(f"{fifo}: cannot read configuration file: not a regular file")
    with pytest.raises(NotRegularFileError, match="a FIFO"):
        check_regular(fifo)


def test_symlink_to_dev_zero_is_refused(tmp_path: Path) -> None:
    link = tmp_path / "skeleton_pos.txt"
    link.symlink_to("/dev/zero")  # reading it would never end
    with pytest.raises(CaptureError, match=r"not a regular file \(a character device\)"):
        read_source(link)
    with pytest.raises(NotRegularFileError, match="a character device"):
        check_regular(link)


def test_folder_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(CaptureError, match=r"cannot read file: not a regular file \(a folder\)"):
        read_source(tmp_path)
    with pytest.raises(CaptureError, match="cannot read manifest: No such file or directory"):
        read_source(tmp_path / "gone.csv", "manifest")
    with pytest.raises(ConfigError, match="cannot read YAML file: No such file"):
        read_config_text(tmp_path / "gone.yaml", "YAML file")


def test_config_text_must_be_utf8(tmp_path: Path) -> None:
    path = tmp_path / "c.yaml"
    path.write_bytes(b"a: \xff\n")
    with pytest.raises(ConfigError, match=r"not a UTF-8 text file \(byte 3\)"):
        read_config_text(path)


@pytest.mark.parametrize("token", ["1_0", "0.2_1", "1e1_0", "\u0661", "\uff11", "\u00b2"])
def test_what_float_takes_but_the_formats_do_not(token: str) -> None:
    assert not plain_number(token)


@pytest.mark.parametrize("token", ["10", "-0.5", "1e-5", "nan", " 1.5 ", "1.5\u00a0", "abc"])
def test_plain_number_texts(token: str) -> None:
    assert plain_number(token)  # ("abc" and "nan" are refused by the readers' own checks)
