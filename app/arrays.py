"""Compact array storage.

A result from :mod:`sim` is a JSON tree whose bulky leaves are lists of numbers (histories,
residuals).  :func:`pack` splits such a tree in two:

* the *summary*: the tree with every numeric list removed (names, scalars, lists of strings,
  tables of records), stored in a JSON column;
* the *blob*: every numeric list as a little-endian float64 array in one compressed ``.npz``
  (``numpy.savez_compressed``), keyed by its path in the tree joined with ``/``
  (``history/head_speed``), stored in a ``LargeBinary`` column.

:func:`unpack` puts the tree back together.  A 1000-sample history of 16 channels is about
60 kB as JSON text and 40-100 kB raw; compressed float64 keeps full precision and is loaded
with ``allow_pickle=False`` so a blob can never execute code.

Non-finite floats (an infinite uncertainty, a NaN) are not valid JSON: they become ``null``
(:func:`sim.jsonable.finite`, the one cleaner of every JSON output).
"""

from __future__ import annotations

import io
from typing import Any

import numpy as np

from sim.jsonable import finite

SEP = "/"


def _numeric(value: Any) -> bool:
    """True for a non-empty (nested, rectangular) list of real numbers."""
    if not isinstance(value, (list, tuple)) or not value:
        return False
    try:
        arr = np.asarray(value)
    except ValueError:  # ragged
        return False
    return arr.dtype.kind in "fiu" and arr.ndim >= 1


def pack(tree: dict[str, Any]) -> tuple[dict[str, Any], bytes]:
    arrays: dict[str, np.ndarray] = {}

    def split(node: Any, path: str) -> Any:
        if isinstance(node, dict):
            kept = {}
            for key, child in node.items():
                child_path = f"{path}{SEP}{key}" if path else str(key)
                if isinstance(child, np.ndarray) or _numeric(child):
                    arrays[child_path] = np.asarray(child, dtype="<f8")
                else:
                    kept[str(key)] = split(child, child_path)
            return kept
        return finite(node)

    summary = split(tree, "")
    buf = io.BytesIO()
    # numpy's stub types **arrays as if a key could be its allow_pickle flag; keys are paths.
    np.savez_compressed(buf, **arrays)  # type: ignore[arg-type]
    return summary, buf.getvalue()


def load_arrays(blob: bytes) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(blob), allow_pickle=False) as npz:
        return {name: npz[name] for name in npz.files}


def unpack(summary: dict[str, Any], blob: bytes) -> dict[str, Any]:
    tree: dict[str, Any] = _deepcopy(summary)
    for path, arr in load_arrays(blob).items():
        node = tree
        *parents, leaf = path.split(SEP)
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = finite(arr.tolist())
    return tree


def _deepcopy(node: Any) -> Any:
    if isinstance(node, dict):
        return {k: _deepcopy(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_deepcopy(v) for v in node]
    return node
