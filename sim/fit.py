"""Identification (sections 2(c) and 3(a)): fit a swing model to a recorded swing.

- shoulder-arm-club: the 13 parameters of the golfers' vectors (docs/model.md, "Best-fit vectors")
  ``[τ_smx, τ_amx, τ_wmx, τ_s2, τ_a1, τ_a2, t_s, t_a, t_w, z2, z5, θ_arm0, θ_grip0]`` fitted to
  the (y, z) positions of wrist and club-face centre (and shoulder joint, when recorded), with
  the paper's constraint term on the shoulder angle at impact;
- arm-club-flex (and arm-club): τa0, τa1, τa2, τ_wmx, t_w and the starting angles Q(1), Q(2)
  fitted to the arm and club angles, as in section 2(c).

Cost: Σ r², r the model-minus-recorded coordinates (mm) or angles (mrad) at the recorded
times.  Method (docs/model.md, "Identification"), global by construction: ``STARTS`` starts
spread over the strengths and every poorly determined direction (the arm-torque build-up, t_w,
the late slopes and their times), advanced together by a batched Levenberg–Marquardt
(:mod:`sim.multistart`, one integrator batch an iteration); the winner converged by bounded
least squares (``least_squares``, trust region reflective, ``x_scale`` the typical sizes,
central-difference Jacobians in one batch of 2n); then a probe of the arm torque's other
branches, keeping the arms' rate of build-up, run once more about a branch it takes.
Uncertainties: σ = √diag((JᵀJ)⁻¹) s, s² = Σ r²/(m − n), at the solution, widened to reach
every other minimum found within Δχ² = 4 and, for the strengths, to their profile (the arm's
cap's along its valley: docs/model.md, "σ").  The result carries the noise the recording
shows (:mod:`sim.noise`), RMS ÷ noise and the fit-quality warning (:mod:`sim.fit_quality`).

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
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import qmc

from sim.arm_torque import PARAMETERS as ARM_LAW
from sim.arm_torque import build_up, same_history
from sim.body_check import BODY, BodyNote, assess_body, body_assumed, delta_chi2
from sim.fit_quality import FitWarning, assess
from sim.measured import (
    REAL_SWING,
    REAL_SWING_KEEP,
    Comparison,
    compare,
    late_speeds,
    real_swing_starts,
    recording_start,
)
from sim.models import Model, ParameterError, get_model
from sim.multistart import held_fits, multistart
from sim.noise import marker_noise
from sim.presets import (
    SECTION_2B_TORQUES,
    TABLE_1,
    TABLE_3,
    TABLE_3_COMMON,
    VECTOR_NAMES,
    standard_man,
)
from sim.progress import CancelCheck, ProgressCallback, Tracker
from sim.recording import FULL_SWING, Recording, RecordingError, plane_angle
from sim.results import HistoryJSON, SearchResult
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
    # A real swing's freedoms (sim.measured.REAL_SWING): a slow build-up of the torques (λ down
    # to a 200 ms rise), the wrists' late braking, the recorded wrist point within a wrist's
    # breadth of the hinge.
    "lam": (5.0, 300.0, 10.0),
    "tau_w2": (-5000.0, 5000.0, 200.0),
    "t_w2": (0.0, 0.6, 0.05),
    "e_wy": (-0.05, 0.05, 0.01),
    "e_wz": (-0.05, 0.05, 0.01),
    "e_ay": (-0.05, 0.05, 0.01),
    "e_az": (-0.05, 0.05, 0.01),
    # How far the recorded hub sits above n0 in the plane (sim.models.HUB_OFFSET): markers on
    # the acromions sit on top of the shoulder joints, never below them.
    "hub_ez": (0.0, 0.06, 0.01),
}
ARM_CLUB_RANGES = {**RANGES, "tau_a1": (-2.0e4, 6.0e4, 500.0), "tau_a2": (-2.0e5, 2.0e5, 1000.0)}

ARM_CLUB_FREE = ("tau_a0", "tau_a1", "tau_a2", "tau_wmx", "t_w", "theta_a0", "theta_w0")
#: Free parameters (docs/model.md, "Identification").
FREE = {
    "shoulder-arm-club": VECTOR_NAMES,
    "arm-club-flex": ARM_CLUB_FREE,
    "arm-club": ARM_CLUB_FREE,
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
#: Arm-torque build-up times τ_amx/τ_a1 (s) a session fit scans (sim.session_fit).
RAMP_TIMES = np.geomspace(0.004, 0.2, 18)
#: The global stage: starts per round, and the (iterations, starts kept) schedule of the
#: batched Levenberg–Marquardt (sim.multistart) that advances them; the winner's final run.
STARTS = 32
KEEP = ((4, 6), (8, 2))
FINAL_NFEV = 60
#: The branch probe (sim.fit.branch_starts): late arm-torque slopes (N m/s), their start
#: times (s), the cap's move against the slope's sign, and its (iterations, starts kept)
#: schedule (sim.multistart).
PROBE_TAU_A2 = (-400.0, -150.0, 150.0, 400.0)
PROBE_T_A = (0.0, 0.06, 0.12)
PROBE_CAP = 0.1
PROBE_KEEP = ((14, 12),)
#: A probe row whose arm ramp τ_a1 is set to keep the fit's own build-up rate differs from the
#: plain row when their τ_a1 differ by more than this fraction; it is then probed too.
PROBE_RAMP_DIFFERS = 0.2
#: The most probes, each about the branch the last one took.
PROBE_ROUNDS = 2
#: The deepest search a caller may ask for (``restarts``).
MAX_RESTARTS = 20
#: Where the starts spread (sim.fit.spread_starts): strengths within ± this fraction of the
#: start's; arm-torque build-up times τ_amx/τ_a1 (s, log-uniform); the wrist switch t_w (s);
#: the late arm- and shoulder-torque slopes τ_a2, τ_s2 (N m/s) and their times t_a, t_s (s).
#: Wider than the population of golfers the fit is tested on (sim.population), so that its
#: edges are inside the spread.
SPREAD_STRENGTH = 0.45
SPREAD_RAMP = (0.004, 0.15)
SPREAD_T_W = (-0.03, 0.1)
SPREAD_TAU_A2 = (-300.0, 300.0)
SPREAD_T_A = (0.0, 0.2)
SPREAD_TAU_S2 = (-300.0, 300.0)
SPREAD_T_S = (0.0, 0.35)
#: Other minima within this Δχ² of the fit's (2σ for one parameter) widen σ to reach them.
BASIN_CHI2 = 4.0
#: The parameters whose σ is read off their profile as well as the curvature (docs/model.md,
#: "σ"): the strengths a coach is shown, each held at x ± 2σ and at x ± these fractions of its
#: value, the rest fitted again by PROFILE_ITERATIONS batched iterations.  Only the arm's cap
#: is held further out: it trades with its ramp τ_a1 while the arms sit on their stop, a
#: plateau its curvature misses, where the others' profiles keep to their curvature (over the
#: population, their 2σ coverage is the same either way).  A point PROFILE_BETTER in Δχ²
#: below the fit is a better start.
PROFILED: dict[str, dict[str, tuple[float, ...]]] = {
    "shoulder-arm-club": {"tau_smx": (), "tau_amx": (0.04, 0.08, 0.16), "tau_wmx": ()}
}
#: The arm's cap held further out trades with its ramp along a valley that turns (τ_a1 against
#: the late slope τ_a2 from t_a ≈ 0), and a held fit from x alone stops at its wall.  So each
#: point held at a fraction (PROFILED) also starts from up to PROFILE_ENDS other minima of the
#: search within Δχ² = BASIN_CHI2 of x, the farthest first, and takes the lowest of its starts.
PROFILE_ENDS = 3
PROFILE_ITERATIONS = 20
PROFILE_BETTER = 1.0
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
#: The moving hub's clock: the recording-clock time of the model's t = 0 (sim.models.HUB).
HUB_T0 = "hub_t0"
MAX_T_TOP_WINDOW = 0.1


@dataclass(kw_only=True)
class FitResult(SearchResult):
    """A fitted swing: parameters (the held ones included), their σ for the free ones, the fit's
    residuals and the swing it implies.  Lengths m, times s, torques N m, speeds m/s."""

    uncertainties: dict[str, float | None]
    poorly_identified: list[str]
    rms_residual_mm: float
    residuals_mm: dict[str, list[float | None]]
    shoulder_impact: dict[str, float] | None
    fitted: HistoryJSON
    cost: float
    stages: list[dict[str, Any]] = field(default_factory=list)
    t_top: float = 0.0
    dropped_samples: int = 0
    #: The marker noise the recording shows (mm per coordinate, sim.noise; None if too few
    #: samples), the RMS residual ÷ that noise, and the warning when the fit falls short of
    #: it (sim.fit_quality).
    noise_mm: float | None = None
    rms_ratio: float | None = None
    warning: FitWarning | None = None
    #: Whether the body was assumed (not given, sim.body_check), the χ² drop freeing it would
    #: bring, and the note when the swing rejects it.
    body_assumed: bool = False
    body_delta_chi2: float | None = None
    body_note: BodyNote | None = None
    #: The fitted impact beside the one the capture measured (sim.measured), when it did.
    measured: Comparison | None = None
    #: σ of the fitted impact speed (m/s, :func:`_speed_sigma`); None when it is unknown.
    impact_speed_sigma: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (docs/sim-api.md); an unbounded σ is None."""
        out = {
            **super().to_dict(),
            "uncertainties": self.uncertainties,
            "poorly_identified": self.poorly_identified,
            "rms_residual_mm": self.rms_residual_mm,
            "residuals_mm": self.residuals_mm,
            "fitted": self.fitted,
            "cost": self.cost,
            "stages": self.stages,
            "t_top": self.t_top,
            "dropped_samples": self.dropped_samples,
            "noise_mm": self.noise_mm,
            "rms_ratio": self.rms_ratio,
            "warning": None if self.warning is None else self.warning.to_dict(),
            "body_assumed": self.body_assumed,
            "body_delta_chi2": self.body_delta_chi2,
            "body_note": None if self.body_note is None else self.body_note.to_dict(),
            "impact_speed_sigma": self.impact_speed_sigma,
        }
        if self.measured is not None:
            out["measured"] = self.measured.to_dict()
        if self.shoulder_impact is not None:
            out["shoulder_impact"] = self.shoulder_impact
        return out


