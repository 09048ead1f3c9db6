"""NTU-like ``.skeleton`` files for the scale benchmark (``bench_scale.py``).

No NTU RGB+D file can be had here, so the scale study reads files written in the dataset's
format (:mod:`srbp.datasets.ntu`) from the synthetic generator's two-person motion
(:func:`srbp.datasets.synthetic.generate_group`) at NTU's frame rate and length: 30 fps,
40-100 frames (1.3-3.3 s, the range of NTU RGB+D's mutual actions; 20-50 frames at 15 fps
after the kind's resampling). Each generated kinect15 person is put on the Kinect v2 joints
(``tests/datasets/ntu_files.py``: the 15 joints the built-in map reads, the 10 others placed
from them) and written with two body ids per take.

Names ``SsssCcccPpppRrrrAaaa``: the performer is the set's first participant (``p01`` ->
``P001``; 40 participants, so the published cross-subject split applies), the action the NTU
mutual action of the synthetic class (:data:`ACTION_OF`), and setup, camera and replication
count the performer's sets (17 setups x 3 cameras x 2 replications, so every name is new).
Sets are taken in the generator's fixed order, one take per class, until ``n`` files exist;
the files of a given ``n`` and ``seed`` are always the same.
"""

from __future__ import annotations

import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # tests.datasets.ntu_files: the format's writer

from srbp.datasets.synthetic import (  # noqa: E402
    SyntheticSettings,
    generate_group,
    groups,
)
from tests.datasets.ntu_files import to_kinect25, two_person_frames, write  # noqa: E402

#: synthetic class -> NTU RGB+D mutual action (A050 punching/slapping ... A060 walking apart)
ACTION_OF = {"punching": 50, "kicking": 51, "pushing": 52, "hugging": 55,
             "exchanging_object": 56, "shaking_hands": 58, "approaching": 59, "departing": 60}
#: participants of the generator (the performers P001-P040 of NTU RGB+D)
PARTICIPANTS = 40


def settings(n: int, seed: int = 0) -> SyntheticSettings:
    """Generator settings for ``n`` takes: 30 fps, 40-100 frames, one take per class."""
    n_sets = min(PARTICIPANTS * (PARTICIPANTS - 1), -(-n // len(ACTION_OF)))
    return SyntheticSettings(seed=seed, n_participants=PARTICIPANTS, n_sets=n_sets,
                             sequences_per_class=1, fps=30.0, min_frames=40, max_frames=100)


def name_of(performer: int, count: int, action: int) -> str:
    """``SsssCcccPpppRrrrAaaa`` of the performer's ``count``-th set (0-based)."""
    setup, camera, rep = count % 17 + 1, (count // 17) % 3 + 1, count // 51 + 1
    return f"S{setup:03d}C{camera:03d}P{performer:03d}R{rep:03d}A{action:03d}.skeleton"


def generate(out: Path, n: int, seed: int = 0) -> list[Path]:
    """Write ``n`` NTU-like files into ``out`` (once: a folder holding them is reused);
    returns their paths, sorted."""
    done = out / f".complete-{n}-{seed}"
    if done.exists():
        return sorted(out.glob("*.skeleton"))
    out.mkdir(parents=True, exist_ok=True)
    cfg = settings(n, seed)
    written: list[Path] = []
    seen: dict[int, int] = {}
    for group in groups(cfg):
        performer = int(group[1:3])
        count = seen.get(performer, 0)
        seen[performer] = count + 1
        for cap in generate_group(group, cfg):
            if len(written) == n:
                break
            frames = two_person_frames(to_kinect25(cap.positions))
            written.append(write(out / name_of(performer, count, ACTION_OF[cap.label]), frames))
        if len(written) == n:
            break
    done.write_text(f"{len(written)} files\n")
    return sorted(written)


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    print(f"{len(generate(a.out, a.n, a.seed))} files in {a.out}")
