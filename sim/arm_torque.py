"""Section 3's arm torque (shoulder-arm-club) read as a history over the downswing, and the
laws that draw much the same history: where the fit's probe and its profile look for the
torque law's other branches (docs/model.md, "σ").

τ_a(t) = clip(clip(τ_a1 t, ±τ_amx) + τ_a2 (t − t_a)⁺, ±τ_amx): a ramp at τ_a1 up to the cap
τ_amx, a signed slope τ_a2 after t_a (the law of :func:`sim.chain.driving_torque` with no
constant or quadratic term and no switch).  While the arms sit on their stop the torque they
are given moves nothing, so a cap, its ramp and its slope can trade along a valley of the cost:
a higher cap with a falling slope from the top draws much the same swing as a lower cap with no
slope (B. J. Hunt's arm).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import least_squares

#: The law's parameters, in the order of the functions' arguments.
PARAMETERS = ("tau_amx", "tau_a1", "tau_a2", "t_a")
#: The history is read over the first HORIZON s (about a downswing), on a grid of STEP s.
HORIZON = 0.3
STEP = 5.0e-4
#: Starts of the late slope's time t_a (s) for :func:`same_history`, beside the law's own.
T_A_STARTS = (0.0, 0.1)


def arm_torque(
    t: np.ndarray, tau_amx: float, tau_a1: float, tau_a2: float, t_a: float
) -> np.ndarray:
    """τ_a(t) (N m) at the times ``t`` (s)."""
    ramp = np.clip(tau_a1 * t, -tau_amx, tau_amx)
    out: np.ndarray = np.clip(ramp + tau_a2 * np.maximum(t - t_a, 0.0), -tau_amx, tau_amx)
    return out


def build_up(
    tau_amx: float, tau_a1: float, tau_a2: float, t_a: float, horizon: float = HORIZON
) -> tuple[float, float] | None:
    """The torque's first peak over (0, ``horizon``] and when it is reached, (τ_peak N m,
    t_peak s), or None when it never rises.  The law is piecewise linear, so the peak lies at
    one of its kinks (t_a, where the ramp meets the cap, where ramp and slope together meet
    it) or at the horizon."""
    kinks = [t_a, horizon]
    if tau_a1 > 0.0:
        kinks.append(tau_amx / tau_a1)
    if tau_a1 + tau_a2 > 0.0:
        kinks.append((tau_amx + tau_a2 * t_a) / (tau_a1 + tau_a2))
    t = np.array(sorted(k for k in kinks if 0.0 < k <= horizon))
    tau = arm_torque(t, tau_amx, tau_a1, tau_a2, t_a)
    peak = float(tau.max())
    if peak <= 0.0:
        return None
    return peak, float(t[np.argmax(tau >= peak * (1.0 - 1e-9))])


def same_history(
    tau_amx: float,
    law: ArrayLike,
    lower: ArrayLike,
    upper: ArrayLike,
    scale: ArrayLike,
) -> tuple[float, float, float]:
    """(τ_a1, τ_a2, t_a) whose torque under the cap ``tau_amx`` follows ``law``'s
    (τ_amx, τ_a1, τ_a2, t_a) history most closely over the first ``HORIZON`` s (least squares
    on the grid, within ``lower``/``upper``), from the law's own values and from each of
    ``T_A_STARTS``: a start on the profile of a held cap that draws much the same swing."""
    t = np.arange(0.0, HORIZON + STEP / 2, STEP)
    law = np.asarray(law, dtype=float)
    target = arm_torque(t, *law)

    def misfit(q: np.ndarray) -> np.ndarray:
        out: np.ndarray = arm_torque(t, tau_amx, q[0], q[1], q[2]) - target
        return out

    def slopes(q: np.ndarray) -> np.ndarray:
        """∂τ_a/∂(τ_a1, τ_a2, t_a) on the grid: zero where a clip holds the torque."""
        ramp = q[0] * t
        after = np.maximum(t - q[2], 0.0)
        free = np.abs(np.clip(ramp, -tau_amx, tau_amx) + q[1] * after) < tau_amx
        return np.column_stack(
            [t * (free & (np.abs(ramp) < tau_amx)), after * free, -q[1] * (free & (t > q[2]))]
        )

    lo, hi = np.asarray(lower), np.asarray(upper)
    ramp = law[1] * tau_amx / law[0]  # the law's ramp to the new cap in the same time
    best, best_cost = np.array(law[1:]), np.inf
    for t_a in (law[3], *T_A_STARTS):
        q0 = np.clip([ramp, law[2], t_a], lo, hi)
        sol = least_squares(misfit, q0, jac=slopes, bounds=(lo, hi), x_scale=np.asarray(scale))
        if sol.cost < best_cost:
            best, best_cost = sol.x, sol.cost
    return float(best[0]), float(best[1]), float(best[2])