# --- residuals ---------------------------------------------------------------------------------


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


class Residuals:
    """r(x) for a batch of trial vectors: model minus recording at the recorded times.

    shoulder-arm-club: wrist, club-face (and shoulder) coordinates in mm, then the shoulder-angle
    constraint row w (θ_s(impact) − θ_s*).  Arm-club models: arm angle (n0 → wrist) and club angle
    (wrist → face centre) in mrad, the section 2(c) cost.  Gaps in the recording have no
    residual.  A ``t_top`` column in X shifts the model's clock: it is sampled at t − t_top, and
    a moving hub's path (on the recording's clock) starts there too (``hub_t0``).
    """

    def __init__(
        self,
        ev: Evaluator,
        recording: Recording,
        shoulder_impact: float,
        shoulder_weight: float,
        speed_weight: float = 0.0,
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
        self.speed_weight = speed_weight
        self.speed_frames, self.speeds = late_speeds(recording)
        if not (self.positional and speed_weight > 0.0):
            self.speed_frames = self.speed_frames[:0]
        self.size = self.data.size + int(self.positional) + len(self.speed_frames)
        self.moving_hub = HUB_T0 in ev.base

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
            if self.moving_hub:
                clock = np.full((int(rows.sum()), 1), s)
                out[rows] = self._run(
                    model_names + (HUB_T0,), np.hstack([rest[rows], clock]), self.t - s
                )
            else:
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
            if len(self.speed_frames):
                # The model's face read as the capture's: central differences at its samples.
                k, t, head = self.speed_frames, self.t, pos["head"]
                v = np.linalg.norm(head[:, k + 1] - head[:, k - 1], axis=2) / (t[k + 1] - t[k - 1])
                r = np.column_stack([r, self.speed_weight * (v - self.speeds)])
        else:
            arm = plane_angle(pos["wrist"])
            club = plane_angle(pos["head"] - pos["wrist"])
            model = 1e3 * np.concatenate([arm, club], axis=1)
            r = 1e3 * _wrap((model[:, self.seen] - self.data) * 1e-3)
        return np.where(np.isfinite(r), r, MISSING_RESIDUAL)


# --- the global fit ------------------------------------------------------------------------------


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
        r: np.ndarray = self.res(self.full.names, self.embed(x[None, :]))[0]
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
    J: np.ndarray = ((r[0::2] - r[1::2]) / dx[:, None]).T
    return J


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
    if problem.best_x is None:  # least_squares returns only after evaluating the residuals
        raise BudgetExpired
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
    wrists, clubs = recording.full_swing("the first frame's geometry")
    first = int(np.flatnonzero(~recording.dropped)[0])
    wrist, club = wrists[first], clubs[first]
    # A moving hub: the chain hangs from where the hub was then.
    hub = np.zeros(2) if recording.hub is None else np.nan_to_num(recording.hub[first])
    wrist, club = wrist - hub, club - hub
    if "shoulders" not in model.bodies:
        arm, clubangle = recording.arm_club_angles()
        return {"theta_a0": float(arm[first]), "theta_w0": float(clubangle[first] - arm[first])}
    th_s = model.value(params, "theta_s0")
    shoulder: np.ndarray
    if recording.shoulder is not None:
        shoulder = recording.shoulder[first] - hub
    else:
        shoulder = params["y1"] * np.array([math.cos(th_s), math.sin(th_s)])
    arm_v, club_v = wrist - shoulder, club - wrist
    arm_angle = float(plane_angle(arm_v))
    return {
        "z2": -float(np.hypot(*arm_v)),
        "z5": -float(np.hypot(*club_v)),
        "theta_arm0": float(_wrap(np.array(arm_angle - th_s))),
        "theta_grip0": float(_wrap(np.array(float(plane_angle(club_v)) - arm_angle))),
    }


def spread_starts(model: str, space: Space, x: np.ndarray, k: int, seed: int = 0) -> np.ndarray:
    """``x`` and ``k`` − 1 starts spread about it (k, n): a scrambled Sobol' sequence (``seed``)
    over the strengths (± ``SPREAD_STRENGTH`` of x's), the arm-torque build-up time
    τ_amx/τ_a1 (log-uniform over ``SPREAD_RAMP``), t_w, τ_a2, t_a, τ_s2 and t_s for
    shoulder-arm-club;
    over τ_wmx, τa1 (its bounds) and t_w for the arm-club models.  Every other parameter is
    x's: the geometry and starting angles are measured, and the local search sets them."""
    if model == "shoulder-arm-club":
        return sobol_starts(space, x, k, seed, ("tau_smx", "tau_amx", "tau_wmx"), TIMING, "tau_amx")
    i = space.names.index("tau_a1")
    absolute = {"t_w": SPREAD_T_W, "tau_a1": (space.lower[i], space.upper[i])}
    return sobol_starts(space, x, k, seed, ("tau_wmx",), absolute)


#: The timing directions the starts spread over (sim.fit.sobol_starts), where they are free.
TIMING = {
    "t_w": SPREAD_T_W,
    "tau_a2": SPREAD_TAU_A2,
    "t_a": SPREAD_T_A,
    "tau_s2": SPREAD_TAU_S2,
    "t_s": SPREAD_T_S,
}


def sobol_starts(
    space: Space,
    x: np.ndarray,
    k: int,
    seed: int,
    relative: Sequence[str] = (),
    absolute: Mapping[str, tuple[float, float]] | None = None,
    ramp_cap: str | float | None = None,
) -> np.ndarray:
    """``x`` and ``k`` − 1 starts about it (k, n) on a scrambled Sobol' sequence (``seed``):
    the ``relative`` parameters within ± ``SPREAD_STRENGTH`` of x's, the ``absolute`` ones
    uniform over their (lo, hi) (those of ``space`` only), and, with ``ramp_cap``, τ_a1 from an
    arm-torque build-up time τ_amx/τ_a1 log-uniform over ``SPREAD_RAMP``, τ_amx being that
    column of the starts (a name) or a value held outside ``space`` (a number).  The rest are
    x's."""
    i = {name: space.names.index(name) for name in space.names}
    spread = {n: r for n, r in (absolute or {}).items() if n in i}
    ramp = ramp_cap is not None and "tau_a1" in i
    u = qmc.Sobol(len(relative) + len(spread) + ramp, seed=seed).random(k)[1:]
    X = np.repeat(x[None, :], k, axis=0)
    for c, name in enumerate(relative):
        X[1:, i[name]] = x[i[name]] * (1.0 + SPREAD_STRENGTH * (2.0 * u[:, c] - 1.0))
    for c, (name, (lo, hi)) in enumerate(spread.items(), start=len(relative)):
        X[1:, i[name]] = lo + (hi - lo) * u[:, c]
    if ramp:
        lo, hi = np.log(SPREAD_RAMP)
        cap = X[1:, i[ramp_cap]] if isinstance(ramp_cap, str) else ramp_cap
        X[1:, i["tau_a1"]] = cap / np.exp(lo + (hi - lo) * u[:, -1])
    clipped: np.ndarray = np.clip(X, space.lower, space.upper)
    return clipped


def branch_starts(model: str, space: Space, x: np.ndarray) -> np.ndarray:
    """Starts from ``x`` on the arm-torque law's other branches (shoulder-arm-club; none for
    the arm-club models): τ_a2 of ``PROBE_TAU_A2`` from each ``PROBE_T_A``, τ_amx raised under a
    falling slope and lowered under a rising one (a cap with a falling slope after it draws much
    the same swing as a lower cap).  Where x builds its arm torque with its slope as well as its
    ramp (a slow τ_a1 and a rising τ_a2 from t_a ≈ 0 draw a fast ramp), a row that keeps τ_a1
    leaves the arms without their torque; so each row is also probed with τ_a1 set to keep x's
    rate of build-up (:func:`sim.arm_torque.build_up`), when that τ_a1 differs from the row's
    by more than ``PROBE_RAMP_DIFFERS``."""
    if model != "shoulder-arm-club":
        return np.zeros((0, x.size))
    i = {name: space.names.index(name) for name in ARM_LAW}
    built = build_up(*(float(x[i[n]]) for n in ARM_LAW))
    rows = []
    for slope in PROBE_TAU_A2:
        for t_a in PROBE_T_A:
            row = x.copy()
            row[i["tau_a2"]], row[i["t_a"]] = slope, t_a
            row[i["tau_amx"]] *= 1.0 - PROBE_CAP * np.sign(slope)
            rows.append(row)
            if built is None:
                continue
            peak, t_peak = built
            rate = peak / t_peak - (slope if t_a < t_peak else 0.0)
            if abs(rate - row[i["tau_a1"]]) > PROBE_RAMP_DIFFERS * row[i["tau_a1"]]:
                kept = row.copy()
                kept[i["tau_a1"]] = rate
                rows.append(kept)

    out: np.ndarray = np.clip(np.array(rows).reshape(-1, x.size), space.lower, space.upper)
    return out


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
    restarts: int = 0,
    extra_free: tuple[str, ...] = (),
    assumed_body: bool | None = None,
    speed_weight: float = 0.0,
) -> FitResult:
    """Fit ``model`` to ``recording`` (docs/sim-api.md).

    ``start``: parameters to start from (held ones included; missing ones from
    :func:`default_start`).  The fit also tries the geometry measured from the first frame and
    keeps whichever start the data prefer.  ``seed`` scrambles the global stage's starts (the
    fit is deterministic); ``restarts`` adds rounds of the global stage, each from ``STARTS``
    fresh starts, for a deeper search, each round's winner converged before the rounds are
    compared (unless a real swing's freedoms are free), so that it ends no worse than the first
    round alone.
    ``shoulder_impact`` θ_s* (rad) and ``shoulder_weight`` w (mm/rad): the constraint term
    (shoulder-arm-club).  ``t_top_window`` (s): when positive, the model's t = 0 is fitted as
    ``t_top`` within ± the window about the recording's t = 0 (see the module); 0 takes the
    recording's t = 0 as the top.  ``extra_free`` frees more parameters (those of RANGES: a real
    swing's, :data:`sim.measured.REAL_SWING`, and a capture hub's lift, ``hub_ez``) in the local
    stages, from their start values.  ``assumed_body``: whether the held body is an assumed one
    (the standard man scaled) rather than the golfer's identified one; None: assumed unless
    ``start`` gives it (:func:`sim.body_check.body_assumed`).  An assumed body is tested against
    the swing, and the result carries the held-body note when the swing rejects it.
    ``speed_weight`` (mm per m/s, shoulder-arm-club): when positive, the face's speeds over the
    recording's last frames before its impact (:func:`sim.measured.late_speeds`) are data too,
    rows w (v_model − v) read from the model's positions at the same samples.  On budget expiry
    the best fit so far is returned with ``stopped_early``; cancelling raises
    :class:`sim.progress.Cancelled`.
    """
    t0 = time.monotonic()
    if not isinstance(recording, Recording):
        raise RecordingError(f"expected a Recording, got {type(recording).__name__}")
    recording.require(FULL_SWING, "a fit")
    m = get_model(model)
    if m.name not in FREE:
        raise ParameterError(f"model {m.name!r} cannot be fitted (known: {', '.join(FREE)})")
    tracker = Tracker(monotone(progress), cancel, time_budget)
    base = {**default_start(m.name, recording), **recording_start(recording), **(start or {})}
    table = m.table(base, 1)  # validates, fills defaults
    held = {k: float(v[0]) for k, v in table.items() if k not in m.limits or k in base}
    if not (0.0 <= t_top_window <= MAX_T_TOP_WINDOW):
        raise ParameterError(f"t_top_window {t_top_window!r} s is outside 0-{MAX_T_TOP_WINDOW:g} s")
    ranges = dict(ARM_CLUB_RANGES if m.name != "shoulder-arm-club" else RANGES)
    unknown = [
        n for n in extra_free if n not in ranges or n in FREE[m.name] or n not in m.parameters
    ]
    if unknown:
        raise ParameterError(f"{unknown[0]!r} cannot be freed in a {m.name} fit")
    names = FREE[m.name] + tuple(extra_free)
    real_swing = any(n in REAL_SWING for n in extra_free)
    if t_top_window > 0.0:
        names += (T_TOP,)
        ranges[T_TOP] = (-t_top_window, t_top_window, T_TOP_SCALE)
    if not (isinstance(restarts, int) and 0 <= restarts <= MAX_RESTARTS):
        raise ParameterError(f"restarts {restarts!r} is not a whole number 0-{MAX_RESTARTS}")
    full = Space.of(names, ranges)
    # The global stage holds t_top (a capture's top is segmented to a few ms): every start
    # then shares the recording's clock, and each iteration stays one batch.
    search = full.subspace(FREE[m.name])
    ev = Evaluator(m, held, tracker, t_samples=np.asarray(recording.t), t_post=T_POST)
    res = Residuals(ev, recording, shoulder_impact, shoulder_weight, speed_weight)
    stages: list[dict[str, Any]] = []
    stopped = False

    x_start = full.vector({T_TOP: 0.0, **held})
    measured = full.vector({T_TOP: 0.0, **held, **first_frame_geometry(m, held, recording)})
    x_best, cost_best = x_start, math.inf
    # Where the searches ended: other minima, for σ (_basin_spread).
    ends: list[tuple[float, np.ndarray]] = []
    try:
        ev.fraction, ev.message = 0.0, "choosing the start"
        r = res(full.names, np.vstack([x_start, measured]))
        costs = 0.5 * (r * r).sum(axis=1)
        pick = int(np.argmin(costs))
        x_best, cost_best = (x_start, measured)[pick], float(costs[pick])
        stages.append({"stage": "start", "cost": cost_best, "from": ("given", "first frame")[pick]})
        tracker.report(0.02, "start chosen", cost_best)

        def embed(X: np.ndarray) -> np.ndarray:
            out = np.repeat(x_best[None, :], X.shape[0], axis=0)
            out[:, : len(search.names)] = X
            return out

        def run_starts(
            X0: np.ndarray, keep: tuple[tuple[int, int], ...], stage: str
        ) -> tuple[np.ndarray, np.ndarray, bool]:
            """The batched search from X0 (search space); its ends, full vectors, kept."""
            X, costs, expired = multistart(
                lambda X: res(full.names, embed(X)),
                X0,
                search.lower,
                search.upper,
                search.scale,
                keep,
            )
            full_x = embed(X)
            ends.extend(zip(costs, full_x))
            stages.append(
                {
                    "stage": stage,
                    "starts": len(X0),
                    "cost": float(costs[0]),
                    "n_simulations": ev.n_simulations,
                }
            )
            return full_x, costs, expired

        # The global stage: many starts spread over the directions the data determine
        # poorly, and the strengths, all advanced together, one batch per iteration.
        # Where a round's winner is converged: the global stage's space and the clock (the
        # clock is where most of a winner's cost goes), a real swing's freedoms held.
        rounds = full.subspace(tuple(n for n in full.names if n in search.names or n == T_TOP))
        for round_ in range(1 + restarts):
            ev.fraction = 0.05 + 0.6 * round_ / (1 + restarts)
            ev.message = f"global search, round {round_ + 1} of {1 + restarts}"
            X0 = spread_starts(m.name, search, x_best[: len(search.names)], STARTS, seed + round_)
            X, costs, expired = run_starts(X0, KEEP, f"global search {round_ + 1}")
            if expired:
                if costs[0] < cost_best:
                    x_best, cost_best = X[0], float(costs[0])
                raise BudgetExpired
            x_round, c_round = X[0], float(costs[0])
            if restarts and not real_swing:
                # A round's winner after the batch's few iterations need not lie in the lowest
                # of the rounds' basins: converged, a cheaper-looking winner can end far above
                # another's (B. J. Hunt's realistic capture, docs/model.md).  So with rounds
                # to compare, each winner is converged first, and a deeper search ends no
                # worse than its first round alone.  Not when a real swing's freedoms follow:
                # the basin best for the paper's vector is not the one best for them (the real
                # captures' fits ended 2.6-4.8 mm worse).
                converge = _Problem(res, rounds, X[0], full)
                y, c_round = _least_squares(converge, X[0, converge.idx], FINAL_NFEV)
                x_round = converge.embed(y[None, :])[0]
                stages.append(
                    {
                        "stage": f"round {round_ + 1} converged",
                        "cost": c_round,
                        "n_simulations": ev.n_simulations,
                    }
                )
            if c_round < cost_best:
                x_best, cost_best = x_round, c_round
            tracker.report(0.05 + 0.6 * (round_ + 1) / (1 + restarts), ev.message, cost_best)

        if extra_free:
            # A real swing's freedoms (and the recorded hub's offset), from a grid of their
            # values about the best so far (the global stage held them at their starts); t_top
            # held, one batch an iteration.
            ev.fraction = 0.66
            ev.message = "a real swing's freedoms" if real_swing else "the recorded hub's offset"
            k = len(FREE[m.name]) + len(extra_free)
            real = full.subspace(full.names[:k])

            def place(X: np.ndarray) -> np.ndarray:
                out = np.repeat(x_best[None, :], X.shape[0], axis=0)
                out[:, :k] = X
                return out

            X0 = real_swing_starts(real, x_best[:k])
            X, costs, expired = multistart(
                lambda X: res(full.names, place(X)),
                X0,
                real.lower,
                real.upper,
                real.scale,
                REAL_SWING_KEEP,
            )
            ends.extend(zip(costs, place(X)))
            stages.append(
                {
                    "stage": "real swing" if real_swing else "hub offset",
                    "starts": len(X0),
                    "cost": float(costs[0]),
                    "n_simulations": ev.n_simulations,
                }
            )
            if costs[0] < cost_best:
                x_best, cost_best = place(X[:1])[0], float(costs[0])
            if expired:
                raise BudgetExpired

        ev.fraction, ev.message = 0.7, "converging the best start"
        x2, c2 = _least_squares(_Problem(res, full, x_best, full), x_best, FINAL_NFEV)
        stages.append({"stage": "converged", "cost": c2, "n_simulations": ev.n_simulations})
        if c2 < cost_best:
            x_best, cost_best = x2, c2

        # The other branches of the arm-torque law about the fit: the slope τ_a2 of either
        # sign from early or late t_a, the cap moved to match; the data may hold them too.
        # A branch taken is probed about in turn: from a law that builds its torque by its
        # slope, the branches that keep that build-up lie one probe further.
        ev.fraction, ev.message = 0.85, "probing the arm torque's other branches"
        for _ in range(PROBE_ROUNDS):
            X0 = branch_starts(m.name, search, x_best[: len(search.names)])
            if not len(X0):
                break
            X, costs, expired = run_starts(X0, PROBE_KEEP, "branches")
            taken = False
            if costs[0] < cost_best:
                x2, c2 = _least_squares(_Problem(res, full, X[0], full), X[0], FINAL_NFEV)
                if c2 < cost_best:
                    x_best, cost_best, taken = x2, c2, True
            if expired:
                raise BudgetExpired
            if not taken:
                break
    except BudgetExpired:
        stopped = True

    assumed = body_assumed(start) if assumed_body is None else bool(assumed_body)
    test_body = assumed and res.positional
    profiled = PROFILED.get(m.name, {})
    sig, poor, stat, better, cov = _uncertainties(
        res, full, x_best, ends, cost_best, test_body, profiled
    )
    if better is not None:
        # The profile reached lower than the search: converge from there and measure again.
        try:
            x2, c2 = _least_squares(_Problem(res, full, better, full), better, FINAL_NFEV)
        except BudgetExpired:
            x2, c2, stopped = better, math.inf, True
        if c2 < cost_best:
            x_best, cost_best = x2, c2
            stages.append({"stage": "profile", "cost": c2, "n_simulations": ev.n_simulations})
            sig, poor, stat, _, cov = _uncertainties(
                res, full, x_best, ends, cost_best, test_body, profiled
            )
    tracker.report(1.0, "fit done", cost_best)
    speed_sd = None
    if cov is not None:
        try:
            speed_sd = _speed_sigma(ev, full, x_best, cov)
        except BudgetExpired:
            stopped = True
    result = _result(m, ev, res, full, x_best, cost_best, sig, poor, stages, stopped, t0, recording)
    result.impact_speed_sigma = speed_sd
    result.body_assumed = assumed
    result.body_delta_chi2 = stat
    result.body_note = None if stat is None else assess_body(stat)
    return result


