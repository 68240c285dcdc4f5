"""Identification (sections 2(c) and 3(a)): fit a swing model to a recorded swing.

- shoulder-arm-club: the 13 parameters of the golfers' vectors (NOTES.md)
  ``[τ_smx, τ_amx, τ_wmx, τ_s2, τ_a1, τ_a2, t_s, t_a, t_w, z2, z5, θ_arm0, θ_grip0]`` fitted to
  the (y, z) positions of wrist and club-face centre (and shoulder joint, when recorded), with
  the paper's constraint term on the shoulder angle at impact;
- arm-club-flex (and arm-club): τa0, τa1, τa2, τ_wmx, t_w and the starting angles Q(1), Q(2)
  fitted to the arm and club angles, as in section 2(c).

Cost: Σ r², r the model-minus-recorded coordinates (mm) or angles (mrad) at the recorded
times.  Method, following NOTES.md's lessons: bounded least squares (``least_squares``, trust
region reflective, ``x_scale`` the parameters' typical sizes) in stages — the well-determined
parameters first, then all — with restarts over the arm-torque rate τ_a1, whose cost has
several minima (a global scan of τ_a1 in one batch picks the restarts).  Every residual
evaluation is one simulation; every central-difference Jacobian is one batch of 2n.
Uncertainties: σ = √diag((JᵀJ)⁻¹) s, s² = Σ r²/(m − n), at the solution.

Gaps (samples where a marker was not seen, NaN in the recording) are left out of the residuals.
With ``t_top_window`` > 0 the model's t = 0 (the top of the backswing, where the model starts at
rest) is a free parameter ``t_top`` on the recording's clock, within ± the window: a top found in
noisy capture data is uncertain by several milliseconds, and a model started at the wrong
instant must reach the ball early or late (3 ms off raises the residual RMS by 20 % on a
240 Hz recording).  Model times are t − t_top; samples before the model's start compare with
its starting position, at rest.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from sim.models import Model, ParameterError, get_model
from sim.presets import (
    SECTION_2B_TORQUES,
    TABLE_1,
    TABLE_3,
    TABLE_3_COMMON,
    VECTOR_NAMES,
    standard_man,
)
from sim.progress import CancelCheck, ProgressCallback, Tracker
from sim.recording import FULL_SWING, Recording, RecordingError
from sim.simulate import history_to_json, simulate, simulate_batch
from sim.trials import BudgetExpired, Evaluator, Space, monotone

#: (lower, upper, typical size) of each free parameter, SI.  Bounds are physical: torques a
#: human can produce with margin, times within a downswing, lengths of arms and drivers.
RANGES: dict[str, tuple[float, float, float]] = {
    "tau_smx": (1.0, 800.0, 50.0),
    "tau_amx": (1.0, 800.0, 50.0),
    "tau_wmx": (0.0, 200.0, 5.0),
    "tau_s2": (-3000.0, 3000.0, 100.0),
    "tau_a1": (100.0, 1.0e5, 2000.0),
    "tau_a2": (-3000.0, 3000.0, 100.0),
    "t_s": (0.0, 0.6, 0.05),
    "t_a": (0.0, 0.6, 0.05),
    "t_w": (-0.1, 0.4, 0.02),
    "z2": (-1.2, -0.4, 0.05),
    "z5": (-1.5, -0.6, 0.05),
    "theta_arm0": (-3.0, 0.5, 0.1),
    "theta_grip0": (-3.5, 0.0, 0.1),
    "tau_a0": (-400.0, 400.0, 20.0),
    "theta_a0": (-4.5, 0.5, 0.1),
    "theta_w0": (-3.5, 0.0, 0.1),
}
ARM_CLUB_RANGES = {**RANGES, "tau_a1": (-2.0e4, 6.0e4, 500.0), "tau_a2": (-2.0e5, 2.0e5, 1000.0)}

ARM_CLUB_FREE = ("tau_a0", "tau_a1", "tau_a2", "tau_wmx", "t_w", "theta_a0", "theta_w0")
#: Free parameters, and the well-determined ones fitted first (NOTES.md: strengths, geometry,
#: starting angles and the wrist switch; the timing of the torque changes only loosely).
FREE = {
    "shoulder-arm-club": VECTOR_NAMES,
    "arm-club-flex": ARM_CLUB_FREE,
    "arm-club": ARM_CLUB_FREE,
}
FIRST_STAGE = {
    "shoulder-arm-club": (
        "tau_smx",
        "tau_amx",
        "tau_wmx",
        "t_w",
        "z2",
        "z5",
        "theta_arm0",
        "theta_grip0",
    ),
    "arm-club-flex": ("tau_a0", "tau_a1", "tau_wmx", "t_w", "theta_a0", "theta_w0"),
    "arm-club": ("tau_a0", "tau_a1", "tau_wmx", "t_w", "theta_a0", "theta_w0"),
}

#: The paper's constraint term: the recordings do not show the shoulders' turn, so the cost
#: carries w (θ_s(impact) − θ_s*) (mm).  θ_s* = 0 is shoulders square to the target line, back
#: where they were at address (the body-frame shoulder line along +y): the classic impact
#: position, and the middle of the tour range (square to ~30° open).  The weight is soft on
#: purpose: a 0.5 rad (29°) miss costs as much as one 5 mm marker error, whereas wrist and club
#: positions pin the shoulder angle at impact to ~0.01 rad (3 mm noise) through the arm
#: geometry — so the term decides only between swings the markers cannot tell apart and does not
#: bend a well-measured one (its influence is measured in tests/test_fit.py and reported).
SHOULDER_IMPACT = 0.0
SHOULDER_WEIGHT = 10.0

#: Central-difference step as a fraction of each parameter's typical size.  Steps from 1e-4 to
#: 1e-2 give the same Jacobian within 0.5 % once the stops start open (tests/test_fit.py); the
#: larger end averages over the kinks the torque caps and the arm stop put in the cost.
FD_STEP = 1.0e-3
#: Restarts over τ_a1: arm-torque build-up times τ_amx/τ_a1 scanned (s), and how many of the
#: scan's best local minima are refined besides the staged fit's own.
RAMP_TIMES = np.geomspace(0.004, 0.2, 18)
RESTARTS = 2
#: Residual evaluations allowed each start's short run, the winner's final run and stage 1.
SCOUT_NFEV = 12
FINAL_NFEV = 60
FIRST_NFEV = 60
#: A σ larger than this fraction of max(|value|, typical size) marks a parameter poorly
#: identified (the paper's asterisks: little or no influence on the recorded swing).
POOR_FRACTION = 0.05
#: Residual standing in for a sample the trial swing never reached (diverged), mm or mrad.
MISSING_RESIDUAL = 1.0e3
#: The model integrates this far past its impact so every recorded time has a position.
T_POST = 0.05
#: Spacing of the reported torque and position history, s.
HISTORY_SAMPLE = 0.005
#: The fitted origin's name and typical size (s), and the widest window allowed (s).
T_TOP = "t_top"
T_TOP_SCALE = 0.005
MAX_T_TOP_WINDOW = 0.1


@dataclass
class FitResult:
    """A fitted swing: parameters (the held ones included), their σ for the free ones, the fit's
    residuals and the swing it implies.  Lengths m, times s, torques N m, speeds m/s."""

    model: str
    parameters: dict[str, float]
    free: tuple[str, ...]
    uncertainties: dict[str, float | None]
    poorly_identified: list[str]
    rms_residual_mm: float
    residuals_mm: dict[str, list[float | None]]
    impact_speed: float
    impact_time: float
    shoulder_impact: dict[str, float] | None
    history: dict[str, list]
    fitted: dict[str, list]
    cost: float
    n_simulations: int
    wall_time_s: float
    stopped_early: bool = False
    stages: list[dict[str, Any]] = field(default_factory=list)
    t_top: float = 0.0
    dropped_samples: int = 0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (docs/sim-api.md); an unbounded σ is None."""
        out = {
            "model": self.model,
            "parameters": self.parameters,
            "uncertainties": self.uncertainties,
            "poorly_identified": self.poorly_identified,
            "rms_residual_mm": self.rms_residual_mm,
            "residuals_mm": self.residuals_mm,
            "impact_speed": _clean(self.impact_speed),
            "impact_time": _clean(self.impact_time),
            "history": self.history,
            "fitted": self.fitted,
            "n_simulations": self.n_simulations,
            "wall_time_s": self.wall_time_s,
            "stopped_early": self.stopped_early,
            "cost": self.cost,
            "stages": self.stages,
            "t_top": self.t_top,
            "dropped_samples": self.dropped_samples,
        }
        if self.shoulder_impact is not None:
            out["shoulder_impact"] = self.shoulder_impact
        return out


