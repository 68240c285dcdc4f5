"""Planar open chain of rigid bodies hinged about the fixed hub n0, in the inclined swing plane.

The chain is the paper's multibody description: body 0 turns about n0, body k about a joint on
body k-1.  Each body has mass ``m``, principal inertia ``I`` about its mass centre, the mass
centre at ``c`` and the next joint at ``L`` (body-frame (y, z) offsets from the body's own joint,
metres).  A direction at angle θ is ``(sin θ, -cos θ)``: θ = 0 hangs straight down the plane
and θ grows in the downswing sense.

Equations of motion, derived by hand in absolute angles θ_k (Kane's method, checked by the
energy balance in the tests).  With p_ik = R(θ_k) a_ik, a_ik = L_k for k < i and c_i for k = i,

    Σ_l M_kl θ̈_l = Q_k + Σ_l ω_l² H_kl,   M_kl = Σ_{i≥max(k,l)} m_i p_ik·p_il + δ_kl I_k,
                                          H_kl = Σ_{i≥max(k,l)} m_i p_ik × p_il.

Every sum over outboard bodies collapses onto the first moment b_l = m_l c_l + (Σ_{i>l} m_i) L_l,
so for k < l, with Δ = θ_l − θ_k, P_kl = L_k·b_l and X_kl = L_k × b_l:

    M_kl = P_kl cos Δ − X_kl sin Δ,   H_kl = −H_lk(Δ → −Δ) = X_kl cos Δ + P_kl sin Δ,

and the diagonal is the constant I_k + m_k|c_k|² + (Σ_{i>k} m_i)|L_k|².  Gravity (g cos φ in the
plane, along −z) gives Q_k = −g cos φ (R(θ_k) b_k)_y.  A joint torque τ_j acts on body j and
reacts on body j−1.  Club-head drag −½ C_d ρ A |v| v acts at the face centre.

Each swing's description is one row of a float64 array with the layout below; the functions
here are compiled by numba and evaluate one swing, so that :mod:`sim.integrate` can run a batch
of rows in parallel.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

MAX_BODIES = 4

# Row layout: 6 numbers per body, 15 per joint, then the globals.
BODY = 6
B_M, B_I, B_CY, B_CZ, B_LY, B_LZ = range(BODY)
JOINT = 15
(J_QLIM, J_CSTOP, J_DSTOP, J_CSPR, J_DSPR, J_QREST,
 J_C0, J_C1, J_C2, J_CAP, J_A, J_LAM, J_TSW, J_S, J_T2) = range(JOINT)
J_BASE = BODY * MAX_BODIES
G_BASE = J_BASE + JOINT * MAX_BODIES
(G_NB, G_GE, G_KD, G_FY, G_FZ, G_YBALL, G_Q0, _G_Q1, _G_Q2, _G_Q3, G_TMAX, G_JREL) = range(
    G_BASE, G_BASE + 12)
ROW = G_BASE + 12

# Per-swing constants derived once from the row.
C_DG = 0
C_P = 4
C_X = 20
C_BY = 36
C_BZ = 40
C_SIZE = 44

# Scratch space of :func:`accelerations`.
W_M, W_Q, W_TAU, W_COS, W_SIN = 0, 16, 20, 24, 28
WORK = 32


def empty_rows(n: int) -> np.ndarray:
    """Rows for ``n`` swings: zero bodies, no stops, no springs, no torques, no drag."""
    rows = np.zeros((n, ROW))
    for j in range(MAX_BODIES):
        rows[:, J_BASE + JOINT * j + J_QLIM] = -np.inf
        rows[:, J_BASE + JOINT * j + J_CAP] = np.inf
    rows[:, G_TMAX] = 1.0
    return rows


@njit(cache=True)
def constants(row: np.ndarray, c: np.ndarray) -> None:
    """Fill ``c`` with the constant parts of M and H: diagonal, P_kl, X_kl and b_k."""
    nb = int(row[G_NB])
    for k in range(nb):
        outboard = 0.0
        for i in range(k + 1, nb):
            outboard += row[BODY * i + B_M]
        o = BODY * k
        m = row[o + B_M]
        cy, cz = row[o + B_CY], row[o + B_CZ]
        ly, lz = row[o + B_LY], row[o + B_LZ]
        c[C_DG + k] = row[o + B_I] + m * (cy * cy + cz * cz) + outboard * (ly * ly + lz * lz)
        c[C_BY + k] = m * cy + outboard * ly
        c[C_BZ + k] = m * cz + outboard * lz
    for k in range(nb):
        ly, lz = row[BODY * k + B_LY], row[BODY * k + B_LZ]
        for l in range(k + 1, nb):
            by, bz = c[C_BY + l], c[C_BZ + l]
            c[C_P + 4 * k + l] = ly * by + lz * bz
            c[C_X + 4 * k + l] = ly * bz - lz * by


@njit(cache=True)
def driving_torque(row: np.ndarray, j: int, t: float) -> float:
    """τ_j(t) = clip(clip(c0 + c1 t + c2 t², ±cap) + A tanh(λ(t − t_sw)) + s (t − t2)⁺, ±cap).

    One form holds every law of the paper: Lampsas's polynomials, the 2(b) ramp and tanh
    switch, and section 3's shoulder, arm and wrist torques with their late slopes.
    """
    o = J_BASE + JOINT * j
    cap = row[o + J_CAP]
    tau = row[o + J_C0] + t * (row[o + J_C1] + t * row[o + J_C2])
    tau = min(max(tau, -cap), cap)
    a = row[o + J_A]
    if a != 0.0:
        tau += a * math.tanh(row[o + J_LAM] * (t - row[o + J_TSW]))
    s = row[o + J_S]
    if s != 0.0 and t > row[o + J_T2]:
        tau += s * (t - row[o + J_T2])
    return min(max(tau, -cap), cap)


@njit(cache=True)
def stop_torque(row: np.ndarray, j: int, q: float, qd: float) -> float:
    """One-sided elastic-damped limit stop on relative angle q ≥ q_lim: max(0, C p + D ṗ), p > 0.

    p = q_lim − q is the penetration.  The stop only pushes, so the torque falls continuously to
    zero as the joint leaves it (no sticky pull at release) and is zero at a start at rest on the
    stop, which keeps finite-difference Jacobians with respect to the starting angles smooth.
    """
    o = J_BASE + JOINT * j
    p = row[o + J_QLIM] - q
    if p <= 0.0:
        return 0.0
    return max(0.0, row[o + J_CSTOP] * p - row[o + J_DSTOP] * qd)


@njit(cache=True)
def spring_torque(row: np.ndarray, j: int, q: float, qd: float) -> float:
    """Torsion spring and damper on a joint (the shaft): −C_s (q − q_rest) − D_s q̇."""
    o = J_BASE + JOINT * j
    return -row[o + J_CSPR] * (q - row[o + J_QREST]) - row[o + J_DSPR] * qd


@njit(cache=True)
def _lever(row: np.ndarray, k: int, nb: int) -> tuple[float, float]:
    """Body-frame vector from body k's joint toward the face: next joint, or the face itself."""
    if k < nb - 1:
        return row[BODY * k + B_LY], row[BODY * k + B_LZ]
    return row[G_FY], row[G_FZ]


