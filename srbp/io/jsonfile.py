"""The package's one rule for JSON it writes: strict JSON, non-finite floats as ``null``.

``json.dumps`` writes NaN and infinities as the tokens ``NaN`` / ``Infinity``, which are not
JSON, and refuses NumPy scalars. :func:`json_safe` turns a value into one that standard JSON
holds: NaN, ``inf`` and ``-inf`` become ``None`` (``null``), NumPy integers and floats become
Python ones, tuples become lists and mapping keys strings, recursively. Every JSON file of the
package (metrics, selections, job summaries, model files) goes through it
(:func:`srbp.io.atomic.write_json_atomic`, :func:`srbp.query.model.save`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def json_safe(x: Any) -> Any:
    """``x`` with non-finite floats as ``None`` and NumPy scalars as Python ones, recursively
    (dicts get ``str`` keys, tuples become lists); anything else is returned as it is."""
    if isinstance(x, dict):
        return {str(k): json_safe(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [json_safe(v) for v in x]
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        return float(x) if math.isfinite(x) else None
    return x
