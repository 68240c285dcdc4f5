"""Coaching cues: the difference between a fitted swing and its near-optimal swing, in words.

Every sentence is filled in from the numbers by the rules below — one rule per group of timing
parameters, no free text — and carries its figures (:class:`Figure`: the value now, the value
to aim for, their difference), so a test can check each printed number against the parameter
it names.  Times count from the start of the downswing (s).

The rules, for the shoulder-arm-club model (section 3; torque laws in docs/model.md):

- **arm build-up** (τ_a1): the arm torque rises as τ_a1 t until it reaches τ_amx, so the time
  over which it builds is T_a = τ_amx / τ_a1.  A longer T_a holds the arms back while the
  shoulders start; a shorter one brings them in sooner.
- **wrist release** (t_w): the wrist torque switches from holding the cock (−τ_wmx) to
  releasing (+τ_wmx) at t_w: later keeps the wrists cocked longer.
- **late shoulder and arm slopes** (τ_s2 with t_s, τ_a2 with t_a): after t_s (t_a) the torque
  changes at τ_s2 (τ_a2) N m/s, held within ± its maximum.  What counts is what the slope does
  before impact: *fade* (it lowers the torque), *rise* (it raises a torque still below its
  maximum), or nothing (it starts after impact, or pushes a torque already at its maximum).

For the arm-club models the arm torque is the polynomial τa0 + τa1 t + τa2 t² (section 2):
one rule covers all three terms, its figure the time at which the arm torque first reaches
τ_amx.

Each cue also carries the predicted impact speed with that change alone (the other timing at
the fit's), all simulated in one batch with the fit and the near-optimal swing.  Changes alone
need not add up: the near-optimal timing works as a whole.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sim.models import Model, ParameterError, get_model
from sim.simulate import BatchResult, simulate_batch

#: Smallest timing change worth a cue, s: finer than a coach can ask for, and the near-optimum
#: is flat in t_w over tens of milliseconds (docs/model.md).
MIN_TIME_CHANGE = 0.003
#: Smallest relative change of a late slope worth a cue.
MIN_SLOPE_CHANGE = 0.1
#: A change alone that moves the shoulder angle at impact further than this from the fit's
#: (rad, about 3°) gets a note: the near-optimal search holds that angle.
SHOULDER_NOTE = 0.05
#: A change worth less than this both alone and in the whole is not told, m/s: below what a
#: launch monitor reads (0.1 m/s) and what the flat optimum along τ_a1 decides (docs/model.md).
MIN_GAIN = 0.1
#: A figure's change smaller than this many σ of the fit is flagged as a hint, not a number.
SIGMA_HINT = 2.0


@dataclass(frozen=True)
class Figure:
    """A number a cue states: ``now`` (the fit) and ``target`` (near-optimal), SI ``unit``."""

    name: str
    unit: str
    now: float
    target: float
    sigma: float | None = None

    @property
    def difference(self) -> float:
        return self.target - self.now

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "unit": self.unit,
            "now": self.now,
            "target": self.target,
            "difference": self.difference,
            "sigma": self.sigma,
        }


@dataclass(frozen=True)
class Alone:
    """The swing with one cue's change alone: impact speed and gain (m/s, %), and how far the
    shoulders end from the fit's angle at impact (rad, + further round)."""

    impact_speed: float | None
    gain: float | None
    gain_percent: float | None
    shoulder_offset: float | None

    def to_dict(self) -> dict[str, Any]:
        return {
            "impact_speed": self.impact_speed,
            "gain": self.gain,
            "gain_percent": self.gain_percent,
            "shoulder_offset": self.shoulder_offset,
        }


