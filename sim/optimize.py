"""Near-optimal swings (sections 2(b) and 3(b)): maximise the club-head speed at impact over
the control parameters, the golfer's strengths (torque maxima) and geometry held.

- ``free="paper"``: the paper's choice — τ_a1 and t_w (section 3(b); for the arm-club 2(b)
  problem τa0 is held at the paper's optimum 0, which a free τa0 trades against τa1 along the
  flat optimum without gaining 0.05 %);
- ``free="timing"`` (beyond the paper): the whole timing set τ_s2, t_s, τ_a2, t_a, τ_a1, t_w
  (arm-club: τa0, τa1, τa2, t_w), every torque still held within ±its maximum.

Constraint (shoulder-arm-club): "the same constraint on the finish value of the shoulder angle
as used in the matching problem" — the matched swing is the golfer's given (fitted) swing, so
the search holds the shoulder angle at impact to that swing's: θ_s(impact) = θ_s(impact) of the
baseline, as an exact penalty.  Without it the search finds late swings with the shoulders far
past square (NOTES.md); with only an upper bound, the timing set learns to drive the shoulders
backwards (τ_s2 < 0) and whip the arms off them.

Method: a (τ_a1, t_w) grid in one ``simulate_batch`` call, a batched compass search (all 2n
neighbours per batch) from its best cells; for the timing set then differential evolution whose
whole population is one batch per generation (``vectorized=True``), seeded with the best so
far, and the compass again.  Rates are searched in log τ_a1, the optimum being flat along it (NOTES.md).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from scipy.optimize import differential_evolution

from sim.models import ParameterError, get_model
from sim.progress import CancelCheck, ProgressCallback, Tracker
from sim.simulate import history_to_json, simulate
from sim.trials import BudgetExpired, Evaluator, monotone

FREE: dict[str, dict[str, tuple[str, ...]]] = {
    "paper": {
        "shoulder-arm-club": ("tau_a1", "t_w"),
        "arm-club": ("tau_a1", "t_w"),
        "arm-club-flex": ("tau_a1", "t_w"),
    },
    "timing": {
        "shoulder-arm-club": ("tau_s2", "t_s", "tau_a2", "t_a", "tau_a1", "t_w"),
        "arm-club": ("tau_a0", "tau_a1", "tau_a2", "t_w"),
        "arm-club-flex": ("tau_a0", "tau_a1", "tau_a2", "t_w"),
    },
}
#: Search bounds (SI).  τa0 is bounded by the arm's own maximum (filled in per swing); switch
#: times lie within a downswing; slopes are those a muscle can change its torque at.
BOUNDS: dict[str, tuple[float, float]] = {
    "tau_a0": (0.0, math.nan),
    "tau_a1": (200.0, 1.0e5),
    "tau_a2": (-3000.0, 3000.0),
    "t_w": (0.0, 0.35),
    "tau_s2": (-3000.0, 3000.0),
    "t_s": (0.0, 0.35),
    "t_a": (0.0, 0.35),
}
#: Searched on a log scale: rates spanning decades.
LOG = {"tau_a1"}
#: Cost per radian the shoulders end off their held angle, m/s: 0.01 rad costs 1 m/s, whereas
#: the speed changes ~1 m/s per radian along the constraint, so the optimum keeps it exactly.
SHOULDER_PENALTY = 100.0
#: Cost of a trial that never reaches the ball.
NO_IMPACT = 1.0e3
#: The (log τ_a1, t_w) grid of the first stage and how many of its best cells are polished.
GRID = (24, 36)
GRID_STARTS = 3
#: Along the shoulder constraint: refinement rounds, each a (τ_a1 bracket) × (t_w ± a cell) grid.
ZOOM_ROUNDS = 3
ZOOM = (8, 9)
POPSIZE = 10
MAX_GENERATIONS = 40
POLISH_ITERATIONS = 40
#: Compass steps start at a grid cell's size and end at this fraction of each variable's range.
COMPASS_STEP = 0.03
POLISH_TOL = 1.0e-4
HISTORY_SAMPLE = 0.005


@dataclass
class OptimizeResult:
    """A near-optimal swing and the golfer's own (baseline) swing.  Speeds m/s."""

    model: str
    free: tuple[str, ...]
    parameters: dict[str, float]
    baseline_speed: float
    impact_speed: float
    gain_percent: float
    shoulder_bound: float | None
    shoulder_impact: float | None
    history: dict[str, list]
    baseline_history: dict[str, list]
    impact_time: float
    n_simulations: int
    wall_time_s: float
    stopped_early: bool = False

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (docs/sim-api.md)."""
        out = {
            "model": self.model,
            "free": list(self.free),
            "parameters": self.parameters,
            "baseline_speed": self.baseline_speed,
            "impact_speed": self.impact_speed,
            "gain_percent": self.gain_percent,
            "history": self.history,
            "baseline_history": self.baseline_history,
            "impact_time": self.impact_time,
            "n_simulations": self.n_simulations,
            "wall_time_s": self.wall_time_s,
            "stopped_early": self.stopped_early,
        }
        if self.shoulder_bound is not None:
            out["shoulder_constraint"] = {
                "bound": self.shoulder_bound,
                "impact_angle": self.shoulder_impact,
            }
        return out


class SpeedCost:
    """c(x) = −v_impact + P |θ_s(impact) − θ_s*| for a batch of trial vectors u (the search
    coordinates: log10 for the rates)."""

    def __init__(self, ev: Evaluator, free: tuple[str, ...], bound: float | None) -> None:
        self.ev = ev
        self.free = free
        self.bound = bound
        self.log = np.array([n in LOG for n in free])
        self.best_u: np.ndarray | None = None
        self.best_cost = math.inf

    def params(self, U: np.ndarray) -> np.ndarray:
        X = np.array(U, dtype=float)
        X[:, self.log] = 10.0 ** X[:, self.log]
        return X

    def evaluate(self, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Impact speed (NaN: no impact) and shoulder angle at impact of each trial."""
        batch = self.ev.run(self.free, self.params(np.atleast_2d(U)))
        v = np.where(batch.ok, batch.impact_speed, np.nan)
        return v, batch.impact_angles()[:, 0]

    def __call__(self, U: np.ndarray) -> np.ndarray:
        U = np.atleast_2d(U)
        v, theta = self.evaluate(U)
        cost = -v
        if self.bound is not None:
            cost = cost + SHOULDER_PENALTY * np.abs(theta - self.bound)
        cost = np.where(np.isfinite(cost), cost, NO_IMPACT)
        i = int(np.argmin(cost))
        if cost[i] < self.best_cost:
            self.best_cost, self.best_u = float(cost[i]), U[i].copy()
        return cost


