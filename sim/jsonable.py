"""JSON-ready values: the one place where NaN and infinity become ``None`` (JSON ``null``).

Results carry NaN where a swing never reached the ball or a σ is undetermined; JSON has no NaN,
so every result, history and CLI payload passes through :func:`finite` on its way out.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def finite(obj: Any) -> Any:
    """``obj`` with every non-finite float replaced by None, recursively through dicts, lists,
    tuples and numpy arrays (which become lists); numpy scalars become Python numbers."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [finite(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return finite(obj.tolist())
    if isinstance(obj, np.generic):
        return finite(obj.item())
    return obj


def finite_float(x: float) -> float | None:
    """One number as a float, or None where it is NaN or infinite."""
    return float(x) if math.isfinite(x) else None