@dataclass(frozen=True)
class Cue:
    """One plain sentence, the parameters it changes and its figures; ``alone`` the change made
    alone on the fit, ``in_whole`` what the near-optimal swing loses without it (m/s)."""

    key: str
    parameters: tuple[str, ...]
    sentence: str
    figures: tuple[Figure, ...]
    alone: Alone | None = None
    notes: tuple[str, ...] = ()
    hint: bool = False
    in_whole: float | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "key": self.key,
            "parameters": list(self.parameters),
            "sentence": self.sentence,
            "figures": [f.to_dict() for f in self.figures],
            "alone": None if self.alone is None else self.alone.to_dict(),
            "notes": list(self.notes),
            "hint": self.hint,
            "in_whole_gain": self.in_whole,
        }


@dataclass(frozen=True)
class Coaching:
    """The cues for one swing, biggest gain alone first, and the whole change's speeds (m/s)."""

    model: str
    cues: tuple[Cue, ...]
    speed_now: float
    speed_target: float
    summary: str
    n_simulations: int = 0
    unchanged: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "model": self.model,
            "cues": [c.to_dict() for c in self.cues],
            "speed_now": self.speed_now,
            "speed_target": self.speed_target,
            "gain": self.speed_target - self.speed_now,
            "gain_percent": 100.0 * (self.speed_target / self.speed_now - 1.0),
            "summary": self.summary,
            "unchanged": list(self.unchanged),
            "n_simulations": self.n_simulations,
        }


# --- formatting: one precision per kind of number, so tests can read the sentences back ----------


def seconds(t: float) -> str:
    """A time to the millisecond: '0.136 s'."""
    return f"{t:.3f} s"


def millis(dt: float) -> str:
    """A time difference in whole milliseconds: '26 ms'."""
    return f"{abs(dt) * 1e3:.0f} ms"


def rate(s: float) -> str:
    """A torque slope to the N m/s: '900 N m/s'."""
    return f"{abs(s):.0f} N m/s"


def speed(v: float) -> str:
    """A speed to 0.1 m/s."""
    return f"{v:.1f} m/s"


# --- the swing quantities the rules compare --------------------------------------------------


@dataclass(frozen=True)
class Swing:
    """One swing's parameters and impact time, as the rules read them."""

    p: Mapping[str, float]
    impact_time: float


def arm_build_up(model: Model, p: Mapping[str, float]) -> float:
    """Time for the arm torque to reach τ_amx from the start (s; inf if it never does).

    shoulder-arm-club: T_a = τ_amx / τ_a1.  arm-club models: the first t > 0 with
    τa0 + τa1 t + τa2 t² = τ_amx (t = 0 when τa0 already reaches it)."""
    cap = p["tau_amx"]
    if model.name == "shoulder-arm-club":
        return cap / p["tau_a1"] if p["tau_a1"] > 0 else math.inf
    c0, c1, c2 = p.get("tau_a0", 0.0), p.get("tau_a1", 0.0), p.get("tau_a2", 0.0)
    if c0 >= cap:
        return 0.0
    roots = np.roots([c2, c1, c0 - cap]) if c2 != 0 else np.array([(cap - c0) / c1] if c1 else [])
    real = [float(r.real) for r in np.atleast_1d(roots) if abs(r.imag) < 1e-12 and r.real > 0]
    return min(real) if real else math.inf


def late_effect(slope: float, start: float, impact: float, at_cap: Callable[[float], bool]) -> str:
    """What a late slope does before impact: 'fade', 'rise' or 'none' (docstring above)."""
    if start >= impact or slope == 0.0:
        return "none"
    if slope < 0.0:
        return "fade"
    return "none" if at_cap(start) else "rise"


# --- the rules ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Rule:
    key: str
    parameters: tuple[str, ...]
    cue: Callable[[Model, Swing, Swing, Mapping[str, float | None]], Cue | None]


def _sigma(
    sigmas: Mapping[str, float | None],
    p: Mapping[str, float],
    names: tuple[str, ...],
    figure: Callable[[Mapping[str, float]], float],
) -> float | None:
    """σ of ``figure(p)`` from the fit's σ_i of ``names`` to first order,
    √Σ (∂figure/∂x_i σ_i)² (central differences); None when the fit gave no σ for any."""
    known = [n for n in names if sigmas.get(n) is not None]
    if not known:
        return None
    total = 0.0
    for n in known:
        h = 1e-6 * max(abs(p[n]), 1.0)
        slope = (figure({**p, n: p[n] + h}) - figure({**p, n: p[n] - h})) / (2 * h)
        total += (slope * float(sigmas[n] or 0.0)) ** 2
    return math.sqrt(total)


