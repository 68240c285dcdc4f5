"""Studies on a golfer's near-optimal swing: torque factoring (figure 16), size scaling
(section 4) and sensitivities of the best impact speed (appendix D).

- factoring: every driving-torque parameter (maxima, rates, slopes) × f, f = 0.6 … 1.4, and the
  near-optimal search repeated; Williams's law expects v ∝ √f and the duration ∝ 1/√f;
- scaling: the golfer and club scaled by a length factor L (:func:`sim.scaling.scale`); the
  similarity is exact, so the swing is simulated, not re-optimised: v ∝ √L, duration ∝ √L;
- sensitivity: elasticities (Δv/v)/(Δp/p) of the near-optimal speed, re-optimised after a +5 %
  change of each strength (τ maxima), swing length (starting angles, z2) and club descriptor
  (masses, lengths, shaft stiffness).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from typing import Any, Literal

from sim.models import ParameterError, get_model
from sim.optimize import OptimizeResult, optimize
from sim.progress import CancelCheck, ProgressCallback, Tracker
from sim.scaling import scale
from sim.simulate import simulate
from sim.trials import monotone

FACTORS = (0.6, 0.8, 1.0, 1.2, 1.4)
LENGTH_FACTORS = (0.8, 0.9, 1.0, 1.1, 1.21)
#: Units of the driving-torque laws' parameters (not the stops' or shaft's stiffness/damping).
TORQUE_UNITS = {"N m", "N m/s", "N m/s^2"}
SENSITIVITY_STEP = 0.05
SENSITIVITY = {
    "shoulder-arm-club": {
        "strength": ("tau_smx", "tau_amx", "tau_wmx"),
        "swing length": ("theta_s0", "theta_arm0", "theta_grip0", "z2"),
        "club": ("M_g", "M_s", "z3", "z5", "C_s"),
    },
    "arm-club": {
        "strength": ("tau_amx", "tau_wmx"),
        "swing length": ("theta_a0", "theta_w0", "z2"),
        "club": ("M_c", "I_c", "z4", "z5"),
    },
    "arm-club-flex": {
        "strength": ("tau_amx", "tau_wmx"),
        "swing length": ("theta_a0", "theta_w0", "z2"),
        "club": ("M_g", "M_s", "z3", "z5", "C_s"),
    },
}


def _shoulder_at_impact(model: str, params: Mapping[str, float]) -> float | None:
    r = simulate(model, params)
    return r.impact_angles.get("theta_shoulders")


class _Part:
    """A sub-task's share [lo, hi] of the study's progress; its budget is what is left."""

    def __init__(self, tracker: Tracker, cancel: CancelCheck | None, lo: float, hi: float) -> None:
        self.tracker, self.cancel, self.lo, self.hi = tracker, cancel, lo, hi

    def progress(self, p: Any) -> None:
        self.tracker.report(self.lo + (self.hi - self.lo) * p.fraction, p.message, None)


def run_study(
    kind: Literal["factoring", "scaling", "sensitivity"],
    model: str,
    params: Mapping[str, float],
    progress: ProgressCallback | None = None,
    cancel: CancelCheck | None = None,
    time_budget: float | None = None,
) -> dict[str, Any]:
    """Run one study (docs/sim-api.md); JSON-able, ``kind`` inside, ``stopped_early`` when the
    budget ran out (the rows done so far are returned)."""
    m = get_model(model)
    started = time.perf_counter()
    tracker = Tracker(monotone(progress), cancel, time_budget)
    if kind == "factoring":
        out = _factoring(m.name, dict(params), tracker, cancel)
    elif kind == "scaling":
        out = _scaling(m.name, dict(params), tracker)
    elif kind == "sensitivity":
        out = _sensitivity(m.name, dict(params), tracker, cancel)
    else:
        raise ParameterError(f"unknown study {kind!r} (known: factoring, scaling, sensitivity)")
    tracker.report(1.0, f"{kind} done")
    return {"kind": kind, "model": m.name, **out, "wall_time_s": time.perf_counter() - started}


def _near_optimal(
    model: str,
    params: dict[str, float],
    tracker: Tracker,
    cancel: CancelCheck | None,
    lo: float,
    hi: float,
    bound: float | None = None,
) -> OptimizeResult:
    """The paper's search, the shoulders held at impact to ``bound`` (the golfer's own swing's
    angle, so that every variant of him finishes his swing in the same place).  It gets what
    is left of the study's budget; a search cut short by it is no row of the study."""
    part = _Part(tracker, cancel, lo, hi)
    return optimize(
        model,
        params,
        "paper",
        progress=part.progress,
        cancel=cancel,
        time_budget=tracker.remaining,
        shoulder_bound=bound,
    )


