"""Freed heap pages go back to the operating system (:mod:`srbp.memory`)."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest

from srbp.memory import release_free_memory

STATUS = Path("/proc/self/status")


def anonymous_mib() -> float:
    """This process's resident anonymous memory (``RssAnon``), MiB."""
    m = re.search(r"^RssAnon:\s+(\d+) kB", STATUS.read_text(), re.M)
    assert m is not None
    return int(m.group(1)) / 1024


@pytest.mark.skipif(not sys.platform.startswith("linux") or not STATUS.exists(),
                    reason="RssAnon is Linux's")
def test_freed_small_blocks_are_returned():
    if not release_free_memory():
        pytest.skip("not glibc: nothing to release")
    # 4,000 blocks of 64 KiB (below any mmap threshold: they come from the heap), every
    # other one freed: 125 MiB of holes the heap keeps until they are released
    blocks = [np.ones(8192) for _ in range(4000)]
    del blocks[::2]
    held = anonymous_mib()
    assert release_free_memory()
    assert anonymous_mib() < held - 60.0
    assert all(float(b[0]) == 1.0 for b in blocks)  # what is still held is untouched


@pytest.mark.skipif(not sys.platform.startswith("linux") or not STATUS.exists(),
                    reason="RssAnon is Linux's")
def test_arrow_pool_pages_are_returned(tmp_path):
    """Batches decoded from a Parquet file, as a matrix read decodes them, and dropped: Arrow's
    pool keeps their pages until it is told to release them."""
    pa = pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq

    n = 1 << 22
    path = tmp_path / "rows.parquet"
    pq.write_table(pa.table({"i": np.arange(n, dtype=np.int64) % 5000,
                             "d": np.linspace(0.0, 1.0, n)}), path, row_group_size=1 << 16)
    release_free_memory()
    for batch in pq.ParquetFile(path).iter_batches(batch_size=1 << 20):
        assert batch.num_rows > 0
    del batch
    held = anonymous_mib()
    assert anonymous_mib() > held - 5.0  # not released on its own
    release_free_memory()
    assert anonymous_mib() < held - 30.0