def optimize(
    model: str,
    params: Mapping[str, float],
    free: Literal["paper", "timing"] = "paper",
    progress: ProgressCallback | None = None,
    cancel: CancelCheck | None = None,
    time_budget: float | None = None,
    seed: int = 0,
    shoulder_bound: float | None = None,
) -> OptimizeResult:
    """Maximise the impact speed of ``model`` over the ``free`` control set, the rest of
    ``params`` held (docs/sim-api.md).  ``shoulder_bound``: the shoulder angle at impact to hold
    (rad; default the given swing's own).  On budget expiry the best so far, ``stopped_early``."""
    t0 = time.monotonic()
    m = get_model(model)
    if free not in FREE:
        raise ParameterError(f"unknown free set {free!r} (known: {', '.join(FREE)})")
    if m.name not in FREE[free]:
        raise ParameterError(f"model {m.name!r} has no near-optimal search")
    names = FREE[free][m.name]
    table = m.table(params, 1)
    held = {k: float(v[0]) for k, v in table.items() if k not in m.limits or k in params}
    tracker = Tracker(monotone(progress), cancel, time_budget)
    baseline = simulate(m, held, sample=HISTORY_SAMPLE)
    if not baseline.reached_ball:
        raise ParameterError("the given swing never reaches the ball: nothing to improve on")
    bound = None
    if "shoulders" in m.bodies:
        bound = (
            baseline.impact_angles["theta_shoulders"] if shoulder_bound is None else shoulder_bound
        )
    ev = Evaluator(m, held, tracker)
    cost = SpeedCost(ev, names, bound)
    lo, hi = _bounds(names, held)
    u0 = np.clip(
        np.array([math.log10(held[n]) if n in LOG and held[n] > 0 else held[n] for n in names]),
        lo,
        hi,
    )
    stopped = False
    try:
        cost(u0[None, :])
        # The paper's pair (τ_a1, t_w) first: a grid in one batch, then the compass from its
        # best few cells — the speed has separate maxima in t_w (one per wrist-release pattern),
        # which a small population can miss.
        pair = [names.index("tau_a1"), names.index("t_w")]
        ev.fraction, ev.message = 0.0, "scanning tau_a1 and t_w"
        if bound is None:
            _grid_and_compass(cost, u0, lo, hi, pair, tracker)
        else:
            _along_constraint(cost, u0, lo, hi, pair, tracker)
        tracker.report(0.5, "tau_a1 and t_w done", cost.best_cost)
        if len(names) > 2:
            generation = [0]

            def on_generation(intermediate_result: Any) -> None:
                generation[0] += 1
                tracker.report(
                    0.5 + 0.4 * generation[0] / MAX_GENERATIONS, "evolving", cost.best_cost
                )

            ev.fraction, ev.message = 0.5, "evolving the timing set"
            differential_evolution(
                lambda V: cost(V.T),
                list(zip(lo, hi)),
                popsize=POPSIZE,
                maxiter=MAX_GENERATIONS,
                tol=1e-6,
                seed=seed,
                polish=False,
                vectorized=True,
                updating="deferred",
                init="sobol",
                x0=cost.best_u,
                callback=on_generation,
            )
            ev.fraction, ev.message = 0.9, "polishing"
            _compass(cost, cost.best_u, lo, hi, tracker)
    except BudgetExpired:
        stopped = True
    # A budget spent before the first batch leaves the given swing as the best known.
    best_u = u0 if cost.best_u is None else cost.best_u
    best = dict(held)
    best.update(zip(names, (float(v) for v in cost.params(best_u[None, :])[0])))
    swing = simulate(m, best, sample=HISTORY_SAMPLE)
    ev.n_simulations += 4  # the two sampled swings, each simulated twice
    tracker.report(1.0, "search done", cost.best_cost)
    return OptimizeResult(
        model=m.name,
        free=names,
        parameters=best,
        baseline_speed=baseline.impact_speed,
        impact_speed=swing.impact_speed,
        gain_percent=100.0 * (swing.impact_speed / baseline.impact_speed - 1.0),
        shoulder_bound=bound,
        shoulder_impact=swing.impact_angles.get("theta_shoulders") if bound is not None else None,
        history=history_to_json(swing.history),
        baseline_history=history_to_json(baseline.history),
        impact_time=swing.impact_time,
        n_simulations=ev.n_simulations,
        wall_time_s=time.monotonic() - t0,
        stopped_early=stopped,
    )