def _uncertainties(
    res: Residuals,
    space: Space,
    x: np.ndarray,
    ends: Sequence[tuple[float, np.ndarray]],
    cost: float,
    test_body: bool = False,
    profiled: Mapping[str, tuple[float, ...]] | None = None,
) -> tuple[dict[str, float | None], list[str], float | None, np.ndarray | None, np.ndarray | None]:
    """σ_i = √((JᵀJ)⁻¹)_ii s at x, widened to cover the other minima the search found that the
    data cannot tell from x (``ends``: (cost, point) pairs, see :func:`_basin_spread`) and, for
    ``profiled``, to the width of their profile (:func:`_profile_sigma`); None along
    directions the data do not determine.  With ``test_body``, also the held body's Δχ²
    (:func:`sim.body_check.delta_chi2`; None when not tested).  Then a point of the profile
    below x's cost, or None; last, the curvature's covariance of x, s² (JᵀJ)⁻¹, over the
    parameters the data determine (NaN in the rows and columns of the others), unwidened (see
    :func:`_speed_sigma`), or None when no Jacobian was made."""
    stat = None
    try:
        J = jacobian(res, space.names, x, list(range(len(space.names))), space)
        r = res(space.names, x[None, :])[0]
    except BudgetExpired:
        # No batch is left in the budget for a Jacobian; σ unknown rather than invented.
        return dict.fromkeys(space.names), list(space.names), stat, None, None
    n_data = res.data.size  # the samples seen: gaps carry no information
    s2 = float(r[:n_data] @ r[:n_data]) / max(1, n_data - len(space.names))
    if test_body:
        stat = _body_chi2(res, space, x, J, r, s2)
    Js = J * space.scale[None, :]
    # A parameter that moves no residual at all (a switch time after the last sample, a slope
    # clipped by its cap) is undetermined: no σ.  The rest share (JᵀJ)⁻¹ on their columns.
    norms = np.linalg.norm(Js, axis=0)
    live = norms > 1e-9 * norms.max()
    inverse = np.linalg.pinv(Js[:, live].T @ Js[:, live], rcond=1e-15, hermitian=True)
    var = np.full(len(space.names), np.inf)
    var[live] = np.diag(inverse)
    curvature = var * s2 * space.scale**2
    var = np.maximum(curvature, _basin_spread(ends, x, cost, s2) ** 2)
    # On budget expiry the profile's points are the best reached: their σ only ever narrower.
    near = _near_ends(ends, x, cost, s2, space.scale)
    spread, better = _profile_sigma(res, space, x, cost, s2, np.sqrt(var), profiled or {}, near)
    var = np.maximum(var, spread**2)
    cov = np.full((x.size, x.size), np.nan)
    cov[np.ix_(live, live)] = inverse * s2 * np.outer(space.scale[live], space.scale[live])
    sig: dict[str, float | None] = {}
    poor: list[str] = []
    for i, name in enumerate(space.names):
        s = float(math.sqrt(var[i])) if np.isfinite(var[i]) else None
        sig[name] = s
        if s is None or s > POOR_FRACTION * max(abs(x[i]), space.scale[i]):
            poor.append(name)
    return sig, poor, stat, better, cov