@njit(cache=True)
def face_point(row: np.ndarray, th: np.ndarray) -> tuple[float, float]:
    """Swing-plane (y, z) of the club-face centre, m."""
    nb = int(row[G_NB])
    y = 0.0
    z = 0.0
    for k in range(nb):
        ay, az = _lever(row, k, nb)
        ck, sk = math.cos(th[k]), math.sin(th[k])
        y += ck * ay - sk * az
        z += sk * ay + ck * az
    return y, z


@njit(cache=True)
def face_velocity(row: np.ndarray, th: np.ndarray, om: np.ndarray) -> tuple[float, float]:
    """Swing-plane velocity of the club-face centre, m/s: Σ_k ω_k J R(θ_k) e_k."""
    nb = int(row[G_NB])
    vy = 0.0
    vz = 0.0
    for k in range(nb):
        ay, az = _lever(row, k, nb)
        ck, sk = math.cos(th[k]), math.sin(th[k])
        py = ck * ay - sk * az
        pz = sk * ay + ck * az
        vy -= om[k] * pz
        vz += om[k] * py
    return vy, vz


@njit(cache=True)
def accelerations(row: np.ndarray, c: np.ndarray, t: float, th: np.ndarray, om: np.ndarray,
                  w: np.ndarray, alpha: np.ndarray) -> None:
    """Angular accelerations θ̈ of the chain: solve M θ̈ = Q + H ω² by Cholesky (M is SPD).

    ``w`` holds WORK floats of scratch space, indexed directly rather than sliced: views
    would be reference-counted on every call, which costs more than the dynamics.
    """
    nb = int(row[G_NB])
    for k in range(nb):
        w[W_COS + k] = math.cos(th[k])
        w[W_SIN + k] = math.sin(th[k])
    ge = row[G_GE]
    for k in range(nb):
        w[W_M + 5 * k] = c[C_DG + k]
        w[W_Q + k] = -ge * (w[W_COS + k] * c[C_BY + k] - w[W_SIN + k] * c[C_BZ + k])
    for k in range(nb):
        ck, sk = w[W_COS + k], w[W_SIN + k]
        for l in range(k + 1, nb):
            cl, sl = w[W_COS + l], w[W_SIN + l]
            cd = cl * ck + sl * sk
            sd = sl * ck - cl * sk
            p = c[C_P + 4 * k + l]
            x = c[C_X + 4 * k + l]
            w[W_M + 4 * k + l] = p * cd - x * sd
            h = x * cd + p * sd
            w[W_Q + k] += om[l] * om[l] * h
            w[W_Q + l] -= om[k] * om[k] * h
    prev_th = 0.0
    prev_om = 0.0
    for j in range(nb):
        q = th[j] - prev_th
        qd = om[j] - prev_om
        tau = driving_torque(row, j, t) + stop_torque(row, j, q, qd) + spring_torque(row, j, q, qd)
        w[W_Q + j] += tau
        if j > 0:
            w[W_Q + j - 1] -= tau
        prev_th = th[j]
        prev_om = om[j]
    kd = row[G_KD]
    if kd != 0.0:
        vy = 0.0
        vz = 0.0
        for k in range(nb):
            ay, az = _lever(row, k, nb)
            py = w[W_COS + k] * ay - w[W_SIN + k] * az
            pz = w[W_SIN + k] * ay + w[W_COS + k] * az
            vy -= om[k] * pz
            vz += om[k] * py
        speed = math.sqrt(vy * vy + vz * vz)
        fy = -kd * speed * vy
        fz = -kd * speed * vz
        for k in range(nb):
            ay, az = _lever(row, k, nb)
            py = w[W_COS + k] * ay - w[W_SIN + k] * az
            pz = w[W_SIN + k] * ay + w[W_COS + k] * az
            w[W_Q + k] += -fy * pz + fz * py
    # Cholesky on the upper triangle, in place: M = Uᵀ U.
    for k in range(nb):
        d = w[W_M + 5 * k]
        for i in range(k):
            d -= w[W_M + 4 * i + k] * w[W_M + 4 * i + k]
        d = math.sqrt(d)
        w[W_M + 5 * k] = d
        for l in range(k + 1, nb):
            s = w[W_M + 4 * k + l]
            for i in range(k):
                s -= w[W_M + 4 * i + k] * w[W_M + 4 * i + l]
            w[W_M + 4 * k + l] = s / d
    for k in range(nb):
        s = w[W_Q + k]
        for i in range(k):
            s -= w[W_M + 4 * i + k] * alpha[i]
        alpha[k] = s / w[W_M + 5 * k]
    for k in range(nb - 1, -1, -1):
        s = alpha[k]
        for i in range(k + 1, nb):
            s -= w[W_M + 4 * k + i] * alpha[i]
        alpha[k] = s / w[W_M + 5 * k]


