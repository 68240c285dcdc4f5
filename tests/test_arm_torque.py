"""Section 3's arm torque read as a history (sim.arm_torque): its build-up, checked against the
law's kinks worked by hand, against the integrator's own law, and the law that draws much the
same history under another cap.

Tolerances: the kinks are exact up to rounding (1e-12); the integrator's law is the same
expression in double precision (1e-9 N m); the matched history is judged against the plain
start it replaces (the same ramp, slope and t_a under the held cap), which it must beat.
"""

from __future__ import annotations

import numpy as np
import pytest

from sim.arm_torque import HORIZON, arm_torque, build_up, same_history
from sim.chain import J_BASE, J_C1, J_CAP, J_S, J_T2, JOINT, ROW, driving_torque
from sim.fit import RANGES

LAW_NAMES = ("tau_a1", "tau_a2", "t_a")
LOWER = [RANGES[n][0] for n in LAW_NAMES]
UPPER = [RANGES[n][1] for n in LAW_NAMES]
SCALE = [RANGES[n][2] for n in LAW_NAMES]


@pytest.mark.parametrize(
    ("law", "peak", "t_peak"),
    [
        # A fast ramp to the cap, a falling slope long after (B. J. Hunt's build, golfer 87 of
        # seed 1's fit): the cap at τ_amx/τ_a1.
        ((137.286, 17433.0, -123.5, 0.082), 137.286, 137.286 / 17433.0),
        # A slow ramp and a rising slope from the top: ramp and slope meet the cap together.
        ((110.7, 816.4, 3000.0, 0.0), 110.7, 110.7 / 3816.4),
        # A slope that speeds the ramp before the cap: (τ_amx + τ_a2 t_a)/(τ_a1 + τ_a2).
        ((150.0, 500.0, 1000.0, 0.1), 150.0, (150.0 + 100.0) / 1500.0),
        # A falling slope from before the cap: the ramp's own clip, never the cap.
        ((150.0, 3000.0, -400.0, 0.01), 150.0 - 400.0 * (0.05 - 0.01), 0.05),
        # Still rising at the horizon: the horizon.
        ((500.0, 1000.0, 0.0, 1.0), 1000.0 * HORIZON, HORIZON),
    ],
)
def test_the_build_up_is_at_the_laws_kinks(law, peak, t_peak):
    got = build_up(*law)
    assert got is not None
    assert got[0] == pytest.approx(peak, rel=1e-12)
    assert got[1] == pytest.approx(t_peak, rel=1e-12)


def test_a_torque_that_never_rises_has_no_build_up():
    assert build_up(100.0, 100.0, -3000.0, 0.0) is None


def test_the_history_is_the_integrators_law():
    """sim.chain.driving_torque with the arm's ramp, cap and slope in its row."""
    law = (137.286, 17433.0, -123.5, 0.082)
    row = np.zeros(ROW)
    o = J_BASE + JOINT * 1
    row[o + J_CAP], row[o + J_C1], row[o + J_S], row[o + J_T2] = law[0], law[1], law[2], law[3]
    t = np.linspace(0.0, HORIZON, 301)
    chain = np.array([driving_torque(row, 1, ti) for ti in t])
    np.testing.assert_allclose(arm_torque(t, *law), chain, rtol=0.0, atol=1e-9)


def test_a_held_cap_gets_the_law_that_keeps_its_history():
    """Golfer 87 of seed 1's fitted law with its cap held 10.5 % higher (the truth's): the
    matched ramp, slope and t_a follow the fitted history closer than the same law under the
    higher cap does, and lie within the fit's bounds."""
    law = (137.286, 17433.0, -123.5, 0.082)
    held = 151.7
    t = np.linspace(0.0, HORIZON, 601)
    target = arm_torque(t, *law)
    q = same_history(held, law, LOWER, UPPER, SCALE)
    assert all(lo <= v <= hi for lo, v, hi in zip(LOWER, q, UPPER))
    matched = np.sqrt(np.mean((arm_torque(t, held, *q) - target) ** 2))
    plain = np.sqrt(np.mean((arm_torque(t, held, *law[1:]) - target) ** 2))
    assert matched < 0.5 * plain