def _speed_sigma(ev: Evaluator, space: Space, x: np.ndarray, cov: np.ndarray) -> float | None:
    """σ of the impact speed v at x, √(gᵀ C g) with g = ∂v/∂x by central differences (one
    batch of 2n swings, as :func:`jacobian`) and C the curvature's covariance of x
    (:func:`_uncertainties`); None when a trial swing does not reach impact, or when the speed
    moves with a parameter the data do not determine (a switch between the last sample and
    impact).  The model's clock origin t_top moves no speed; a moving hub's path starts with
    it (``hub_t0``).

    C is the curvature's alone: the widening that makes each strength's σ cover the other
    minima (:func:`_basin_spread`, :func:`_profile_sigma`) is one number per parameter, and
    scaling C's rows by it, the correlations kept, gives the late torque slopes' far basins
    σ of seconds and the speed one of metres per second; the speed those basins give differs
    by tenths of a per cent (docs/model.md, "σ")."""
    n = len(space.names)
    X = np.repeat(x[None, :], 2 * n, axis=0)
    h = FD_STEP * space.scale
    for i in range(n):
        X[2 * i, i] = min(x[i] + h[i], space.upper[i])
        X[2 * i + 1, i] = max(x[i] - h[i], space.lower[i])
    dx = np.diag(X[0::2] - X[1::2])
    names = list(space.names)
    if T_TOP in names:
        k = names.index(T_TOP)
        clock = X[:, k : k + 1]
        X = np.delete(X, k, axis=1)
        names.pop(k)
        if HUB_T0 in ev.base:
            X, names = np.hstack([X, clock]), [*names, HUB_T0]
    batch = ev.run(tuple(names), X, np.zeros(1))
    if not batch.ok.all():
        return None
    g = (batch.impact_speed[0::2] - batch.impact_speed[1::2]) / dx
    live = np.isfinite(np.diag(cov))
    if np.any(g[~live] != 0.0):
        return None
    return float(math.sqrt(max(0.0, g[live] @ cov[np.ix_(live, live)] @ g[live])))


