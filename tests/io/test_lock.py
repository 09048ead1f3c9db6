"""Advisory locks between real processes (srbp.io.lock)."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest

from srbp.io.lock import (
    LockHeldError,
    exclusive,
    hold_results_lock,
    lock_path,
    results_lock_target,
)

HOLD = """
import sys, time
from srbp.io.lock import hold_results_lock
hold_results_lock(sys.argv[1])
print("held", flush=True)
time.sleep(120)
"""


def _holder(results: Path) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(results)], stdout=subprocess.PIPE,
                            text=True)
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_results_lock_refuses_a_second_process_and_dies_with_its_holder(tmp_path: Path) -> None:
    results = tmp_path / "results"
    proc = _holder(results)
    try:
        with (pytest.raises(LockHeldError) as info,
              exclusive(results_lock_target(results), wait=False, what="results folder")):
            pass
        msg = str(info.value)
        assert f"pid {proc.pid}" in msg and str(results) in msg and "\n" not in msg
    finally:
        proc.kill()  # SIGKILL: the kernel releases the lock, the stale file blocks no one
        proc.wait()
    run_lock = lock_path(results_lock_target(results))
    assert run_lock.exists() and run_lock.parent == results  # inside the results folder
    assert hold_results_lock(results) == run_lock
    assert hold_results_lock(results) == run_lock  # again: a no-op


def test_exclusive_waits_for_the_holder(tmp_path: Path) -> None:
    target = tmp_path / "m"
    proc = subprocess.Popen(
        [sys.executable, "-c",
         "import sys, time\nfrom srbp.io.lock import exclusive\n"
         "with exclusive(sys.argv[1]):\n    print('held', flush=True)\n    time.sleep(1.5)\n",
         str(target)], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"
    t0 = time.monotonic()
    with exclusive(target, wait=True):
        waited = time.monotonic() - t0
    proc.wait()
    assert waited > 0.5  # it held the lock for 1.5 s after saying so
