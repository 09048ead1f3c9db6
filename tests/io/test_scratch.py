"""Scratch arrays (:mod:`srbp.io.scratch`): plain below the threshold, memory-mapped from an
unlinked file above it, the same values either way."""

from __future__ import annotations

import numpy as np
import pytest

from srbp.io import scratch


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.setenv(scratch.SCRATCH_ENV, str(tmp_path))
    return tmp_path


def test_small_arrays_are_plain_and_large_ones_mapped(folder, monkeypatch):
    monkeypatch.setenv(scratch.MIN_BYTES_ENV, str(1000 * 8))
    small = scratch.empty((10, 99))
    assert not scratch.is_mapped(small) and small.shape == (10, 99)
    big = scratch.full((10, 100), 2.5)
    assert scratch.is_mapped(big) and type(big) is np.ndarray
    assert big.flags.c_contiguous and big.flags.writeable and big.dtype == np.float64
    assert np.all(big == 2.5)
    big[3, 7] = -1.0
    assert big[3, 7] == -1.0 and big.sum() == 2.5 * 999 - 1.0
    assert list(folder.iterdir()) == []  # unlinked: nothing left behind, even on a crash


def test_default_threshold_and_every_array_with_zero(folder, monkeypatch):
    monkeypatch.delenv(scratch.MIN_BYTES_ENV, raising=False)
    assert scratch.min_bytes() == scratch.MIN_BYTES == 4 * 2**20
    assert not scratch.is_mapped(scratch.empty((724, 724)))  # 4.0 MiB - 1 row
    assert scratch.is_mapped(scratch.empty((725, 725)))
    monkeypatch.setenv(scratch.MIN_BYTES_ENV, "0")
    a = scratch.full((3, 4), -1, dtype=np.int16)
    assert scratch.is_mapped(a) and a.dtype == np.int16 and np.all(a == -1)
    assert not scratch.is_mapped(scratch.empty((0, 5)))  # nothing to map


@pytest.mark.parametrize("raw", ["lots", "-1", "1.5"])
def test_a_bad_threshold_is_one_line(folder, monkeypatch, raw):
    monkeypatch.setenv(scratch.MIN_BYTES_ENV, raw)
    with pytest.raises(ValueError, match=scratch.MIN_BYTES_ENV):
        scratch.empty((2, 2))


def test_a_missing_folder_names_it(tmp_path, monkeypatch):
    missing = tmp_path / "nowhere"
    monkeypatch.setenv(scratch.SCRATCH_ENV, str(missing))
    monkeypatch.setenv(scratch.MIN_BYTES_ENV, "0")
    with pytest.raises(OSError, match=f"scratch folder {missing}"):
        scratch.empty((4, 4))
