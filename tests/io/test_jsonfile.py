"""One rule for the JSON the package writes: strict JSON, non-finite floats as null."""

from __future__ import annotations

import json
import math

import numpy as np

from srbp.io.atomic import write_json_atomic
from srbp.io.jsonfile import json_safe


def test_json_safe_writes_non_finite_floats_as_null_and_numpy_scalars_as_numbers() -> None:
    value = {1: [np.float64("nan"), math.inf, -math.inf, np.int64(3), np.float32(0.5)],
             "t": (True, None, "x", 2, 2.5)}
    assert json_safe(value) == {"1": [None, None, None, 3, 0.5],
                                "t": [True, None, "x", 2, 2.5]}
    assert type(json_safe(np.int64(3))) is int and type(json_safe(np.float64(1.0))) is float


def test_write_json_atomic_writes_strict_json(tmp_path) -> None:
    path = write_json_atomic({"a": float("nan"), "b": [np.int32(1), 1.5]}, tmp_path / "x.json")
    text = path.read_text()
    assert text == '{\n  "a": null,\n  "b": [\n    1,\n    1.5\n  ]\n}\n'
    assert json.loads(text, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))