def _own(name: str) -> Callable[[Mapping[str, float]], float]:
    return lambda p: p[name]


def _hint(
    sigmas: Mapping[str, float | None], names: tuple[str, ...], figures: tuple[Figure, ...]
) -> tuple[bool, tuple[str, ...]]:
    """Flag a cue the recording cannot back: a parameter the fit left undetermined (σ None), or
    a change smaller than SIGMA_HINT σ."""
    if any(n in sigmas and sigmas[n] is None for n in names):
        return True, ("This recording does not pin this timing down: treat it as a hint.",)
    for fig in figures:
        if fig.sigma is not None and abs(fig.difference) < SIGMA_HINT * fig.sigma:
            size = f"{fig.sigma * 1e3:.0f} ms" if fig.unit == "s" else f"{fig.sigma:.0f} {fig.unit}"
            return True, (f"This recording pins it down only to ±{size}: treat it as a hint.",)
    return False, ()


def _cue(
    key: str,
    names: tuple[str, ...],
    sentence: str,
    figures: tuple[Figure, ...],
    sigmas: Mapping[str, float | None],
) -> Cue:
    hint, notes = _hint(sigmas, names, figures)
    return Cue(key, names, sentence, figures, None, notes, hint)


def _arm_build_up_cue(
    model: Model, now: Swing, target: Swing, sigmas: Mapping[str, float | None]
) -> Cue | None:
    names = ("tau_a1",) if model.name == "shoulder-arm-club" else ("tau_a0", "tau_a1", "tau_a2")
    t0, t1 = arm_build_up(model, now.p), arm_build_up(model, target.p)
    if not (math.isfinite(t0) and math.isfinite(t1)) or abs(t1 - t0) < MIN_TIME_CHANGE:
        return None
    if "shoulders" in model.bodies:
        why = (
            "hold the arms back while the shoulders start"
            if t1 > t0
            else "bring the arms in sooner, with the shoulders"
        )
    else:
        why = "let the arms gather speed more gradually" if t1 > t0 else "get the arms going sooner"
    sentence = f"Build arm torque over {seconds(t1)} instead of {seconds(t0)}: {why}."
    fig = Figure(
        "arm_build_up_time",
        "s",
        t0,
        t1,
        _sigma(sigmas, now.p, ("tau_amx", *names), lambda p: arm_build_up(model, p)),
    )
    return _cue("arm_build_up", names, sentence, (fig,), sigmas)


def _wrist_release_cue(
    model: Model, now: Swing, target: Swing, sigmas: Mapping[str, float | None]
) -> Cue | None:
    t0, t1 = now.p["t_w"], target.p["t_w"]
    if abs(t1 - t0) < MIN_TIME_CHANGE:
        return None
    if t1 > t0:
        why = "keep the wrists cocked longer and let the club come late"
        sentence = f"Release the wrists at {seconds(t1)}, {millis(t1 - t0)} later than now: {why}."
    else:
        why = "let the club go sooner"
        sentence = (
            f"Release the wrists at {seconds(t1)}, {millis(t1 - t0)} earlier than now: {why}."
        )
    fig = Figure("t_w", "s", t0, t1, _sigma(sigmas, now.p, ("t_w",), _own("t_w")))
    return _cue("wrist_release", ("t_w",), sentence, (fig,), sigmas)


VERB = {"fade": ("fall", "falling"), "rise": ("rise", "rising")}