@njit(cache=True)
def energy(row: np.ndarray, c: np.ndarray, th: np.ndarray, om: np.ndarray) -> tuple[float, float]:
    """Kinetic energy ½ ωᵀMω and potential energy (gravity, stop and shaft springs), J."""
    nb = int(row[G_NB])
    ke = 0.0
    for k in range(nb):
        ke += 0.5 * c[C_DG + k] * om[k] * om[k]
        for l in range(k + 1, nb):
            d = th[l] - th[k]
            mkl = c[C_P + 4 * k + l] * math.cos(d) - c[C_X + 4 * k + l] * math.sin(d)
            ke += mkl * om[k] * om[l]
    pe = 0.0
    ge = row[G_GE]
    prev = 0.0
    for k in range(nb):
        # Potential of b_k about the joint: Σ_i m_i z_i collapses onto the first moments.
        pe += ge * (math.sin(th[k]) * c[C_BY + k] + math.cos(th[k]) * c[C_BZ + k])
        o = J_BASE + JOINT * k
        q = th[k] - prev
        p = row[o + J_QLIM] - q
        if p > 0.0:
            pe += 0.5 * row[o + J_CSTOP] * p * p
        pe += 0.5 * row[o + J_CSPR] * (q - row[o + J_QREST]) ** 2
        prev = th[k]
    return ke, pe


