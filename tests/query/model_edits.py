"""Editing a saved model as someone who recomputes its digests would (tests and corpus)."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from srbp.query import model as qm


def resigned(path: Path, edit_meta: Callable[[dict], Any] | None = None,
             arrays: dict[str, np.ndarray] | None = None) -> Path:
    """Edit a saved model as someone who recomputes its digests would: ``edit_meta(meta)``
    changes ``model.json``, ``arrays`` (file name -> ndarray) replaces array files; the array
    listing and ``model_digest`` are recomputed, so only the content checks can refuse it."""
    meta = json.loads((path / "model.json").read_text())
    meta.pop("model_digest")
    for fname, a in (arrays or {}).items():
        qm._write_array(path, fname, a, meta["arrays"])
    if edit_meta is not None:
        edit_meta(meta)
    meta["model_digest"] = hashlib.sha256(qm._canonical(meta)).hexdigest()
    (path / "model.json").write_text(json.dumps(meta))
    return path
