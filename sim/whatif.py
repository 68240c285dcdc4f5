"""What-if: one fitted swing re-simulated with changed timing, the golfer's strengths held.

The coach moves the timing the near-optimal search frees (:data:`sim.optimize.FREE`
``"timing"``: for the shoulder-arm-club model τ_a1, t_w, the late slopes τ_s2, τ_a2 and their
start times t_s, t_a); everything else — strengths τ_smx, τ_amx, τ_wmx, the body, the club,
the starting angles — stays the fit's.  One call is two integrations of one swing (the first
finds the impact, the second samples up to it), a millisecond or two: fast enough to follow a
slider.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from sim.fit import ARM_CLUB_RANGES, RANGES
from sim.models import Model, ParameterError, get_model
from sim.optimize import BOUNDS, FREE, HISTORY_SAMPLE
from sim.simulate import history_to_json, simulate

#: Units and plain names of the timing a what-if may change (SI).
LABELS: dict[str, tuple[str, str]] = {
    "tau_a0": ("N m", "arm torque at the start"),
    "tau_a1": ("N m/s", "rate of build-up of arm torque"),
    "tau_a2": ("N m/s", "late arm-torque slope"),
    "t_a": ("s", "start of the late arm-torque slope"),
    "tau_s2": ("N m/s", "late shoulder-torque slope"),
    "t_s": ("s", "start of the late shoulder-torque slope"),
    "t_w": ("s", "wrist release (wrist-torque switch time)"),
}


#: History channels a what-if returns (docs/sim-api.md): the positions the 3-D swing is drawn
#: from, the speeds and torques charted, and the angular speeds of the kinematic sequence.
#: The joint angles and rates a fit stores are left out to keep a slider's answer small.
HISTORY_KEYS = (
    "t",
    *(f"{p}_{a}" for p in ("shoulder", "wrist", "shaft", "head") for a in ("y", "z")),
    "head_speed",
    "wrist_speed",
    "tau_s",
    "tau_a",
    "tau_w",
)


@dataclass(frozen=True)
class Slider:
    """The range a what-if accepts for one timing parameter (SI), and what it is."""

    name: str
    lower: float
    upper: float
    unit: str
    label: str
    log: bool

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "lower": self.lower,
            "upper": self.upper,
            "unit": self.unit,
            "label": self.label,
            "log": self.log,
        }


def timing_names(model: str | Model) -> tuple[str, ...]:
    """The timing parameters a what-if of ``model`` may change."""
    m = get_model(model) if isinstance(model, str) else model
    if m.name not in FREE["timing"]:
        raise ParameterError(f"model {m.name!r} has no timing to change")
    return FREE["timing"][m.name]


def sliders(model: str | Model) -> list[Slider]:
    """One :class:`Slider` per timing parameter: the union of the fit's physical ranges and the
    near-optimal search's bounds, so both the fitted and the near-optimal value fit on it."""
    m = get_model(model) if isinstance(model, str) else model
    ranges = RANGES if m.name == "shoulder-arm-club" else ARM_CLUB_RANGES
    out = []
    for name in timing_names(m):
        lo, hi = BOUNDS[name]
        fit_lo, fit_hi, _ = ranges[name]
        lower = min(lo, fit_lo)
        # τa0's search bound is the arm's own maximum, known per swing: the fit's range holds.
        upper = fit_hi if math.isnan(hi) else max(hi, fit_hi)
        unit, label = LABELS[name]
        out.append(Slider(name, lower, upper, unit, label, name == "tau_a1"))
    return out


@dataclass(frozen=True)
class WhatIf:
    """A re-simulated swing.  Speeds m/s, times s, angles rad; ``history`` as docs/sim-api.md."""

    model: str
    changes: dict[str, float]
    parameters: dict[str, float]
    reached_ball: bool
    impact_speed: float | None
    impact_time: float | None
    shoulder_impact: float | None
    history: dict[str, list[float | None]]
    message: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (NaN as None)."""
        return {
            "model": self.model,
            "changes": self.changes,
            "parameters": self.parameters,
            "reached_ball": self.reached_ball,
            "impact_speed": self.impact_speed,
            "impact_time": self.impact_time,
            "shoulder_impact": self.shoulder_impact,
            "history": self.history,
            "message": self.message,
        }


def check_changes(model: str | Model, changes: Mapping[str, float]) -> dict[str, float]:
    """``changes`` as floats, or a :class:`ParameterError` naming the first bad one: a name that
    is not timing (a strength or body value is the golfer's, held), a value that is not a finite
    number, or one outside its :func:`sliders` range."""
    m = get_model(model) if isinstance(model, str) else model
    allowed = {s.name: s for s in sliders(m)}
    out: dict[str, float] = {}
    for name, value in changes.items():
        if name not in allowed:
            kind = "not a parameter" if name not in m.parameters else "held in a what-if"
            raise ParameterError(
                f"{name!r} is {kind} of model {m.name!r}: a what-if changes only the timing "
                f"({', '.join(allowed)})"
            )
        s = allowed[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f"{name!r} must be a number, got {type(value).__name__}")
        v = float(value)
        if not math.isfinite(v):
            raise ParameterError(f"{name!r} = {v} is not a finite number ({s.unit})")
        if not s.lower <= v <= s.upper:
            raise ParameterError(
                f"{name!r} = {v:g} {s.unit} is outside [{s.lower:g}, {s.upper:g}] {s.unit}: "
                f"{s.label}"
            )
        out[name] = v
    return out


def what_if(
    model: str | Model,
    params: Mapping[str, float],
    changes: Mapping[str, float],
    sample: float = HISTORY_SAMPLE,
) -> WhatIf:
    """Re-simulate the swing ``params`` (a fit's full parameter set) with the timing
    ``changes``.  Bad changes raise :class:`ParameterError` (:func:`check_changes`); a swing
    that never reaches the ball is a result (``reached_ball`` False), not an error."""
    m = get_model(model) if isinstance(model, str) else model
    moved = check_changes(m, changes)
    swing = simulate(m, {**params, **moved}, sample=sample)
    shoulder = swing.impact_angles.get("theta_shoulders") if swing.reached_ball else None
    return WhatIf(
        model=m.name,
        changes=moved,
        parameters=swing.parameters,
        reached_ball=swing.reached_ball,
        impact_speed=swing.impact_speed if swing.reached_ball else None,
        impact_time=swing.impact_time if swing.reached_ball else None,
        shoulder_impact=shoulder,
        history=history_to_json(
            {k: v for k, v in swing.history.items() if k in HISTORY_KEYS or k.startswith("omega_")}
        ),
        message=""
        if swing.reached_ball
        else f"this timing never brings the club to the ball within t_max = "
        f"{swing.parameters['t_max']:g} s",
    )
