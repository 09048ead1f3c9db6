"""A test-only reader of a BVH file's HIERARCHY (names, parents, offsets; no MOTION).

Used to check the built-in CMU topologies and maps against the real files independently of the
package's BVH reader: the rest pose (all rotations zero) is the cumulative sum of the offsets.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def read_hierarchy(path: Path) -> tuple[list[str], list[str | None], np.ndarray]:
    """``(names, parents, offsets (J, 3))`` of the joints (End Sites left out), file order."""
    tokens = path.read_text().split("MOTION")[0].split()
    names: list[str] = []
    parents: list[str | None] = []
    offsets: list[list[float]] = []
    stack: list[str | None] = []
    pending: str | None = None
    k = 0
    while k < len(tokens):
        tok = tokens[k]
        if tok in ("ROOT", "JOINT"):
            pending, k = tokens[k + 1], k + 2
            continue
        if tok == "End":
            pending, k = None, k + 2
            continue
        if tok == "{":
            if pending is not None:
                names.append(pending)
                parents.append(next((s for s in reversed(stack) if s is not None), None))
                offsets.append([np.nan] * 3)
            stack.append(pending)
            pending = None
        elif tok == "}":
            stack.pop()
        elif tok == "OFFSET" and stack and stack[-1] is not None and stack[-1] == names[-1]:
            offsets[-1] = [float(v) for v in tokens[k + 1 : k + 4]]
            k += 4
            continue
        k += 1
    return names, parents, np.array(offsets)


def rest_pose(path: Path) -> tuple[list[str], np.ndarray]:
    """``(names, (J, 3))`` joint positions with every rotation zero, file units."""
    names, parents, offsets = read_hierarchy(path)
    pos = np.zeros((len(names), 3))
    for j, parent in enumerate(parents):
        pos[j] = offsets[j] + (pos[names.index(parent)] if parent is not None else 0.0)
    return names, pos
