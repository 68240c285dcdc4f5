"""Compile the kernels before the first swing needs them.

numba compiles :mod:`sim.chain` and :mod:`sim.integrate` on first use (several seconds) and keeps
the machine code in its on-disk cache (``__pycache__`` beside the sources, or
``NUMBA_CACHE_DIR``); a later process only loads it (a fraction of a second).  :func:`warm_up`
runs every path a fit, a search or a history takes — one swing, a parallel batch, sampled
states and the observations made from them — so that:

- at install time (``./dev``, the Dockerfile) it fills the on-disk cache, and nobody's first
  search waits for the compiler;
- at a service's start (a worker process before its first job) it loads the cached code, and
  the first job starts as fast as the hundredth.
"""

from __future__ import annotations

import time

import numpy as np

from sim.chain import LANES
from sim.presets import preset
from sim.simulate import simulate, simulate_batch


def warm_up() -> float:
    """Compile (or load from the cache) every kernel a fit, search or history uses; the
    seconds it took."""
    start = time.perf_counter()
    model, params = preset("gmh")
    simulate(model, params, sample=0.05)
    batch = simulate_batch(model, params, LANES + 1, t_samples=np.array([0.0, 0.1]))
    batch.positions()
    return time.perf_counter() - start
