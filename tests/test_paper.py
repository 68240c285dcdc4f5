"""The paper's figures, reproduced by the simulation core (each tolerance says why)."""

import math

import numpy as np
import pytest

from sim.models import get_model
from sim.presets import PAPER_IMPACT_SPEED, preset
from sim.release import printed_phase1, simulated_release, table1_phase1
from sim.scaling import scale
from sim.simulate import STEP, simulate_batch


def impact_speed(model: str, params: dict, **kwargs) -> float:
    return float(simulate_batch(model, params, 1, **kwargs).impact_speed[0])


def test_release_angles_with_printed_geometry() -> None:
    """0.937 and 1.249 rad (±0.002: the printed inputs are rounded to 3–4 figures)."""
    p = printed_phase1()
    assert p.theta_release_step() == pytest.approx(0.937, abs=0.002)
    assert p.theta_release_ramp() == pytest.approx(1.249, abs=0.002)
    assert p.theta_release_ramp() / p.theta_release_step() == pytest.approx(4 / 3, rel=1e-12)


def test_release_angles_with_table1_geometry() -> None:
    """Table 1's own geometry (l = z4 − z2 = 1.009 m): 0.852 and 1.135 rad, as NOTES.md finds;
    its I_e with the corrected formula is the printed 1.525 when l is the printed 1.106."""
    t = table1_phase1()
    assert t.theta_release_step() == pytest.approx(0.852, abs=0.001)
    assert t.theta_release_ramp() == pytest.approx(1.135, abs=0.001)
    assert table1_phase1(l=1.106).I_e == pytest.approx(1.5248, abs=1e-4)
    assert table1_phase1(l=1.106).r == pytest.approx(0.8692, abs=1e-4)


@pytest.mark.parametrize("l", [1.009, 1.106])
def test_simulated_release_agrees_with_closed_form(l: float) -> None:
    """A near-rigid stop releases where the rigid-body formula says, whichever geometry it has.

    0.3 %: the stop's 10⁻⁵ rad compliance and light damper delay the unloading slightly
    (measured 0.05 %); the closed form is exact only for a perfectly rigid fold.
    """
    closed = table1_phase1(l=l)
    assert simulated_release(l, "step") == pytest.approx(closed.theta_release_step(), rel=3e-3)
    assert simulated_release(l, "ramp") == pytest.approx(closed.theta_release_ramp(), rel=3e-3)
    # Irrespective of the torque level, as section 1 says.
    assert simulated_release(l, "step", level=250.0) == pytest.approx(
        closed.theta_release_step(), rel=3e-3
    )


def test_section_2b_optimum_speed() -> None:
    """τa0 = 0, τa1 = 16 236, t_w = 0.14 give 65.69 m/s within 0.5 % (the issue's tolerance;
    we get 65.87, +0.27 %: the paper's impact-event details are not all given)."""
    model, params = preset("lampsas-2b")
    assert impact_speed(model, params) == pytest.approx(65.69, rel=5e-3)


def test_gravity_and_drag_are_small() -> None:
    """Gravity off lowers the 2(b) speed by about 1.3 m/s (we get 1.36) and drag by about
    0.3 m/s (we get 0.32); ±0.15 m/s covers 'about' without letting the sign or size slip."""
    model, params = preset("lampsas-2b")
    base = impact_speed(model, params)
    no_gravity = impact_speed(model, {**params, "phi": math.pi / 2})
    with_drag = impact_speed(model, {**params, "C_d": 0.4})
    assert base - no_gravity == pytest.approx(1.3, abs=0.15)
    assert base - with_drag == pytest.approx(0.3, abs=0.15)


@pytest.mark.parametrize("name", ["lampsas-2b", "bjh", "gw"])
def test_similarity_is_exact(name: str) -> None:
    """L = 1.21 gives √L = 1.1 times the speed to 1e-4 relative.

    With the step scaled by √L too, the discrete solutions are themselves similar, so the ratio
    holds to rounding (1e-10); at the same step it holds to the integration error (~1e-5).
    """
    model, params = preset(name)
    L = 1.21
    scaled = scale(model, params, L)
    base = impact_speed(model, params)
    assert impact_speed(model, scaled) / base == pytest.approx(1.1, rel=1e-4)
    assert impact_speed(model, scaled, h=STEP * math.sqrt(L)) / base == pytest.approx(
        1.1, rel=1e-10
    )


