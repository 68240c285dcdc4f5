"""Batch integration of chain swings with impact and release events.

Contract of :func:`integrate_batch` (one solver, fixed-step classical Runge–Kutta):

- every row of ``rows`` (layout of :mod:`sim.chain`) is a swing starting at rest at t = 0;
- the step is ``h`` (s); the state between steps comes from the quintic Hermite interpolant
  built from θ, ω = θ̇ and α = θ̈ at both ends of the step (α at the step's end is the first
  stage of the next step, so the interpolant costs no extra evaluations);
- impact is the first forward crossing of the ball line (face centre y rising through
  ``y_ball``), located by bracketed secant iteration on the interpolant; the impact speed is
  the face-centre speed there;
- release is the first time the release joint (the wrist) leaves its stop after loading it,
  located the same way on the joint's penetration;
- the maximum club-head speed before impact is refined by a parabola through the three
  step-end speeds around the largest;
- integration goes on past impact until ``t_post`` after it and until the last requested
  sample time, so every sample of a recording has a model state; it stops at ``t_max``
  (row global) or when the state stops being finite.

Rows run in parallel over the machine's cores (numba ``prange``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from sim.chain import (
    C_SIZE, G_JREL, G_NB, G_Q0, G_TMAX, G_YBALL, J_BASE, J_QLIM, JOINT, MAX_BODIES, WORK,
    accelerations, constants, face_point, face_velocity,
)

# Summary columns.
S_STATUS, S_T_IMPACT, S_V_IMPACT, S_V_MAX, S_T_VMAX, S_T_RELEASE, S_T_END, S_STEPS = range(8)
SUMMARY = 8
STATUS_OK, STATUS_NO_IMPACT, STATUS_DIVERGED = 0, 1, 2


@njit(cache=True)
def _hermite(h: float, s: float, y0: float, d0: float, a0: float, y1: float, d1: float,
             a1: float) -> tuple[float, float]:
    """Quintic Hermite value and derivative at fraction s of a step of length h."""
    s2 = s * s
    s3 = s2 * s
    s4 = s3 * s
    s5 = s4 * s
    h00 = 1 - 10 * s3 + 15 * s4 - 6 * s5
    h10 = s - 6 * s3 + 8 * s4 - 3 * s5
    h20 = 0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5
    h01 = 10 * s3 - 15 * s4 + 6 * s5
    h11 = -4 * s3 + 7 * s4 - 3 * s5
    h21 = 0.5 * s3 - s4 + 0.5 * s5
    v = h00 * y0 + h * h10 * d0 + h * h * h20 * a0 + h01 * y1 + h * h11 * d1 + h * h * h21 * a1
    g00 = -30 * s2 + 60 * s3 - 30 * s4
    g10 = 1 - 18 * s2 + 32 * s3 - 15 * s4
    g20 = s - 4.5 * s2 + 6 * s3 - 2.5 * s4
    g01 = 30 * s2 - 60 * s3 + 30 * s4
    g11 = -12 * s2 + 28 * s3 - 15 * s4
    g21 = 1.5 * s2 - 4 * s3 + 2.5 * s4
    dv = (g00 * y0 + g01 * y1) / h + g10 * d0 + h * g20 * a0 + g11 * d1 + h * g21 * a1
    return v, dv


@njit(cache=True)
def _interpolate(nb: int, h: float, s: float, th0: np.ndarray, om0: np.ndarray,
                 al0: np.ndarray, th1: np.ndarray, om1: np.ndarray, al1: np.ndarray,
                 th: np.ndarray, om: np.ndarray) -> None:
    for k in range(nb):
        th[k], om[k] = _hermite(h, s, th0[k], om0[k], al0[k], th1[k], om1[k], al1[k])


@njit(cache=True)
def _face_y(row, nb, h, s, th0, om0, al0, th1, om1, al1, th, om) -> float:
    _interpolate(nb, h, s, th0, om0, al0, th1, om1, al1, th, om)
    return face_point(row, th)[0] - row[G_YBALL]


@njit(cache=True)
def _penetration(row, j, nb, h, s, th0, om0, al0, th1, om1, al1, th, om) -> float:
    _interpolate(nb, h, s, th0, om0, al0, th1, om1, al1, th, om)
    q = th[j] - (th[j - 1] if j > 0 else 0.0)
    return row[J_BASE + JOINT * j + J_QLIM] - q


@njit(cache=True)
def _root(kind, row, j, nb, h, g0, g1, th0, om0, al0, th1, om1, al1, th, om) -> float:
    """Fraction s in [0, 1] of the step where the event function crosses zero (Illinois)."""
    a, b = 0.0, 1.0
    fa, fb = g0, g1
    side = 0
    s = 1.0
    for _ in range(60):
        s = (a * fb - b * fa) / (fb - fa)
        if kind == 0:
            f = _face_y(row, nb, h, s, th0, om0, al0, th1, om1, al1, th, om)
        else:
            f = _penetration(row, j, nb, h, s, th0, om0, al0, th1, om1, al1, th, om)
        if abs(f) < 1e-13 or (b - a) < 1e-14:
            break
        if (f > 0) == (fb > 0):
            b, fb = s, f
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = s, f
            if side == 1:
                fb *= 0.5
            side = 1
    return s


@njit(cache=True)
def _step(row, c, t, h, th, om, al, k_th, k_om, y_th, y_om, work, out_th, out_om, out_al):
    """One classical RK4 step from (θ, ω) with α = f(t) known; returns the new state and α."""
    nb = int(row[G_NB])
    # Stage 1 is α, θ̇ = ω.
    for k in range(nb):
        y_th[k] = th[k] + 0.5 * h * om[k]
        y_om[k] = om[k] + 0.5 * h * al[k]
        out_th[k] = om[k]
        out_om[k] = al[k]
    accelerations(row, c, t + 0.5 * h, y_th, y_om, work, k_om)
    for k in range(nb):
        k_th[k] = y_om[k]
        out_th[k] += 2.0 * k_th[k]
        out_om[k] += 2.0 * k_om[k]
        y_th[k] = th[k] + 0.5 * h * k_th[k]
        y_om[k] = om[k] + 0.5 * h * k_om[k]
    accelerations(row, c, t + 0.5 * h, y_th, y_om, work, k_om)
    for k in range(nb):
        k_th[k] = y_om[k]
        out_th[k] += 2.0 * k_th[k]
        out_om[k] += 2.0 * k_om[k]
        y_th[k] = th[k] + h * k_th[k]
        y_om[k] = om[k] + h * k_om[k]
    accelerations(row, c, t + h, y_th, y_om, work, k_om)
    for k in range(nb):
        out_th[k] = th[k] + h / 6.0 * (out_th[k] + y_om[k])
        out_om[k] = om[k] + h / 6.0 * (out_om[k] + k_om[k])
    accelerations(row, c, t + h, out_th, out_om, work, out_al)


@njit(cache=True)
def _speed(row, th, om) -> float:
    vy, vz = face_velocity(row, th, om)
    return math.sqrt(vy * vy + vz * vz)


@njit(cache=True)
def _swing(row, h, t_samples, t_post, summary, impact_state, samples):
    nb = int(row[G_NB])
    jrel = int(row[G_JREL])
    t_max = row[G_TMAX]
    c = np.zeros(C_SIZE)
    constants(row, c)
    work = np.empty(WORK)
    th0 = np.empty(MAX_BODIES)
    om0 = np.zeros(MAX_BODIES)
    al0 = np.empty(MAX_BODIES)
    th1 = np.empty(MAX_BODIES)
    om1 = np.empty(MAX_BODIES)
    al1 = np.empty(MAX_BODIES)
    th = np.empty(MAX_BODIES)
    om = np.empty(MAX_BODIES)
    k_th = np.empty(MAX_BODIES)
    k_om = np.empty(MAX_BODIES)
    y_th = np.empty(MAX_BODIES)
    y_om = np.empty(MAX_BODIES)
    acc = 0.0
    for k in range(nb):
        acc += row[G_Q0 + k]
        th0[k] = acc
    accelerations(row, c, 0.0, th0, om0, work, al0)

    n_samples = t_samples.shape[0]
    t_last_sample = t_samples[n_samples - 1] if n_samples > 0 else 0.0
    next_sample = 0
    while next_sample < n_samples and t_samples[next_sample] <= 0.0:
        for k in range(nb):
            samples[next_sample, k] = th0[k]
            samples[next_sample, nb + k] = om0[k]
        next_sample += 1

    summary[S_STATUS] = STATUS_NO_IMPACT
    summary[S_T_IMPACT] = np.nan
    summary[S_V_IMPACT] = np.nan
    summary[S_T_RELEASE] = np.nan
    t_impact = np.inf
    y_prev = face_point(row, th0)[0] - row[G_YBALL]
    pen_prev = 0.0
    loaded = False
    released = False
    v_prev = 0.0
    best_v = 0.0
    best_t = 0.0
    v_before = -1.0
    v_after = -1.0
    t = 0.0
    steps = 0
    while t < t_max - 1e-12 and (t < t_impact + t_post or t < t_last_sample):
        _step(row, c, t, h, th0, om0, al0, k_th, k_om, y_th, y_om, work, th1, om1, al1)
        steps += 1
        t1 = t + h
        finite = True
        for k in range(nb):
            if not (math.isfinite(th1[k]) and math.isfinite(om1[k]) and abs(om1[k]) < 1e4):
                finite = False
        if not finite:
            summary[S_STATUS] = STATUS_DIVERGED
            break
        if not released and jrel > 0:
            q = th1[jrel] - th1[jrel - 1]
            pen = row[J_BASE + JOINT * jrel + J_QLIM] - q
            if pen > 0.0:
                loaded = True
            elif loaded:
                s = _root(1, row, jrel, nb, h, pen_prev, pen, th0, om0, al0, th1, om1, al1, th, om)
                summary[S_T_RELEASE] = t + s * h
                released = True
            pen_prev = pen
        y1 = face_point(row, th1)[0] - row[G_YBALL]
        if t_impact == np.inf:
            v1 = _speed(row, th1, om1)
            if y_prev < 0.0 and y1 >= 0.0:
                s = _root(0, row, 0, nb, h, y_prev, y1, th0, om0, al0, th1, om1, al1, th, om)
                t_impact = t + s * h
                summary[S_STATUS] = STATUS_OK
                summary[S_T_IMPACT] = t_impact
                summary[S_V_IMPACT] = _speed(row, th, om)
                for k in range(nb):
                    impact_state[k] = th[k]
                    impact_state[nb + k] = om[k]
                if summary[S_V_IMPACT] >= best_v:
                    best_v = summary[S_V_IMPACT]
                    best_t = t_impact
            elif v1 > best_v:
                best_v = v1
                best_t = t1
                v_before = v_prev
                v_after = -1.0
            elif v_after < 0.0:
                v_after = v1
            v_prev = v1
        y_prev = y1
        while next_sample < n_samples and t_samples[next_sample] <= t1 + 1e-12:
            s = (t_samples[next_sample] - t) / h
            _interpolate(nb, h, s, th0, om0, al0, th1, om1, al1, th, om)
            for k in range(nb):
                samples[next_sample, k] = th[k]
                samples[next_sample, nb + k] = om[k]
            next_sample += 1
        for k in range(nb):
            th0[k] = th1[k]
            om0[k] = om1[k]
            al0[k] = al1[k]
        t = t1
    summary[S_T_END] = t
    summary[S_STEPS] = steps
    summary[S_V_MAX] = best_v
    summary[S_T_VMAX] = best_t
    if best_t < t_impact and v_before >= 0.0 and v_after >= 0.0:
        # The step-end maximum is within a step of the true one; the parabola through it and
        # its neighbours puts the peak within O(h³).
        curv = v_before - 2.0 * best_v + v_after
        if curv < 0.0:
            summary[S_T_VMAX] = best_t + 0.5 * h * (v_before - v_after) / curv
            summary[S_V_MAX] = best_v - (v_before - v_after) ** 2 / (8.0 * curv)
    if not released and not loaded:
        summary[S_T_RELEASE] = 0.0


@njit(parallel=True, cache=True)
def _batch(rows, h, t_samples, t_post, summary, impact_state, samples):
    for i in prange(rows.shape[0]):
        _swing(rows[i], h, t_samples, t_post, summary[i], impact_state[i], samples[i])


def integrate_batch(
    rows: np.ndarray,
    h: float = 0.002,
    t_samples: np.ndarray | None = None,
    t_post: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate every row; returns ``(summary, impact_state, samples)``.

    ``summary`` (N, 8): status, impact time (s), impact speed (m/s), maximum speed before impact
    (m/s) and its time (s), release time (s), end time (s), steps.  ``impact_state`` (N, 8): θ
    then ω (rad, rad/s) of the bodies at impact.  ``samples`` (N, S, 8): θ then ω at each of the
    ``t_samples`` (NaN where a swing stopped before that time).
    """
    rows = np.ascontiguousarray(rows, dtype=np.float64)
    ts = np.zeros(0) if t_samples is None else np.ascontiguousarray(t_samples, dtype=np.float64)
    n = rows.shape[0]
    summary = np.full((n, SUMMARY), np.nan)
    impact_state = np.full((n, 2 * MAX_BODIES), np.nan)
    samples = np.full((n, ts.shape[0], 2 * MAX_BODIES), np.nan)
    _batch(rows, float(h), ts, float(t_post), summary, impact_state, samples)
    return summary, impact_state, samples
