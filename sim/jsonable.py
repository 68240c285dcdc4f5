"""JSON-ready values: the one place where NaN and infinity become ``None`` (JSON ``null``).

Results carry NaN where a swing never reached the ball or a σ is undetermined; JSON has no NaN,
so every result, history and CLI payload passes through :func:`finite` on its way out.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def finite(obj: Any, digits: int | None = None) -> Any:
    """``obj`` with every non-finite float replaced by None, recursively through dicts, lists,
    tuples and numpy arrays (which become lists); numpy scalars become Python numbers, and
    with ``digits`` every float is rounded to that many decimals."""
    if isinstance(obj, float):
        if not math.isfinite(obj):
            return None
        return obj if digits is None else round(obj, digits)
    if isinstance(obj, dict):
        return {k: finite(v, digits) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [finite(v, digits) for v in obj]
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind != "f":
            return finite(obj.tolist(), digits)
        # Rounded as an array, and walked in Python only when there is a NaN to replace: a
        # what-if converts whole histories per slider move.
        a = obj if digits is None else np.round(obj, digits)
        values = a.tolist()
        return values if np.isfinite(a).all() else finite(values)
    if isinstance(obj, np.generic):
        return finite(obj.item(), digits)
    return obj


def finite_float(x: float) -> float | None:
    """One number as a float, or None where it is NaN or infinite."""
    return float(x) if math.isfinite(x) else None
