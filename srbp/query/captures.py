"""New captures for ``srbp query``: read with the ingest's readers, featurised like the library.

A capture is named by a path. Supported today: an SBU sequence (``skeleton_pos.txt``, or a
sequence folder holding one), read by :func:`srbp.datasets.sbu.read_file` with every check and
repair of the ingest (a rejected file raises its one-line
:class:`~srbp.errors.CaptureError`). Its features are computed by the feature code of the
library (:func:`srbp.features.featuresets.compute`, with the library's topology), NaN frames
interpolated as the DTW stage does, then transformed, scaled and joined as each representation
of the model says.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srbp.errors import CaptureError
from srbp.frames import Capture
from srbp.topology import Topology


@dataclass
class Featurised:
    """One capture's features: ``blocks[name]`` (T, K) float64 per feature set (NaN frames
    interpolated), ``columns[name]`` the column names, ``capture`` the capture itself."""

    capture: Capture
    blocks: dict[str, np.ndarray]
    columns: dict[str, list[str]]


def read_capture(path: str | Path) -> Capture:
    """Read one capture (see the module docstring); raises :class:`CaptureError`."""
    from srbp.datasets import sbu

    path = Path(path)
    if path.is_dir():
        file = path / sbu.FILE_NAME
        if not file.exists():
            raise CaptureError(path, f"a capture folder must hold {sbu.FILE_NAME}")
    elif path.exists():
        file = path
    else:
        raise CaptureError(path, "no such file or folder")
    if file.suffix.lower() != ".txt":
        raise CaptureError(file, "no reader for this capture format (supported: SBU "
                                 f"{sbu.FILE_NAME} or its sequence folder)")
    frames, pos, digest, repairs = sbu.read_file(file)
    return Capture(sequence_id=f"query/{path.name}", dataset="query", group="query",
                   label="", positions=pos, source_frames=frames, fps=sbu.FPS,
                   source=str(file), participants=("A", "B"), checksum=digest,
                   repairs=repairs)


def featurise(capture: Capture, feature_sets: Sequence[tuple[str, dict]],
              topology: Topology) -> Featurised:
    """Compute each ``(name, spec)`` feature set of ``capture`` as the features stage does."""
    from srbp.dtw.store import _fill_nan
    from srbp.features.featuresets import FeatureSpec, compute

    blocks, columns = {}, {}
    for name, spec in feature_sets:
        if name in blocks:
            continue
        values, cols, _ = compute(FeatureSpec.from_dict(spec), capture.positions, topology,
                                  capture.persons)
        valid = np.isfinite(values).all(axis=1)
        if not valid.any():
            raise CaptureError(capture.source, f"feature set {name}: no frame with finite "
                                               "features")
        if not valid.all():
            values = _fill_nan(values, np.arange(len(values), dtype=np.float64))
        blocks[name] = values
        columns[name] = cols
    return Featurised(capture, blocks, columns)