def _clean(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


# --- residuals ---------------------------------------------------------------------------------


def _angle(v: np.ndarray) -> np.ndarray:
    """θ of (y, z) vectors in the convention direction = (sin θ, −cos θ)."""
    return np.arctan2(v[..., 0], -v[..., 1])


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


class Residuals:
    """r(x) for a batch of trial vectors: model minus recording at the recorded times.

    shoulder-arm-club: wrist, club-face (and shoulder) coordinates in mm, then the shoulder-angle
    constraint row w (θ_s(impact) − θ_s*).  Arm-club models: arm angle (n0 → wrist) and club angle
    (wrist → face centre) in mrad, the section 2(c) cost.  Gaps in the recording have no
    residual.  A ``t_top`` column in X shifts the model's clock: it is sampled at t − t_top.
    """

    def __init__(
        self, ev: Evaluator, recording: Recording, shoulder_impact: float, shoulder_weight: float
    ) -> None:
        self.ev = ev
        self.rec = recording
        self.positional = "shoulders" in ev.model.bodies
        self.target = shoulder_impact
        self.weight = shoulder_weight
        if self.positional:
            parts = [getattr(recording, m) for m in ("wrist", "club", "shoulder")]
            self.data = 1e3 * np.concatenate([p.ravel() for p in parts if p is not None])
        else:
            arm, club = recording.arm_club_angles()
            self.data = 1e3 * np.concatenate([arm, club])
        self.t = np.asarray(recording.t)
        self.seen = np.isfinite(self.data)
        self.data = self.data[self.seen]
        self.size = self.data.size + int(self.positional)

    def __call__(self, names: tuple[str, ...], X: np.ndarray) -> np.ndarray:
        if T_TOP not in names:
            return self._run(names, X, None)
        i = names.index(T_TOP)
        model_names = names[:i] + names[i + 1 :]
        shift = X[:, i]
        rest = np.delete(X, i, axis=1)
        out = np.empty((X.shape[0], self.size))
        # Trials share a clock wherever they share t_top (a Jacobian has three clocks).
        for s in np.unique(shift):
            rows = shift == s
            out[rows] = self._run(model_names, rest[rows], self.t - s)
        return out

    def _run(self, names: tuple[str, ...], X: np.ndarray, t: np.ndarray | None) -> np.ndarray:
        batch = self.ev.run(names, X, t)
        pos = batch.positions()
        k = X.shape[0]
        if self.positional:
            parts = [pos["wrist"], pos["head"]]
            if self.rec.shoulder is not None:
                parts.append(pos["shoulder"])
            model = 1e3 * np.concatenate([p.reshape(k, -1) for p in parts], axis=1)
            r = model[:, self.seen] - self.data
            miss = self.weight * (batch.impact_angles()[:, 0] - self.target)
            r = np.column_stack([r, miss])
        else:
            arm = _angle(pos["wrist"])
            club = _angle(pos["head"] - pos["wrist"])
            model = 1e3 * np.concatenate([arm, club], axis=1)
            r = 1e3 * _wrap((model[:, self.seen] - self.data) * 1e-3)
        return np.where(np.isfinite(r), r, MISSING_RESIDUAL)


# --- the staged, restarted least-squares fit ---------------------------------------------------


class _Problem:
    """One least-squares run over a subspace, its Jacobian by central differences in one batch."""

    def __init__(self, residuals: Residuals, space: Space, held: np.ndarray, full: Space) -> None:
        self.res = residuals
        self.space = space
        self.full = full
        self.held = held  # full-space vector supplying the parameters not in ``space``
        self.idx = [full.names.index(n) for n in space.names]
        self.best_x: np.ndarray | None = None
        self.best_cost = math.inf

    def embed(self, X: np.ndarray) -> np.ndarray:
        out = np.repeat(self.held[None, :], X.shape[0], axis=0)
        out[:, self.idx] = X
        return out

    def fun(self, x: np.ndarray) -> np.ndarray:
        r = self.res(self.full.names, self.embed(x[None, :]))[0]
        cost = 0.5 * float(r @ r)
        if cost < self.best_cost:
            self.best_cost, self.best_x = cost, x.copy()
        return r

    def jac(self, x: np.ndarray) -> np.ndarray:
        return jacobian(self.res, self.full.names, self.embed(x[None, :])[0], self.idx, self.full)


def jacobian(
    res: Residuals,
    names: tuple[str, ...],
    x: np.ndarray,
    idx: list[int],
    space: Space,
    step: float = FD_STEP,
) -> np.ndarray:
    """∂r/∂x_i for the columns ``idx`` by central differences, all 2n trials in one batch;
    steps are ``step`` × typical size, shortened one-sidedly at a bound."""
    n = len(idx)
    X = np.repeat(x[None, :], 2 * n, axis=0)
    h = step * space.scale[idx]
    for c, i in enumerate(idx):
        X[2 * c, i] = min(x[i] + h[c], space.upper[i])
        X[2 * c + 1, i] = max(x[i] - h[c], space.lower[i])
    r = res(names, X)
    dx = X[0::2, idx].diagonal() - X[1::2, idx].diagonal()
    return ((r[0::2] - r[1::2]) / dx[:, None]).T


def _least_squares(problem: _Problem, x0: np.ndarray, max_nfev: int) -> tuple[np.ndarray, float]:
    """Bounded trust-region least squares; on budget expiry the best point seen so far."""
    sp = problem.space
    try:
        sol = least_squares(
            problem.fun,
            np.clip(x0, sp.lower, sp.upper),
            jac=problem.jac,
            bounds=(sp.lower, sp.upper),
            x_scale=sp.scale,
            method="trf",
            max_nfev=max_nfev,
            xtol=1e-10,
            ftol=1e-10,
        )
        if sol.cost <= problem.best_cost:
            return sol.x, float(sol.cost)
    except BudgetExpired:
        if problem.best_x is None:
            raise
    return problem.best_x, problem.best_cost


def default_start(model: str, recording: Recording) -> dict[str, float]:
    """A neutral first guess: the paper's standard man (shoulder-arm-club, Tables 3–4), the
    standard body with a compliant driver (arm-club-flex, Table 3) or Table 1 (arm-club), with
    the geometry read off the recording's first frame."""
    if model == "shoulder-arm-club":
        base = standard_man()
    elif model == "arm-club-flex":
        body = TABLE_3["gmh"]
        base = {
            **TABLE_3_COMMON,
            **body,
            "tau_a0": 50.0,
            "tau_a1": 1000.0,
            "tau_a2": 0.0,
            "tau_wmx": 30.0,
            "t_w": 0.05,
        }
    else:
        base = {**TABLE_1, **SECTION_2B_TORQUES, "t_w": 0.05}
    return {**base, **first_frame_geometry(get_model(model), base, recording)}


def first_frame_geometry(
    model: Model, params: Mapping[str, float], recording: Recording
) -> dict[str, float]:
    """Starting angles (and, for shoulder-arm-club, arm and club lengths z2, z5) measured from
    the recording's first frame without gaps, the swing being at rest there."""
    recording.require(FULL_SWING, "a fit")
    assert recording.wrist is not None and recording.club is not None  # narrowed by require
    first = int(np.flatnonzero(~recording.dropped)[0])
    wrist, club = recording.wrist[first], recording.club[first]
    if "shoulders" not in model.bodies:
        arm, clubangle = recording.arm_club_angles()
        return {"theta_a0": float(arm[first]), "theta_w0": float(clubangle[first] - arm[first])}
    th_s = params.get("theta_s0", model.parameters["theta_s0"].default)
    if recording.shoulder is not None:
        shoulder = recording.shoulder[first]
    else:
        shoulder = params["y1"] * np.array([math.cos(th_s), math.sin(th_s)])
    arm_v, club_v = wrist - shoulder, club - wrist
    arm = float(_angle(arm_v))
    return {
        "z2": -float(np.hypot(*arm_v)),
        "z5": -float(np.hypot(*club_v)),
        "theta_arm0": float(_wrap(np.array(arm - th_s))),
        "theta_grip0": float(_wrap(np.array(float(_angle(club_v)) - arm))),
    }


def fit(
    recording: Recording,
    model: str = "shoulder-arm-club",
    start: Mapping[str, float] | None = None,
    progress: ProgressCallback | None = None,
    cancel: CancelCheck | None = None,
    time_budget: float | None = None,
    seed: int = 0,
    shoulder_impact: float = SHOULDER_IMPACT,
    shoulder_weight: float = SHOULDER_WEIGHT,
    t_top_window: float = 0.0,
) -> FitResult:
    """Fit ``model`` to ``recording`` (docs/sim-api.md).

    ``start``: parameters to start from (held ones included; missing ones from
    :func:`default_start`).  The staged fit also tries the geometry measured from the first frame
    and keeps whichever start the data prefer.  ``seed`` orders ties among restarts (the fit is
    deterministic).  ``shoulder_impact`` θ_s* (rad) and ``shoulder_weight`` w (mm/rad): the
    constraint term (shoulder-arm-club).  ``t_top_window`` (s): when positive, the model's
    t = 0 is fitted as ``t_top`` within ± the window about the recording's t = 0 (see the
    module); 0 takes the recording's t = 0 as the top.  On budget expiry the best fit so far is
    returned with ``stopped_early``; cancelling raises :class:`sim.progress.Cancelled`.
    """
    t0 = time.monotonic()
    if not isinstance(recording, Recording):
        raise RecordingError(f"expected a Recording, got {type(recording).__name__}")
    recording.require(FULL_SWING, "a fit")
    m = get_model(model)
    if m.name not in FREE:
        raise ParameterError(f"model {m.name!r} cannot be fitted (known: {', '.join(FREE)})")
    tracker = Tracker(monotone(progress), cancel, time_budget)
    base = {**default_start(m.name, recording), **(start or {})}
    table = m.table(base, 1)  # validates, fills defaults
    held = {k: float(v[0]) for k, v in table.items() if k not in m.limits or k in base}
    if not (0.0 <= t_top_window <= MAX_T_TOP_WINDOW):
        raise ParameterError(f"t_top_window {t_top_window!r} s is outside 0-{MAX_T_TOP_WINDOW:g} s")
    ranges = dict(ARM_CLUB_RANGES if m.name != "shoulder-arm-club" else RANGES)
    names = FREE[m.name]
    if t_top_window > 0.0:
        names += (T_TOP,)
        ranges[T_TOP] = (-t_top_window, t_top_window, T_TOP_SCALE)
    full = Space.of(names, ranges)
    ev = Evaluator(m, held, tracker, t_samples=np.asarray(recording.t), t_post=T_POST)
    res = Residuals(ev, recording, shoulder_impact, shoulder_weight)
    stages: list[dict[str, Any]] = []
    stopped = False

    x_start = full.vector({T_TOP: 0.0, **held})
    measured = full.vector({T_TOP: 0.0, **held, **first_frame_geometry(m, held, recording)})
    x_best, cost_best = x_start, math.inf
    try:
        ev.fraction, ev.message = 0.0, "choosing the start"
        r = res(full.names, np.vstack([x_start, measured]))
        costs = 0.5 * (r * r).sum(axis=1)
        pick = int(np.argmin(costs))
        x_best, cost_best = (x_start, measured)[pick], float(costs[pick])
        stages.append({"stage": "start", "cost": cost_best, "from": ("given", "first frame")[pick]})
        tracker.report(0.02, "start chosen", cost_best)

        # Stage 1: the well-determined parameters, the others held at the start.
        first = full.subspace(FIRST_STAGE[m.name] + names[len(FREE[m.name]) :])
        ev.fraction, ev.message = 0.05, "stage 1: strengths, geometry, starting angles"
        p1 = _Problem(res, first, x_best, full)
        x1, c1 = _least_squares(p1, first.vector(dict(zip(full.names, x_best))), FIRST_NFEV)
        x_best, cost_best = p1.embed(x1[None, :])[0], c1
        stages.append({"stage": "well-determined", "cost": c1, "n_simulations": ev.n_simulations})
        tracker.report(0.3, "stage 1 done", c1)

        # Global check: scan τ_a1 over arm-torque build-up times in one batch; refine the best
        # distinct minima and the staged solution with all parameters free.
        starts = [x_best]
        i_a1 = full.names.index("tau_a1")
        if m.name == "shoulder-arm-club":
            grid = held_tau_amx(full, x_best) / RAMP_TIMES
        else:
            grid = np.linspace(full.lower[i_a1], full.upper[i_a1], 18)
        grid = np.clip(grid, full.lower[i_a1], full.upper[i_a1])
        X = np.repeat(x_best[None, :], len(grid), axis=0)
        X[:, i_a1] = grid
        ev.fraction, ev.message = 0.3, "scanning the arm-torque rate"
        r = res(full.names, X)
        scan = 0.5 * (r * r).sum(axis=1)
        for j in _local_minima(scan, np.random.default_rng(seed)):
            if all(abs(grid[j] - s[i_a1]) > 0.25 * abs(s[i_a1]) for s in starts):
                starts.append(X[j])
            if len(starts) > RESTARTS:
                break
        stages.append({"stage": "tau_a1 scan", "starts": [float(s[i_a1]) for s in starts]})

        # Every start gets a short run; the best is then run to convergence.
        runs = []
        for k, s in enumerate(starts):
            ev.fraction = 0.35 + 0.4 * k / len(starts)
            ev.message = f"stage 2: all parameters, start {k + 1} of {len(starts)}"
            x2, c2 = _least_squares(_Problem(res, full, s, full), s, SCOUT_NFEV)
            runs.append((c2, k, x2))
            stages.append(
                {
                    "stage": f"all parameters from tau_a1 = {s[i_a1]:.0f}",
                    "cost": c2,
                    "n_simulations": ev.n_simulations,
                }
            )
            tracker.report(0.35 + 0.4 * (k + 1) / len(starts), ev.message, min(c2, cost_best))
        c2, k, x2 = min(runs, key=lambda run: run[:2])
        ev.fraction, ev.message = 0.75, "stage 2: converging the best start"
        x2, c2 = _least_squares(_Problem(res, full, x2, full), x2, FINAL_NFEV)
        stages.append({"stage": "converged", "cost": c2, "n_simulations": ev.n_simulations})
        if c2 < cost_best:
            x_best, cost_best = x2, c2
    except BudgetExpired:
        stopped = True

    sig, poor = _uncertainties(res, full, x_best)
    tracker.report(1.0, "fit done", cost_best)
    return _result(m, ev, res, full, x_best, cost_best, sig, poor, stages, stopped, t0, recording)


def held_tau_amx(space: Space, x: np.ndarray) -> float:
    return float(x[space.names.index("tau_amx")])


def _local_minima(cost: np.ndarray, rng: np.random.Generator) -> list[int]:
    """Indices of the scan's local minima, lowest first (ties in random order)."""
    c = np.concatenate([[np.inf], cost, [np.inf]])
    idx = [i - 1 for i in range(1, len(c) - 1) if c[i] <= c[i - 1] and c[i] <= c[i + 1]]
    order = rng.permutation(len(idx))
    return sorted((idx[o] for o in order), key=lambda i: cost[i])


def _uncertainties(
    res: Residuals, space: Space, x: np.ndarray
) -> tuple[dict[str, float | None], list[str]]:
    """σ_i = √((JᵀJ)⁻¹)_ii s at x; None along directions the data do not determine."""
    try:
        J = jacobian(res, space.names, x, list(range(len(space.names))), space)
        r = res(space.names, x[None, :])[0]
    except BudgetExpired:
        # No batch is left in the budget for a Jacobian; σ unknown rather than invented.
        return dict.fromkeys(space.names), list(space.names)
    n_data = res.data.size  # the samples seen: gaps carry no information
    s2 = float(r[:n_data] @ r[:n_data]) / max(1, n_data - len(space.names))
    Js = J * space.scale[None, :]
    # A parameter that moves no residual at all (a switch time after the last sample, a slope
    # clipped by its cap) is undetermined: no σ.  The rest share (JᵀJ)⁻¹ on their columns.
    norms = np.linalg.norm(Js, axis=0)
    live = norms > 1e-9 * norms.max()
    var = np.full(len(space.names), np.inf)
    var[live] = np.diag(np.linalg.pinv(Js[:, live].T @ Js[:, live], rcond=1e-15, hermitian=True))
    sig: dict[str, float | None] = {}
    poor: list[str] = []
    for i, name in enumerate(space.names):
        s = float(math.sqrt(var[i] * s2) * space.scale[i]) if np.isfinite(var[i]) else None
        sig[name] = s
        if s is None or s > POOR_FRACTION * max(abs(x[i]), space.scale[i]):
            poor.append(name)
    return sig, poor


def _result(
    m: Model,
    ev: Evaluator,
    res: Residuals,
    space: Space,
    x: np.ndarray,
    cost: float,
    sig: dict[str, float | None],
    poor: list[str],
    stages: list[dict[str, Any]],
    stopped: bool,
    t0: float,
    rec: Recording,
) -> FitResult:
    params = ev.params(space.names, x)
    t_top = params.pop(T_TOP, 0.0)
    swing = simulate(m, params, sample=HISTORY_SAMPLE)
    at_rec = simulate_batch(m, params, 1, t_samples=np.asarray(rec.t) - t_top, t_post=T_POST)
    ev.n_simulations += 3
    pos = at_rec.positions()
    fitted = at_rec.history(0)
    fitted["t"] = np.asarray(rec.t)
    markers = {"wrist": ("wrist", rec.wrist), "club": ("head", rec.club)}
    if rec.shoulder is not None:
        markers["shoulder"] = ("shoulder", rec.shoulder)
    residuals: dict[str, list[float | None]] = {"t": [float(t) for t in rec.t]}
    squares = []
    for key, (point, data) in markers.items():
        d = 1e3 * (pos[point][0] - data)
        squares.append(d.ravel() ** 2)
        residuals[key] = [
            None if math.isnan(v) else round(float(v), 4) for v in np.hypot(d[:, 0], d[:, 1])
        ]
    rms = float(math.sqrt(np.nanmean(np.concatenate(squares))))
    shoulder = None
    if res.positional:
        shoulder = {
            "target": res.target,
            "weight_mm_per_rad": res.weight,
            "fitted": float(at_rec.impact_angles()[0, 0]),
        }
    return FitResult(
        model=m.name,
        parameters=params,
        free=tuple(n for n in space.names if n != T_TOP),
        uncertainties=sig,
        poorly_identified=poor,
        rms_residual_mm=rms,
        residuals_mm=residuals,
        impact_speed=swing.impact_speed,
        impact_time=swing.impact_time,
        shoulder_impact=shoulder,
        history=history_to_json(swing.history),
        fitted=history_to_json(fitted),
        cost=cost,
        n_simulations=ev.n_simulations,
        wall_time_s=time.monotonic() - t0,
        stopped_early=stopped,
        stages=stages,
        t_top=t_top,
        dropped_samples=int(rec.dropped.sum()),
    )
