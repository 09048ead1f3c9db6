"""Per-feature-set value transforms applied before DTW (one per block of a representation).

A representation joins feature sets (blocks) frame by frame; each block may first be passed
through an elementwise transform of its per-frame values, applied *before* the block's scale
(``srbp dtw --scales``) or its fitted weight (``srbp dtw-folds``) and before the join:

``none``
    the values as extracted (the default).
``log1p``
    ``log(1 + v)``: compresses heavy tails, e.g. SRBP values (sums of inverse edge lengths,
    1/m per point; a few frames of touching bodies are many times larger than the rest). It
    needs every value to be greater than -1 (SRBP and JD are >= 0; RP's unit vectors are not a
    sensible input, and a component of exactly -1 is refused).

The transforms of a matrix are part of its parameter digest (see
:func:`srbp.dtw.blocks.join_digest`), so stored distances are never reused across transforms.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from srbp.errors import DTWInputError

#: name -> elementwise function (``none`` is the identity and is never called)
TRANSFORMS: dict[str, Callable[[np.ndarray], np.ndarray] | None] = {
    "none": None,
    "log1p": np.log1p,
}


def check_transforms(
    transforms: Sequence[str] | None, n_blocks: int, names: Sequence[str] | None = None
) -> list[str]:
    """The transforms of ``n_blocks`` blocks (default: all ``none``), validated.

    Raises :class:`DTWInputError` naming an unknown transform (and its block), or when the
    count differs from the number of blocks.
    """
    if not transforms:
        return ["none"] * n_blocks
    transforms = [str(t) for t in transforms]
    for b, t in enumerate(transforms):
        if t not in TRANSFORMS:
            what = f"block {b + 1}" + (f" ({names[b]})" if names and b < len(names) else "")
            raise DTWInputError(
                f"unknown transform {t!r} for {what}; choose from {', '.join(TRANSFORMS)}"
            )
    if len(transforms) != n_blocks:
        raise DTWInputError(f"{len(transforms)} --transforms for {n_blocks} --features blocks")
    return transforms


def is_identity(transforms: Sequence[str]) -> bool:
    """True when every transform is ``none`` (the digest then stays what it was without)."""
    return all(t == "none" for t in transforms)


def apply_transforms(
    per_block: list[list[np.ndarray]],
    transforms: Sequence[str],
    names: Sequence[str] | None = None,
    ids: Sequence[str] | None = None,
) -> list[list[np.ndarray]]:
    """``per_block[b][i]`` passed through ``transforms[b]`` (new arrays; ``none`` unchanged).

    Raises :class:`DTWInputError` naming the block and sequence when a value is outside the
    transform's domain (``log1p``: a value <= -1).
    """
    transforms = check_transforms(transforms, len(per_block), names)
    out = []
    for b, (seqs, t) in enumerate(zip(per_block, transforms, strict=True)):
        fn = TRANSFORMS[t]
        if fn is None:
            out.append(seqs)
            continue
        block = []
        for i, x in enumerate(seqs):
            if t == "log1p" and x.size and not (x > -1.0).all():
                who = f"block {b + 1}" + (f" ({names[b]})" if names else "")
                sid = f" sequence {ids[i]!r}" if ids is not None else f" sequence {i}"
                raise DTWInputError(
                    f"transform log1p needs values > -1; {who}{sid} has {float(x.min()):g}"
                )
            block.append(fn(x))
        out.append(block)
    return out