def _factoring(
    model: str, params: dict[str, float], tracker: Tracker, cancel: CancelCheck | None
) -> dict[str, Any]:
    spec = get_model(model).parameters
    torque = [k for k in params if spec[k].unit in TORQUE_UNITS]
    bound = _shoulder_at_impact(model, params)
    rows: list[dict[str, Any]] = []
    base: dict[str, Any] | None = None
    for i, f in enumerate(FACTORS):
        if tracker.expired:
            break
        p = {**params, **{k: params[k] * f for k in torque}}
        r = _near_optimal(
            model, p, tracker, cancel, i / len(FACTORS), (i + 1) / len(FACTORS), bound
        )
        if r.stopped_early:
            break
        rows.append(
            {
                "factor": f,
                "impact_speed": r.impact_speed,
                "duration": r.impact_time,
                "parameters": {k: r.parameters[k] for k in r.free},
            }
        )
        if f == 1.0:
            base = rows[-1]
    if base is not None:
        for row in rows:
            row["speed_ratio"] = row["impact_speed"] / base["impact_speed"]
            row["sqrt_factor"] = math.sqrt(row["factor"])
            row["duration_ratio"] = row["duration"] / base["duration"]
    return {"torque_parameters": torque, "rows": rows, "stopped_early": len(rows) < len(FACTORS)}


def _scaling(model: str, params: dict[str, float], tracker: Tracker) -> dict[str, Any]:
    rows = []
    base = simulate(model, params)
    for i, L in enumerate(LENGTH_FACTORS):
        if tracker.expired:
            break
        r = simulate(model, scale(model, params, L))
        rows.append(
            {
                "L": L,
                "impact_speed": r.impact_speed,
                "duration": r.impact_time,
                "speed_ratio": r.impact_speed / base.impact_speed,
                "sqrt_L": math.sqrt(L),
                "duration_ratio": r.impact_time / base.impact_time,
            }
        )
        tracker.report((i + 1) / len(LENGTH_FACTORS), f"L = {L:g}")
    return {"rows": rows, "stopped_early": len(rows) < len(LENGTH_FACTORS)}


def _sensitivity(
    model: str, params: dict[str, float], tracker: Tracker, cancel: CancelCheck | None
) -> dict[str, Any]:
    table = get_model(model).table(params, 1)
    full = {k: float(v[0]) for k, v in table.items() if k not in get_model(model).limits}
    groups = SENSITIVITY[model]
    names = [n for g in groups.values() for n in g]
    n_tasks = len(names) + 1
    bound = _shoulder_at_impact(model, full)
    base = _near_optimal(model, full, tracker, cancel, 0.0, 1.0 / n_tasks, bound)
    rows: list[dict[str, Any]] = []
    for i, name in enumerate(names):
        if base.stopped_early or tracker.expired:
            break
        p = dict(full)
        p[name] = full[name] * (1.0 + SENSITIVITY_STEP)
        try:
            r = _near_optimal(
                model, p, tracker, cancel, (i + 1) / n_tasks, (i + 2) / n_tasks, bound
            )
        except ParameterError as exc:  # a +5 % change that leaves no swing reaching the ball
            rows.append({"parameter": name, "error": str(exc)})
            continue
        if r.stopped_early:
            break
        group = next(g for g, members in groups.items() if name in members)
        rows.append(
            {
                "parameter": name,
                "group": group,
                "value": full[name],
                "impact_speed": r.impact_speed,
                "elasticity": (r.impact_speed / base.impact_speed - 1.0) / SENSITIVITY_STEP,
            }
        )
    return {
        "baseline_speed": base.impact_speed,
        "step": SENSITIVITY_STEP,
        "rows": rows,
        "stopped_early": len(rows) < len(names),
    }