def _late_slope_rule(
    key: str, slope: str, start: str, body: str, at_cap: Callable[[Model, Swing, float], bool]
) -> Rule:
    """The rule for a late slope (τ_s2 after t_s, τ_a2 after t_a) on ``body``'s torque."""

    def cue(
        model: Model, now: Swing, target: Swing, sigmas: Mapping[str, float | None]
    ) -> Cue | None:
        s0, s1 = now.p[slope], target.p[slope]
        b0, b1 = now.p[start], target.p[start]
        e0 = late_effect(s0, b0, now.impact_time, lambda t: at_cap(model, now, t))
        e1 = late_effect(s1, b1, target.impact_time, lambda t: at_cap(model, target, t))
        if e0 == e1 == "none":
            return None
        if (
            e0 == e1
            and abs(b1 - b0) < MIN_TIME_CHANGE
            and abs(s1 - s0) < MIN_SLOPE_CHANGE * abs(s0)
        ):
            return None
        figures = (
            Figure(start, "s", b0, b1, _sigma(sigmas, now.p, (start,), _own(start))),
            Figure(slope, "N m/s", s0, s1, _sigma(sigmas, now.p, (slope,), _own(slope))),
        )
        lead = "Ease off the" if e1 == "fade" else "Add to the"
        if e1 == "none":
            sentence = (
                f"Keep the {body}' torque as it is to impact: now it starts to {VERB[e0][0]} at "
                f"{rate(s0)} from {seconds(b0)}."
            )
        elif e0 == "none":
            sentence = (
                f"{lead} {body} from {seconds(b1)}: let their torque {VERB[e1][0]} at "
                f"{rate(s1)} (now there is no such change before impact)."
            )
        else:
            sentence = (
                f"{lead} {body} from {seconds(b1)} instead of {seconds(b0)}: let their torque "
                f"{VERB[e1][0]} at {rate(s1)} instead of {VERB[e0][1]} at {rate(s0)}."
            )
        return _cue(key, (slope, start), sentence, figures, sigmas)

    return Rule(key, (slope, start), cue)


def _shoulder_at_cap(model: Model, swing: Swing, t: float) -> bool:
    # τ_smx tanh(λ t) is within 0.1 % of τ_smx after tanh⁻¹(0.999)/λ (~38 ms at λ = 100/s).
    return math.tanh(swing.p["lam"] * t) > 0.999


def _arm_at_cap(model: Model, swing: Swing, t: float) -> bool:
    return t >= arm_build_up(model, swing.p)


RULES: dict[str, tuple[Rule, ...]] = {
    "shoulder-arm-club": (
        Rule("arm_build_up", ("tau_a1",), _arm_build_up_cue),
        Rule("wrist_release", ("t_w",), _wrist_release_cue),
        _late_slope_rule("shoulder_late", "tau_s2", "t_s", "shoulders", _shoulder_at_cap),
        _late_slope_rule("arm_late", "tau_a2", "t_a", "arms", _arm_at_cap),
    ),
    "arm-club": (
        Rule("arm_build_up", ("tau_a0", "tau_a1", "tau_a2"), _arm_build_up_cue),
        Rule("wrist_release", ("t_w",), _wrist_release_cue),
    ),
}
RULES["arm-club-flex"] = RULES["arm-club"]