@njit(cache=True)
def powers(row: np.ndarray, t: float, th: np.ndarray, om: np.ndarray) -> tuple[float, float]:
    """Power of the driving torques and power dissipated (stop and shaft dampers, drag), W."""
    nb = int(row[G_NB])
    p_drive = 0.0
    p_loss = 0.0
    prev_th = 0.0
    prev_om = 0.0
    for j in range(nb):
        q = th[j] - prev_th
        qd = om[j] - prev_om
        o = J_BASE + JOINT * j
        p_drive += driving_torque(row, j, t) * qd
        pen = row[o + J_QLIM] - q
        if pen > 0.0:
            # Stop torque minus its elastic part is the dissipative part.
            p_loss -= (stop_torque(row, j, q, qd) - row[o + J_CSTOP] * pen) * qd
        p_loss += row[o + J_DSPR] * qd * qd
        prev_th = th[j]
        prev_om = om[j]
    kd = row[G_KD]
    if kd != 0.0:
        vy, vz = face_velocity(row, th, om)
        p_loss += kd * (vy * vy + vz * vz) ** 1.5
    return p_drive, p_loss


# Columns of :func:`observe`: joint positions (y, z) for each joint, face (y, z), face speed,
# then for each joint its speed, driving torque, stop torque and spring torque.
O_JOINT_Y = 0
O_JOINT_Z = MAX_BODIES
O_FACE_Y = 2 * MAX_BODIES
O_FACE_Z = O_FACE_Y + 1
O_FACE_SPEED = O_FACE_Y + 2
O_JOINT_SPEED = O_FACE_Y + 3
O_DRIVE = O_JOINT_SPEED + MAX_BODIES
O_STOP = O_DRIVE + MAX_BODIES
O_SPRING = O_STOP + MAX_BODIES
OBSERVED = O_SPRING + MAX_BODIES


@njit(cache=True)
def observe(row: np.ndarray, t: float, th: np.ndarray, om: np.ndarray, out: np.ndarray) -> None:
    """What a history shows at one instant: joint and face positions (m), their speeds (m/s),
    and the driving, stop and spring torque at each joint (N m)."""
    nb = int(row[G_NB])
    y = 0.0
    z = 0.0
    vy = 0.0
    vz = 0.0
    prev_th = 0.0
    prev_om = 0.0
    for k in range(nb):
        out[O_JOINT_Y + k] = y
        out[O_JOINT_Z + k] = z
        out[O_JOINT_SPEED + k] = math.sqrt(vy * vy + vz * vz)
        q = th[k] - prev_th
        qd = om[k] - prev_om
        out[O_DRIVE + k] = driving_torque(row, k, t)
        out[O_STOP + k] = stop_torque(row, k, q, qd)
        out[O_SPRING + k] = spring_torque(row, k, q, qd)
        prev_th = th[k]
        prev_om = om[k]
        ay, az = _lever(row, k, nb)
        ck, sk = math.cos(th[k]), math.sin(th[k])
        py = ck * ay - sk * az
        pz = sk * ay + ck * az
        y += py
        z += pz
        vy -= om[k] * pz
        vz += om[k] * py
    out[O_FACE_Y] = y
    out[O_FACE_Z] = z
    out[O_FACE_SPEED] = math.sqrt(vy * vy + vz * vz)


@njit(cache=True)
def observe_many(row: np.ndarray, t: np.ndarray, states: np.ndarray) -> np.ndarray:
    """:func:`observe` at each time ``t[i]`` for the state row ``states[i]`` (θ then ω)."""
    nb = int(row[G_NB])
    out = np.full((t.shape[0], OBSERVED), np.nan)
    th = np.empty(MAX_BODIES)
    om = np.empty(MAX_BODIES)
    for i in range(t.shape[0]):
        for k in range(nb):
            th[k] = states[i, k]
            om[k] = states[i, nb + k]
        if math.isfinite(th[0]):
            observe(row, t[i], th, om, out[i])
    return out
