"""sim.jsonable.finite: the one NaN-to-None cleaner every result and CLI payload goes through."""

import json
import math

import numpy as np

from sim.jsonable import finite, finite_float


def test_non_finite_numbers_become_null_at_any_depth() -> None:
    payload = {
        "speed": math.nan,
        "peak": np.float64(np.inf),
        "history": {"t": np.array([0.0, 0.01]), "v": np.array([1.5, np.nan, -np.inf])},
        "pair": (np.int64(3), -math.inf),
        "name": "gmh",
        "ok": True,
    }
    out = finite(payload)
    assert out == {
        "speed": None,
        "peak": None,
        "history": {"t": [0.0, 0.01], "v": [1.5, None, None]},
        "pair": [3, None],
        "name": "gmh",
        "ok": True,
    }
    json.dumps(out, allow_nan=False)  # raises on any NaN left behind


def test_rounding_applies_to_floats_only() -> None:
    assert finite([1.23456789, 7, np.nan], digits=3) == [1.235, 7, None]
    assert finite_float(np.float64(2.5)) == 2.5
    assert finite_float(math.nan) is None