def coaching_cues(
    model: str | Model,
    fitted: Mapping[str, float],
    optimal: Mapping[str, float],
    uncertainties: Mapping[str, float | None] | None = None,
) -> Coaching:
    """Cues that turn the fitted swing ``fitted`` into the near-optimal ``optimal`` (both full
    parameter sets of ``model``), each with its change alone and its worth in the whole, all
    simulated in one batch.  ``uncertainties``: the fit's σ per fitted parameter
    (``FitResult.uncertainties``), to flag changes smaller than what the recording can tell.

    A rule speaks only when its own parameters differ; a cue whose change is worth less than
    MIN_GAIN both alone and in the whole is dropped (its parameters listed as ``unchanged``)."""
    m = get_model(model) if isinstance(model, str) else model
    if m.name not in RULES:
        raise ParameterError(f"model {m.name!r} has no coaching rules")
    sigmas = dict(uncertainties or {})
    fit_p = {k: float(v[0]) for k, v in m.table(fitted, 1).items()}
    opt_p = {k: float(v[0]) for k, v in m.table(optimal, 1).items()}
    rules = RULES[m.name]
    ends = simulate_batch(m, _stack([fit_p, opt_p]))
    if not ends.ok.all():
        which = "fitted" if not ends.ok[0] else "near-optimal"
        raise ParameterError(f"the {which} swing never reaches the ball: no cues to give")
    now = Swing(fit_p, float(ends.impact_time[0]))
    target = Swing(opt_p, float(ends.impact_time[1]))
    found = [
        c
        for c in (
            r.cue(m, now, target, sigmas)
            for r in rules
            if any(fit_p[n] != opt_p[n] for n in r.parameters)
        )
        if c is not None
    ]
    v0, v1 = float(ends.impact_speed[0]), float(ends.impact_speed[1])
    n_sims = 2
    cues: list[Cue] = []
    if found:
        # Rows 0..k-1: each change alone on the fit; rows k..2k-1: the optimum without it.
        alone = [{**fit_p, **{n: opt_p[n] for n in c.parameters}} for c in found]
        without = [{**opt_p, **{n: fit_p[n] for n in c.parameters}} for c in found]
        batch = simulate_batch(m, _stack(alone + without))
        n_sims += batch.rows.shape[0]
        cues = [_with_effect(m, c, batch, i, len(found), v0, v1, ends) for i, c in enumerate(found)]
    kept = [c for c in cues if _worth(c)]
    kept.sort(key=lambda c: -(c.alone.gain if c.alone and c.alone.gain is not None else -math.inf))
    told = {n for c in kept for n in c.parameters}
    unchanged = tuple(n for r in rules for n in r.parameters if n not in told)
    if kept:
        summary = (
            f"Together these changes take the impact speed from {speed(v0)} to {speed(v1)} "
            f"({100.0 * (v1 / v0 - 1.0):+.1f} %)."
        )
    else:
        summary = f"The timing is already near its best: {speed(v0)} against {speed(v1)}."
    return Coaching(m.name, tuple(kept), v0, v1, summary, n_sims, unchanged)


def _with_effect(
    m: Model, c: Cue, batch: BatchResult, i: int, k: int, v0: float, v1: float, ends: BatchResult
) -> Cue:
    """The cue with its change alone (row i) and its worth in the whole (row k + i)."""
    ok = bool(batch.ok[i])
    v = float(batch.impact_speed[i]) if ok else None
    shoulders = "shoulders" in m.bodies
    offset = (
        float(batch.impact_angles()[i, 0] - ends.impact_angles()[0, 0])
        if ok and shoulders
        else None
    )
    alone = Alone(
        v, None if v is None else v - v0, None if v is None else 100.0 * (v / v0 - 1.0), offset
    )
    in_whole = v1 - float(batch.impact_speed[k + i]) if batch.ok[k + i] else None
    notes: list[str] = []
    if v is None:
        notes.append("Alone, this change never brings the club to the ball.")
    elif offset is not None and abs(offset) > SHOULDER_NOTE:
        way = "further round" if offset > 0 else "short of where they are now"
        notes.append(
            f"Alone, it leaves the shoulders {abs(offset):.2f} rad "
            f"({math.degrees(abs(offset)):.0f}°) {way} at impact."
        )
    return Cue(
        c.key, c.parameters, c.sentence, c.figures, alone, (*notes, *c.notes), c.hint, in_whole
    )


def _worth(c: Cue) -> bool:
    """A cue worth telling: its change moves the speed by MIN_GAIN alone or in the whole (or
    the swing does not reach the ball without it)."""
    alone = c.alone.gain if c.alone is not None else None
    return (
        alone is None or c.in_whole is None or abs(alone) >= MIN_GAIN or abs(c.in_whole) >= MIN_GAIN
    )


def _stack(tables: list[dict[str, float]]) -> dict[str, np.ndarray]:
    return {k: np.array([t[k] for t in tables]) for k in tables[0]}