def _body_chi2(
    res: Residuals, space: Space, x: np.ndarray, J: np.ndarray, r: np.ndarray, s2: float
) -> float | None:
    """The held body's score statistic at x (sim.body_check): its columns by central
    differences, one batch of 2 len(BODY) swings; None when the budget allows none."""
    body = Space.of(tuple(BODY), BODY)
    wide = Space(
        space.names + body.names,
        np.concatenate([space.lower, body.lower]),
        np.concatenate([space.upper, body.upper]),
        np.concatenate([space.scale, body.scale]),
    )
    xb = np.concatenate([x, [res.ev.base[n] for n in body.names]])
    idx = list(range(len(space.names), len(wide.names)))
    try:
        Jb = jacobian(res, wide.names, xb, idx, wide)
    except BudgetExpired:
        return None
    return delta_chi2(r, J, Jb, s2)


def _profile_sigma(
    res: Residuals,
    space: Space,
    x: np.ndarray,
    cost: float,
    s2: float,
    sd: np.ndarray,
    profiled: Mapping[str, tuple[float, ...]],
    near: Sequence[np.ndarray] = (),
) -> tuple[np.ndarray, np.ndarray | None]:
    """σ_i from the profile of each parameter of ``profiled`` (0 for the others), and a point
    of it whose cost is below the fit's by more than Δχ² = ``PROFILE_BETTER`` (else None).

    The curvature at x gives σ for a cost quadratic in x.  Along the directions the torque
    law's caps make flat (a higher arm cap reached later draws much the same swing: B. J.
    Hunt's arm, on its stop until late) the cost is a rugged plateau: a narrow dimple about x
    and, beyond its walls, a rise far slower than its curvature says; the truth can lie many
    curvature σ out.  The profile sees it: with x_i held at x_i + δ and every other parameter
    fitted again, Δχ²(δ) = 2 (c(δ) − c) / s², and the quadratic through that point has
    σ = |δ| / √Δχ²(δ) (a point no costlier than the fit: 2|δ|).  δ takes ± 2 ``sd`` (Δχ² = 4
    for a quadratic cost) and ± the fractions of x_i ``profiled`` gives; σ_i is the largest of
    its points'.  Each point is a held fit from x (:func:`sim.multistart.held_fits`), all of
    them in one batch an iteration; a point held at a fraction starts from each of ``near``
    too (other minima, :func:`_near_ends`) and, for the arm's cap, from the valley where it
    trades with its ramp and slope (:func:`_valley_starts`); its cost is the lowest of its
    starts."""
    out = np.zeros(x.size)
    points: list[tuple[int, float]] = []
    starts: list[tuple[int, np.ndarray]] = []  # (point, the vector it starts from)
    for name, fractions in profiled.items():
        if name not in space.names:
            continue
        i = space.names.index(name)
        steps = [(2.0 * sd[i], False)] if np.isfinite(sd[i]) else []
        steps += [(f * abs(x[i]), True) for f in fractions]
        for step, far in steps:
            for sign in (-1.0, 1.0):
                value = float(np.clip(x[i] + sign * step, space.lower[i], space.upper[i]))
                if value == x[i]:  # at its bound, that side is the bound's, not the data's
                    continue
                others = (*near, *_valley_starts(space, x, i, value)) if far else ()
                starts += [(len(points), start) for start in (x, *others)]
                points.append((i, value))
    if not points:
        return out, None
    X0 = np.array([start for _, start in starts])
    held = np.zeros_like(X0, dtype=bool)
    for k, (p, _) in enumerate(starts):
        i, value = points[p]
        X0[k, i] = value
        held[k, i] = True
    X, costs, _ = held_fits(
        lambda X: res(space.names, X),
        X0,
        space.lower,
        space.upper,
        space.scale,
        held,
        PROFILE_ITERATIONS,
    )
    lowest = int(np.argmin(costs))
    better = X[lowest] if 2.0 * (costs[lowest] - cost) / s2 < -PROFILE_BETTER else None
    point_cost = np.full(len(points), np.inf)
    np.minimum.at(point_cost, [p for p, _ in starts], costs)
    for k, (i, value) in enumerate(points):
        if not np.isfinite(point_cost[k]):
            continue  # the budget ran out before this point was simulated
        dchi2 = 2.0 * (point_cost[k] - cost) / s2
        delta = abs(value - x[i])
        out[i] = max(out[i], delta / math.sqrt(dchi2) if dchi2 > 0.25 else 2.0 * delta)
    return out, better