def _bounds(names: tuple[str, ...], held: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = [], []
    for n in names:
        a, b = BOUNDS[n]
        if n == "tau_a0":
            b = held["tau_amx"]
        if n in LOG:
            a, b = math.log10(a), math.log10(b)
        lo.append(a)
        hi.append(b)
    return np.array(lo), np.array(hi)


def _grid_and_compass(
    cost: SpeedCost,
    u0: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    pair: list[int],
    tracker: Tracker,
) -> None:
    """Unconstrained pair: a grid in one batch, then the compass from its best few cells."""
    a, w = _pair_grid(u0, lo, hi, pair, GRID)
    scan = cost(a)
    for j in np.argsort(scan)[:GRID_STARTS]:
        _compass(cost, a[j], lo, hi, tracker, axes=pair)


def _pair_grid(
    u0: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    pair: list[int],
    shape: tuple[int, int],
    spans: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """Trials (rows) on the grid of the pair of axes; ``spans`` their values (default: bounds)."""
    if spans is None:
        spans = tuple(np.linspace(lo[i], hi[i], n) for i, n in zip(pair, shape))
    g1, g2 = np.meshgrid(*spans, indexing="ij")
    U = np.repeat(u0[None, :], g1.size, axis=0)
    U[:, pair[0]], U[:, pair[1]] = g1.ravel(), g2.ravel()
    return U, spans


def _along_constraint(
    cost: SpeedCost,
    u0: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    pair: list[int],
    tracker: Tracker,
) -> None:
    """Maximise v(τ_a1, t_w) on the curve θ_s(impact) = θ_s*.

    The exact penalty makes the feasible set a sharp ridge that axis moves cannot follow, so the
    curve is followed instead: on a (log τ_a1) × t_w grid (one batch) each t_w column's crossings
    of θ_s* are bracketed and the speed interpolated there; the best column's bracket and its
    neighbours' t_w are then gridded again, finer, ``ZOOM_ROUNDS`` times.
    """
    i_a, i_w = pair
    spans = (np.linspace(lo[i_a], hi[i_a], GRID[0]), np.linspace(lo[i_w], hi[i_w], GRID[1]))
    for r in range(ZOOM_ROUNDS + 1):
        U, spans = _pair_grid(u0, lo, hi, pair, GRID, spans)
        v, theta = cost.evaluate(U)
        shape = (len(spans[0]), len(spans[1]))
        g = (theta - cost.bound).reshape(shape)
        v = v.reshape(shape)
        best = None
        for k in range(shape[1]):
            for j in range(shape[0] - 1):
                g0, g1 = g[j, k], g[j + 1, k]
                if (
                    not (
                        np.isfinite(g0)
                        and np.isfinite(g1)
                        and np.isfinite(v[j, k])
                        and np.isfinite(v[j + 1, k])
                    )
                    or g0 * g1 > 0.0
                ):
                    continue
                f = g0 / (g0 - g1) if g0 != g1 else 0.0
                vk = v[j, k] + f * (v[j + 1, k] - v[j, k])
                if best is None or vk > best[0]:
                    best = (vk, j, k, f)
        if best is None:
            return
        _, j, k, f = best
        ua = spans[0][j] + f * (spans[0][j + 1] - spans[0][j])
        point = u0.copy()
        point[i_a], point[i_w] = ua, spans[1][k]
        cost(point[None, :])
        tracker.report(
            0.1 + 0.4 * (r + 1) / (ZOOM_ROUNDS + 1),
            "following the shoulder constraint",
            cost.best_cost,
        )
        dw = spans[1][1] - spans[1][0]
        spans = (
            np.linspace(spans[0][j], spans[0][j + 1], ZOOM[0]),
            np.clip(np.linspace(spans[1][k] - dw, spans[1][k] + dw, ZOOM[1]), lo[i_w], hi[i_w]),
        )


def _compass(
    cost: SpeedCost,
    u: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    tracker: Tracker,
    axes: list[int] | None = None,
) -> None:
    """Compass search from u along ``axes`` (all by default): every ± neighbour in one batch;
    move to the best one, or halve the steps when none improves (the cost has kinks, so no
    gradients)."""
    axes = list(range(len(u))) if axes is None else axes
    step = COMPASS_STEP * (hi - lo)
    best = float(cost(u[None, :])[0])
    for _ in range(POLISH_ITERATIONS):
        if (step[axes] < POLISH_TOL * (hi - lo)[axes]).all():
            break
        U = np.repeat(u[None, :], 2 * len(axes), axis=0)
        for k, i in enumerate(axes):
            U[2 * k, i] += step[i]
            U[2 * k + 1, i] -= step[i]
        U = np.clip(U, lo, hi)
        c = cost(U)
        j = int(np.argmin(c))
        if c[j] < best:
            best, u = float(c[j]), U[j]
        else:
            step = 0.5 * step
        tracker.report(cost.ev.fraction, "polishing", cost.best_cost)
