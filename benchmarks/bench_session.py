"""Benchmark of session identification and experiment design: wall time and simulations used.

- a session fit of 12 swings (protocol ``session-12``: four torso, four torso-arms and four full
  swings, half of them with additions; G. M. Hunt with shoulder inertia −20 % and arm mass and
  inertia +25 %, 3 mm noise) — target ≤ 5 s on 2 cores;
- ``plan_session`` from no session (G. M. Hunt's preset) and from that fitted session — target
  ≤ 2 s each;
- the baseline, in the same process: the single-swing fit of benchmarks/bench_fit.py (G. M.
  Hunt, 3 mm noise, started 20 % off), so that the figures read as ratios on a shared machine.

    .venv/bin/python benchmarks/bench_session.py [--repeat 3] [--json]

Numba's kernels come from its disk cache; the first (cold) run is reported apart, the figures
are the best of ``--repeat`` warm runs.  The load average is printed: others' work on the same
cores slows every figure alike, which the ratios cancel.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Callable
from typing import Any

from sim.fit import fit
from sim.presets import VECTOR_NAMES, preset
from sim.protocols import preset_golfer, protocol, synthesize_session
from sim.session_fit import fit_session
from sim.session_plan import golfer_of_fit, plan_session
from sim.synth import synthesize

FIT_TARGET_S = 5.0
PLAN_TARGET_S = 2.0


def best(repeat: int, run: Callable[[], Any]) -> tuple[float, Any]:
    times = []
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = run()
        times.append(time.perf_counter() - t)
    return min(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    model, params = preset("gmh")
    rec = synthesize(model, params, noise_mm=3.0, seed=1)
    start = {
        **params,
        **{k: params[k] * (1.0 + 0.2 * (-1) ** i) for i, k in enumerate(VECTOR_NAMES)},
    }
    golfer = preset_golfer("gmh", {"I_s": 0.61 * 0.8, "M_a": 7.35 * 1.25, "I_a": 0.27 * 1.25})
    session, _ = synthesize_session(golfer, protocol("session-12"), noise_mm=3.0, seed=1)

    t0 = time.perf_counter()
    fit(rec, model, start=start)
    fitted = fit_session(session)
    plan_session(preset_golfer("gmh"))
    cold = time.perf_counter() - t0

    load = os.getloadavg()[0]
    single_s, single = best(args.repeat, lambda: fit(rec, model, start=start))
    session_s, fitted = best(args.repeat, lambda: fit_session(session))
    empty_s, empty = best(args.repeat, lambda: plan_session(preset_golfer("gmh")))
    me = golfer_of_fit(fitted, session)
    after_s, after = best(args.repeat, lambda: plan_session(me, session, fitted))
    out = {
        "load_average": load,
        "cold_first_runs_s": cold,
        "single_fit_s": single_s,
        "single_fit_simulations": single.n_simulations,
        "session_fit_s": session_s,
        "session_fit_swings": len(session.swings),
        "session_fit_simulations": fitted.n_simulations,
        "session_fit_target_s": FIT_TARGET_S,
        "session_fit_over_single_fit": session_s / single_s,
        "plan_empty_s": empty_s,
        "plan_empty_simulations": empty.n_simulations,
        "plan_after_session_s": after_s,
        "plan_after_session_simulations": after.n_simulations,
        "plan_target_s": PLAN_TARGET_S,
        "plan_empty_over_single_fit": empty_s / single_s,
        "plan_after_session_over_single_fit": after_s / single_s,
    }
    if args.json:
        print(json.dumps(out))
        return

    def line(what: str, s: float, n: int, target: float | None) -> None:
        flag = "" if target is None else f"  (target {target} s){'' if s <= target else '  OVER'}"
        print(f"{what:32s} {s:6.2f} s  {n:6d} simulations  {s / single_s:5.2f} × single fit{flag}")

    print(f"load average {load:.2f} on {os.cpu_count()} cores; cold first runs {cold:.1f} s")
    line("single-swing fit (baseline)", single_s, single.n_simulations, None)
    line(
        f"session fit, {len(session.swings)} swings", session_s, fitted.n_simulations, FIT_TARGET_S
    )
    line("plan from no session", empty_s, empty.n_simulations, PLAN_TARGET_S)
    line("plan after the session", after_s, after.n_simulations, PLAN_TARGET_S)


if __name__ == "__main__":
    main()