def _valley_starts(space: Space, x: np.ndarray, i: int, value: float) -> list[np.ndarray]:
    """Starts for the arm's cap held at ``value`` (parameter ``i``; none for another) along the
    valley where cap, ramp and late slope trade (:mod:`sim.arm_torque`): x with its late slope
    moved to the top (t_a = 0), and x with the ramp, slope and t_a that draw its torque history
    under the held cap.  From x alone a held fit stops at the valley's wall: on B. J. Hunt's
    builds the truth's cap, held, refits to Δχ² 0.5-7 from these and to 21-300 from x."""
    if space.names[i] != "tau_amx" or not all(n in space.names for n in ARM_LAW):
        return []
    k = [space.names.index(n) for n in ARM_LAW]
    top = x.copy()
    top[k[3]] = 0.0
    matched = x.copy()
    matched[k[1:]] = same_history(
        value, x[k], space.lower[k[1:]], space.upper[k[1:]], space.scale[k[1:]]
    )
    return [top, matched] if x[k[3]] > 0.0 else [matched]


def _near_ends(
    ends: Sequence[tuple[float, np.ndarray]],
    x: np.ndarray,
    cost: float,
    s2: float,
    scale: np.ndarray,
) -> list[np.ndarray]:
    """Up to PROFILE_ENDS other minima of the search within Δχ² = BASIN_CHI2 of x's cost,
    the farthest from x first (in units of each parameter's typical size); none that is x."""
    near = [
        (float(np.max(np.abs(point - x) / scale)), point)
        for c, point in ends
        if c <= cost + 0.5 * BASIN_CHI2 * s2
    ]
    near = [(d, point) for d, point in near if d > 1e-3]
    near.sort(key=lambda e: -e[0])
    return [point for _, point in near[:PROFILE_ENDS]]


