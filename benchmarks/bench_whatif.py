"""Benchmark of the what-if: how long one slider move takes, against a bare simulation.

A slider move re-simulates the fitted swing with one timing parameter changed
(:func:`sim.whatif.what_if`: validation, two integrations, the history as JSON text, which is
what a route will send).  The baseline is a bare ``sim.simulate`` of the same swing (one
integration, no history), timed in the same run, interleaved call by call so that another
process taking a core slows both alike.  Reported: median and p95 wall times (ms) and their
ratios to the baseline.  The service's what-if route adds its HTTP round trip on top; its
budget is 100 ms at p95.

Each call moves one slider (the parameters of :func:`sim.whatif.sliders` in turn) to a random
value in its range, from G. M. Hunt's fitted vector (the paper's Table 4 golfer).

    python benchmarks/bench_whatif.py [--calls 400] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from sim.presets import preset
from sim.simulate import simulate
from sim.whatif import sliders, what_if

#: The p95 budget of a slider's round trip through the service, ms (issue 12).
BUDGET_MS = 100.0


def moves(n: int, seed: int = 12) -> list[dict[str, float]]:
    """``n`` slider moves: each one timing parameter at a random point of its range."""
    model, _ = preset("gmh")
    rng = np.random.default_rng(seed)
    out = []
    specs = sliders(model)
    for i in range(n):
        s = specs[i % len(specs)]
        if s.log:
            v = float(10 ** rng.uniform(np.log10(s.lower), np.log10(s.upper)))
        else:
            v = float(rng.uniform(s.lower, s.upper))
        out.append({s.name: v})
    return out


def sim_what_if() -> Callable[[dict[str, float]], object]:
    """One slider move through ``sim``: the what-if and its JSON text."""
    model, params = preset("gmh")

    def call(change: dict[str, float]) -> object:
        return json.dumps(what_if(model, params, change).to_dict())

    return call


def bare_simulate() -> Callable[[dict[str, float]], object]:
    model, params = preset("gmh")

    def call(change: dict[str, float]) -> object:
        return simulate(model, {**params, **change})

    return call


#: What is timed, the baseline first.  A route target (an HTTP client posting the same moves)
#: is one more entry here.
TARGETS: dict[str, Callable[[], Callable[[dict[str, float]], object]]] = {
    "simulate (baseline)": bare_simulate,
    "sim what-if + JSON": sim_what_if,
}


def run(calls: int) -> dict[str, dict[str, float]]:
    fns = {name: make() for name, make in TARGETS.items()}
    warm = moves(12, seed=1)
    for fn in fns.values():  # compile and warm the caches
        for change in warm:
            fn(change)
    times: dict[str, list[float]] = {name: [] for name in fns}
    for change in moves(calls):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn(change)
            times[name].append(time.perf_counter() - t0)
    base = np.array(times["simulate (baseline)"])
    out = {}
    for name, ts in times.items():
        a = np.array(ts)
        out[name] = {
            "median_ms": 1e3 * float(np.median(a)),
            "p95_ms": 1e3 * float(np.percentile(a, 95)),
            "median_ratio": float(np.median(a) / np.median(base)),
            "p95_ratio": float(np.percentile(a, 95) / np.percentile(base, 95)),
        }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=400, help="slider moves timed (default 400)")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = ap.parse_args()
    result = run(args.calls)
    if args.json:
        print(json.dumps(result, indent=2))
        return
    print(f"{args.calls} slider moves from G. M. Hunt's fitted swing (interleaved)")
    print(f"{'':24} {'median ms':>10} {'p95 ms':>8} {'× median':>9} {'× p95':>7}")
    for name, r in result.items():
        print(
            f"{name:24} {r['median_ms']:10.2f} {r['p95_ms']:8.2f} "
            f"{r['median_ratio']:9.2f} {r['p95_ratio']:7.2f}"
        )
    p95 = result["sim what-if + JSON"]["p95_ms"]
    print(
        f"sim part of a slider move: p95 {p95:.1f} ms of the {BUDGET_MS:.0f} ms round-trip budget"
    )


if __name__ == "__main__":
    main()
