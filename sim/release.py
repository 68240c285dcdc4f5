"""Section 1: Williams' phase 1 in closed form — when does the wrist release naturally?

The arm–club assembly turns rigidly about the hub under a hub torque A + Bt; the wrist torque
that keeps the club folded is

    W(t) = (I_c/I_e)(A + Bt) + (m_c r l/I_e)(A + Bt) cos γ − (m_c r l/I_e²)(At + Bt²/2)² sin γ,

and release happens when it falls to zero.  With the printing corrections (docs/model.md,
"Printing corrections")
(I_e = I_a + M_a z1² + I_c + m_c r², and 4 I_e in the ramp release time) the release angle is
θ_rel = (I_c + m_c r l cos γ)/(2 m_c r l sin γ) for a step torque and 4/3 of that for a ramp,
whatever A or B.  The same angle is measured from a simulation with a near-rigid wrist stop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.chain import J_BASE, J_IRAMP, JOINT
from sim.integrate import S_T_RELEASE, integrate_batch
from sim.models import ARM_CLUB
from sim.presets import TABLE_1

#: The geometry section 1 prints (r, l, γ in m, m, rad; I_e in kg m²).
PRINTED = {"r": 0.8692, "l": 1.106, "gamma": 0.5861, "I_e": 1.525}


@dataclass(frozen=True)
class Phase1:
    """Hub-to-club-centre distance r (m), wrist-to-club-centre l (m), angle γ (rad) at the
    club mass centre between the club and the hub line, effective inertia I_e (kg m²)."""

    r: float
    l: float
    gamma: float
    I_e: float
    I_c: float
    m_c: float

    def theta_release_step(self) -> float:
        """θ_rel (rad) for a constant hub torque."""
        mrl = self.m_c * self.r * self.l
        return (self.I_c + mrl * math.cos(self.gamma)) / (2.0 * mrl * math.sin(self.gamma))

    def theta_release_ramp(self) -> float:
        """θ_rel (rad) for a hub torque rising in proportion to time: 4/3 of the step angle."""
        return 4.0 / 3.0 * self.theta_release_step()

    def t_release_step(self, A: float) -> float:
        """t² = (I_e/(m_c r l A sin γ))(I_c + m_c r l cos γ), s."""
        mrl = self.m_c * self.r * self.l
        return math.sqrt(
            self.I_e / (mrl * A * math.sin(self.gamma)) * (self.I_c + mrl * math.cos(self.gamma))
        )

    def t_release_ramp(self, B: float) -> float:
        """t³ = (4 I_e/(m_c r l B sin γ))(I_c + m_c r l cos γ), s."""
        mrl = self.m_c * self.r * self.l
        return math.cbrt(
            4.0
            * self.I_e
            / (mrl * B * math.sin(self.gamma))
            * (self.I_c + mrl * math.cos(self.gamma))
        )


def phase1(
    z2: float, l: float, theta_w: float, I_a: float, M_a: float, z1: float, I_c: float, m_c: float
) -> Phase1:
    """Phase-1 geometry from the folded arm–club: arm z2, club centre l from the wrist, and the
    wrist-cock angle θ_w (the club turned θ_w from the arm line)."""
    wrist = np.array([0.0, -z2])
    club = wrist + l * np.array([math.sin(theta_w), -math.cos(theta_w)])
    r = float(np.hypot(*club))
    # γ: angle at the club mass centre between the club (toward the wrist) and the hub line.
    to_wrist = wrist - club
    to_hub = -club
    gamma = math.acos(float(to_wrist @ to_hub) / (l * r))
    I_e = I_a + M_a * z1**2 + I_c + m_c * r**2
    return Phase1(r=r, l=l, gamma=gamma, I_e=I_e, I_c=I_c, m_c=m_c)


def printed_phase1() -> Phase1:
    """Section 1 with the printed r, l, γ and I_e and Table 1's club data."""
    return Phase1(I_c=TABLE_1["I_c"], m_c=TABLE_1["M_c"], **PRINTED)


def table1_phase1(l: float | None = None) -> Phase1:
    """Section 1 from Table 1's own geometry (l = z4 − z2 unless given)."""
    t = TABLE_1
    return phase1(
        t["z2"],
        t["z4"] - t["z2"] if l is None else l,
        t["theta_w0"],
        t["I_a"],
        t["M_a"],
        t["z1"],
        t["I_c"],
        t["M_c"],
    )


def simulated_release(
    l: float,
    torque: str = "step",
    level: float = 100.0,
    C_w: float = 1e7,
    D_w: float = 600.0,
    h: float = 5e-6,
) -> float:
    """Arm angle turned (rad) when a near-rigid wrist stop unloads, in a Table 1 arm-club swing
    with gravity and drag off, no wrist torque and a hub torque ``level`` (N m, step) or
    ``level`` t (N m/s, ramp); the club mass centre ``l`` from the wrist.

    C_w = 10⁷ N m/rad deflects the stop by ~10⁻⁵ rad.  The damper delays the unloading (its
    torque −D q̇ opposes the opening joint), so it is kept light: D_w = 600 N m s/rad is 0.14
    of critical; with it the measured angle is within 0.05 % of the rigid-body closed form,
    and the 5 µs step resolves the stop's 730 Hz oscillation.
    """
    t = TABLE_1
    params = {
        **t,
        "z4": t["z2"] + l,
        "z5": t["z2"] + l + 0.1,
        "phi": math.pi / 2,
        "C_w": C_w,
        "D_w": D_w,
        "tau_amx": 1e6,
        "tau_a0": level if torque == "step" else 0.0,
        "tau_a1": level if torque == "ramp" else 0.0,
    }
    rows = ARM_CLUB.rows(params)
    # Its penetrations are ~10⁻⁶ rad: the damper must come in within a fraction of that (here:
    # by the time the spring carries 1 N m), or the step load would bounce the club off an
    # undamped stop.
    rows[:, J_BASE + JOINT * 1 + J_IRAMP] = C_w / 1.0
    summary, _, _ = integrate_batch(rows, h)
    t_rel = float(summary[0, S_T_RELEASE])
    _, _, states = integrate_batch(rows, h, np.array([t_rel]))
    return float(states[0, 0, 0] - t["theta_a0"])