def _basin_spread(
    ends: Sequence[tuple[float, np.ndarray]], x: np.ndarray, cost: float, s2: float
) -> np.ndarray:
    """Half the largest distance, per parameter, from x to another minimum of the search whose
    cost is within Δχ² = ``BASIN_CHI2`` of x's (Δ½Σr² ≤ ½ BASIN_CHI2 s²).

    The curvature at x sees only x's own basin.  Where a torque law's caps and switches let two
    different laws draw the same swing (B. J. Hunt's arm: a cap with a falling slope after it,
    or a lower cap reached sooner), the data hold both, and a 2σ interval that leaves the other
    out is not 2σ: its half-width must reach it."""
    spread = np.zeros(x.size)
    for c, point in ends:
        if c <= cost + 0.5 * BASIN_CHI2 * s2:
            spread = np.maximum(spread, 0.5 * np.abs(point - x))
    return spread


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
    if HUB_T0 in params:
        params[HUB_T0] = t_top
    swing = simulate(m, params, sample=HISTORY_SAMPLE)
    at_rec = simulate_batch(m, params, 1, t_samples=np.asarray(rec.t) - t_top, t_post=T_POST)
    ev.n_simulations += swing.n_simulations + at_rec.n_simulations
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

    def head_speed_at(t: float) -> float:
        one = simulate_batch(m, params, 1, t_samples=np.array([t]), t_post=T_POST)
        ev.n_simulations += one.n_simulations
        return float(one.history(0)["head_speed"][0])

    measured = compare(rec, swing.impact_speed, swing.impact_time, t_top, head_speed_at)
    noise = 1e3 * marker_noise(rec)
    noise_mm = noise if math.isfinite(noise) else None
    warning = assess(rms, noise_mm, rec.t, {k: v for k, v in residuals.items() if k != "t"})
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
        noise_mm=noise_mm,
        rms_ratio=None if noise_mm is None else rms / noise_mm,
        warning=warning,
        measured=measured,
    )
