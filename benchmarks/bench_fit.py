"""Benchmark of identification and search: wall time and simulations used.

- a full shoulder-arm-club fit of one synthetic recording (G. M. Hunt, 3 mm noise), started
  20 % off, global stage (τ_a1 scan and restarts) included — target ≤ 3 s;
- the near-optimal search (free="paper") for the same golfer — target ≤ 1 s.

    .venv/bin/python benchmarks/bench_fit.py [--golfer gmh] [--repeat 3] [--json]

The first call of each compiles nothing (numba caches to disk) but is reported apart: the
figures are the best of ``--repeat`` warm runs.
"""

from __future__ import annotations

import argparse
import json
import time

from sim.fit import fit
from sim.optimize import optimize
from sim.presets import VECTOR_NAMES, preset
from sim.synth import synthesize

FIT_TARGET_S = 3.0
SEARCH_TARGET_S = 1.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--golfer", default="gmh")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    model, params = preset(args.golfer)
    rec = synthesize(model, params, noise_mm=3.0, seed=1)
    start = {
        **params,
        **{k: params[k] * (1.0 + 0.2 * (-1) ** i) for i, k in enumerate(VECTOR_NAMES)},
    }

    t0 = time.perf_counter()
    fit(rec, model, start=start)
    optimize(model, params)
    cold = time.perf_counter() - t0

    fits, searches = [], []
    for _ in range(args.repeat):
        t = time.perf_counter()
        r = fit(rec, model, start=start)
        fits.append((time.perf_counter() - t, r.n_simulations))
        t = time.perf_counter()
        o = optimize(model, params)
        searches.append((time.perf_counter() - t, o.n_simulations))
    fit_s, fit_n = min(fits)
    search_s, search_n = min(searches)
    out = {
        "golfer": args.golfer,
        "cold_first_pair_s": cold,
        "fit_s": fit_s,
        "fit_simulations": fit_n,
        "fit_target_s": FIT_TARGET_S,
        "search_s": search_s,
        "search_simulations": search_n,
        "search_target_s": SEARCH_TARGET_S,
    }
    if args.json:
        print(json.dumps(out))
    else:
        print(
            f"fit     {fit_s:6.2f} s  {fit_n:6d} simulations  (target {FIT_TARGET_S} s)"
            f"{'' if fit_s <= FIT_TARGET_S else '  OVER'}"
        )
        print(
            f"search  {search_s:6.2f} s  {search_n:6d} simulations  (target {SEARCH_TARGET_S} s)"
            f"{'' if search_s <= SEARCH_TARGET_S else '  OVER'}"
        )
        print(f"first (cold) fit + search: {cold:.2f} s")


if __name__ == "__main__":
    main()
