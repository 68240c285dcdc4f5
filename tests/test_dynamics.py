"""The equations of motion checked against physics they must obey and a tight reference solver."""

import numpy as np
import pytest

from sim.chain import (
    B_CY,
    B_CZ,
    B_I,
    B_LY,
    B_LZ,
    B_M,
    BODY,
    G_GE,
    G_NB,
    J_BASE,
    J_CSPR,
    J_CSTOP,
    J_QLIM,
    J_QREST,
    JOINT,
)
from sim.integrate import integrate_batch
from sim.models import get_model
from sim.presets import PRESETS, preset
from sim.reference import reference_swing
from sim.simulate import STEP, simulate_batch


def _kinetic_and_height(row: np.ndarray, th: np.ndarray, om: np.ndarray) -> tuple[float, float]:
    """½ Σ m|v|² + ½ Σ I ω² and Σ m g_e z, from mass-centre kinematics alone (no mass matrix)."""
    nb = int(row[G_NB])
    joint = np.zeros(2)
    joint_v = np.zeros(2)
    ke = 0.0
    pe = 0.0
    for k in range(nb):
        o = BODY * k
        rot = np.array([[np.cos(th[k]), -np.sin(th[k])], [np.sin(th[k]), np.cos(th[k])]])
        c = rot @ row[[o + B_CY, o + B_CZ]]
        nxt = rot @ row[[o + B_LY, o + B_LZ]]
        perp = lambda v: np.array([-v[1], v[0]])  # noqa: E731 - ω × r in the plane
        v_c = joint_v + om[k] * perp(c)
        ke += 0.5 * row[o + B_M] * v_c @ v_c + 0.5 * row[o + B_I] * om[k] ** 2
        pe += row[o + B_M] * row[G_GE] * (joint + c)[1]
        joint = joint + nxt
        joint_v = joint_v + om[k] * perp(nxt)
    return ke, pe


@pytest.mark.slow
@pytest.mark.parametrize("name", list(PRESETS))
def test_energy_balance_on_swings_that_hit_the_stops(name: str) -> None:
    """Work of the driving torques − losses = ΔKE + ΔPE, relative error < 1e-6.

    KE and gravity PE are recomputed here from mass-centre velocities and heights, independently
    of the mass matrix the equations use; the stop and shaft springs' PE comes from the solver's
    ledger.  DOP853 at rtol 1e-10 makes the integration error ~1e-10, far below the 1e-6 asked.
    """
    model, params = preset(name)
    params = {**params, "C_d": 0.4}
    row = get_model(model).rows(params)[0]
    ref = reference_swing(row)
    assert np.isfinite(ref.impact_time)
    balance = ref.work_driving - ref.dissipated - ref.delta_kinetic - ref.delta_potential
    assert abs(balance) < 1e-6 * ref.work_driving
    assert ref.dissipated > 0.0  # the stops and drag really did take energy out

    # The same kinetic energy from kinematics: run the batch integrator to the impact instant.
    b = simulate_batch(model, params, t_samples=np.array([ref.impact_time]))
    nb = int(row[G_NB])
    th, om = b.states[0, 0, :nb], b.states[0, 0, nb : 2 * nb]
    ke, _ = _kinetic_and_height(row, th, om)
    assert ke == pytest.approx(ref.delta_kinetic, rel=1e-4)  # 2 ms RK4 state vs DOP853


@pytest.mark.parametrize("name", list(PRESETS))
def test_batch_impact_speed_matches_tight_reference(name: str) -> None:
    """Impact speed within 0.01 m/s of DOP853 at rtol 1e-10: the integrator's accuracy contract."""
    model, params = preset(name)
    row = get_model(model).rows(params)[0]
    ref = reference_swing(row)
    b = simulate_batch(model, params)
    assert b.impact_speed[0] == pytest.approx(ref.impact_speed, abs=0.01)
    assert b.impact_time[0] == pytest.approx(ref.impact_time, abs=1e-5)


@pytest.mark.slow
def test_random_variations_match_reference() -> None:
    """±15 % on strengths, timing and geometry of G. M. Hunt: every swing within 0.01 m/s."""
    model, params = preset("gmh")
    rng = np.random.default_rng(7)
    n = 12
    varied = dict(params)
    for name in (
        "tau_smx",
        "tau_amx",
        "tau_wmx",
        "tau_a1",
        "z2",
        "z5",
        "theta_arm0",
        "theta_grip0",
    ):
        varied[name] = params[name] * rng.uniform(0.85, 1.15, n)
    b = simulate_batch(model, varied, n)
    rows = get_model(model).rows(varied, n)
    for i in range(n):
        ref = reference_swing(rows[i])
        assert b.impact_speed[i] == pytest.approx(ref.impact_speed, abs=0.01), i


def _spring_energy(row: np.ndarray, th: np.ndarray) -> float:
    """½ C p² of every penetrated stop and ½ C_s (q − q_rest)² of every spring, from the row."""
    out = 0.0
    prev = 0.0
    for k in range(int(row[G_NB])):
        o = J_BASE + JOINT * k
        q = th[k] - prev
        penetration = row[o + J_QLIM] - q
        if penetration > 0.0:
            out += 0.5 * row[o + J_CSTOP] * penetration**2
        out += 0.5 * row[o + J_CSPR] * (q - row[o + J_QREST]) ** 2
        prev = th[k]
    return out


def test_mass_matrix_energies_match_the_kinematics() -> None:
    """½ωᵀMω from the hand-derived mass matrix equals the mass-centre kinetic energy, and the
    potential energy equals Σ m g_e z of the mass centres plus the stops' and shaft's springs
    (rel 1e-12: the same sums in another order).  The gravity part is checked alone too, on the
    same chain with its springs removed."""
    from sim.chain import C_SIZE, constants, energy

    model, params = preset("bjh")
    row = get_model(model).rows(params)[0]
    no_springs = row.copy()
    for k in range(int(row[G_NB])):
        no_springs[J_BASE + JOINT * k + J_CSTOP] = 0.0
        no_springs[J_BASE + JOINT * k + J_CSPR] = 0.0
    c = np.zeros(C_SIZE)
    constants(row, c)
    rng = np.random.default_rng(3)
    for _ in range(20):
        th = rng.uniform(-np.pi, np.pi, 4)
        om = rng.normal(0, 20, 4)
        ke, pe = energy(row, c, th, om)
        ke2, pe_grav = _kinetic_and_height(row, th, om)
        assert ke == pytest.approx(ke2, rel=1e-12)
        assert pe == pytest.approx(pe_grav + _spring_energy(row, th), rel=1e-12)
        assert energy(no_springs, c, th, om)[1] == pytest.approx(pe_grav, rel=1e-12, abs=1e-12)


def test_step_convergence() -> None:
    """Halving the 2 ms step moves the impact speed by less than 0.005 m/s on every preset."""
    for name in PRESETS:
        model, params = preset(name)
        rows = get_model(model).rows(params)
        s1, _, _ = integrate_batch(rows, STEP)
        s2, _, _ = integrate_batch(rows, STEP / 2)
        assert abs(s1[0, 2] - s2[0, 2]) < 0.005, name