@pytest.mark.parametrize("name", ["lampsas-2b", "bjh", "gmh", "gw"])
def test_torque_factoring_follows_square_root(name: str) -> None:
    """Every torque (maxima, rates, slopes) × f from 0.6 to 1.4: speed ∝ √f within 5 %.

    Not exact: the switch times stay put while the swing speeds up or slows down.  Measured
    deviations: ≤ 1.8 % for lampsas-2b, bjh and gw; 4.3 % for G. M. Hunt at f = 0.6, whose
    arm-torque slope time t_a and early peak speed make him the most timing-sensitive.  With
    the times scaled by 1/√f as well the rule is exact (a similarity: see the next test).
    """
    model, params = preset(name)
    base = impact_speed(model, params)
    for f in (0.6, 0.8, 1.2, 1.4):
        factored = {k: (v * f if k.startswith("tau_") else v) for k, v in params.items()}
        assert impact_speed(model, factored) / base == pytest.approx(math.sqrt(f), rel=0.05)


def test_torque_factoring_with_times_scaled_is_exact() -> None:
    """Torques and stiffnesses × f, rates × f^1.5, damping × √f, times × 1/√f, λ × √f and
    g × f (accelerations go as 1/time²): the same swing, √f the speed, to rounding."""
    model, params = preset("gmh")
    spec = get_model(model).parameters
    base = impact_speed(model, params)
    f = 0.6
    power = {
        "N m": 1.0,
        "N m/rad": 1.0,
        "N m/s": 1.5,
        "N m s/rad": 0.5,
        "s": -0.5,
        "1/s": 0.5,
        "m/s^2": 1.0,
    }
    table = get_model(model).table(params)
    factored = {k: v * f ** power.get(spec[k].unit, 0.0) for k, v in table.items()}
    assert impact_speed(model, factored, h=STEP / math.sqrt(f)) / base == pytest.approx(
        math.sqrt(f), rel=1e-9
    )


@pytest.mark.parametrize("golfer", ["bjh", "gmh", "gw"])
def test_golfers_impact_speeds_near_the_papers(golfer: str) -> None:
    """55.3, 53.7, 57.7 m/s: we get 57.30, 52.89, 57.33 with the documented choices (grip mass
    centre at the wrist, 90° shoulder turn, arm mass centre from the shoulder joint, the
    shaft-and-head mass centre where Table 3 puts it).

    ±4 %: the paper leaves those choices open and the speed moves 5–17 % with the grip mass
    centre alone (NOTES.md); B. J. Hunt is the furthest, +3.8 %.
    """
    model, params = preset(golfer)
    assert impact_speed(model, params) == pytest.approx(PAPER_IMPACT_SPEED[golfer], rel=0.04)


def test_shaft_frequency_is_4_3_hz() -> None:
    """Table 3's shaft joint: √(C_s / (I_c + M_s d²)) / 2π = 4.27 Hz (the paper's 4.3)."""
    model, params = preset("gmh")
    d = -(params["z5"] + params["d_face"] - params["z3"])  # shaft joint to head mass centre
    # With the Table 3 club (z4 − z3 = 0.656 m) rather than the fitted z5 of the vector:
    d_table = 1.626 - 0.97
    f = math.sqrt(params["C_s"] / (params["I_c"] + params["M_s"] * d_table**2)) / (2 * math.pi)
    assert f == pytest.approx(4.27, abs=0.01)
    assert d > 0


def test_lampsas_swing_is_slower_than_the_2b_optimum() -> None:
    """Section 2(b)'s point: Lampsas's 'optimal' torques are far from optimal (57.3 vs 65.9 m/s)."""
    lampsas = impact_speed(*preset("lampsas"))
    improved = impact_speed(*preset("lampsas-2b"))
    assert improved > lampsas + 5.0


def test_batch_of_variations_is_one_call() -> None:
    """N parameter sets in one call agree with one-by-one simulation exactly (same arithmetic)."""
    model, params = preset("gw")
    rng = np.random.default_rng(1)
    t_w = rng.uniform(0.0, 0.15, 16)
    batch = simulate_batch(model, {**params, "t_w": t_w}, 16)
    single = [impact_speed(model, {**params, "t_w": float(t)}) for t in t_w]
    np.testing.assert_array_equal(batch.impact_speed, single)
    assert get_model(model).rows(params).shape[0] == 1
