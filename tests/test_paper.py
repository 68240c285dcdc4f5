"""The paper's figures, reproduced by the simulation core (each tolerance says why)."""

import math

import numpy as np
import pytest

from sim.chain import G_Q0
from sim.integrate import integrate_batch
from sim.models import get_model
from sim.presets import PAPER_IMPACT_SPEED, TABLE_3, TABLE_3_COMMON, preset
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
    """Table 1's own geometry (l = z4 − z2 = 1.009 m): 0.852 and 1.135 rad; its I_e with the
    corrected formula is the printed 1.525 when l is the printed 1.106 (docs/model.md,
    "Printing corrections")."""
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
    """τa0 = 0, τa1 = 16 236, t_w = 0.14 give 65.69 m/s within 0.5 % (we get 65.87, +0.27 %: the
    paper does not give every detail of its impact event, docs/model.md, "Torque laws")."""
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

    ±4 %: the paper leaves those choices open and the speed moves 5–15 % with the grip mass
    centre alone (docs/model.md, "Open modelling choices"); B. J. Hunt is the furthest, +3.6 %.
    """
    model, params = preset(golfer)
    assert impact_speed(model, params) == pytest.approx(PAPER_IMPACT_SPEED[golfer], rel=0.04)


def shaft_frequency(model: str, params: dict, held: tuple[str, ...]) -> float:
    """The shaft joint's free vibration in the model itself (Hz): the bodies ``held`` made
    immovable (inertia 10⁹ kg m²), no gravity, drag, damping or ball, the shaft bent 0.05 rad
    at t = 0; the frequency from the upward zero crossings of q_shaft over 1.2 s."""
    still = {
        **params,
        **dict.fromkeys(held, 1e9),
        "D_s": 0.0,
        "C_d": 0.0,
        "phi": math.pi / 2,
        "y_ball": 50.0,
        "t_max": 1.2,
    }
    m = get_model(model)
    rows = m.rows(still)
    shaft = m.joints.index("shaft")
    rows[:, G_Q0 + shaft] = 0.05
    t = np.arange(0.0, 1.2, 1e-3)
    _, _, states = integrate_batch(rows, STEP, t)
    q = states[0, :, shaft] - states[0, :, shaft - 1]
    up = np.flatnonzero((q[:-1] < 0.0) & (q[1:] >= 0.0))
    crossings = t[up] - q[up] * (t[up + 1] - t[up]) / (q[up + 1] - q[up])
    assert len(crossings) >= 4
    return float(1.0 / np.mean(np.diff(crossings)))


def test_shaft_frequency_is_4_3_hz() -> None:
    """Table 3's club on its shaft joint vibrates at 4.27 Hz in the model (the paper's 4.3, to
    the 0.05 Hz its rounding allows), and at the closed form √(C_s/(I_c + M_s d²))/2π, d the
    shaft joint to head mass centre, for Table 3's club and for G. M. Hunt's under both readings
    of his fitted z5 (1e-4: zero crossings interpolated between 1 ms samples)."""
    table3 = {
        **TABLE_3["gmh"],
        **TABLE_3_COMMON,
        "theta_a0": -2.6,
        "theta_w0": -2.0,
        "tau_wmx": 0.0,
        "t_w": 0.0,
    }
    f = shaft_frequency("arm-club-flex", table3, ("I_a", "I_g"))
    assert f == pytest.approx(4.3, abs=0.05)
    d = table3["z4"] - table3["z3"]
    closed = math.sqrt(table3["C_s"] / (table3["I_c"] + table3["M_s"] * d**2)) / (2 * math.pi)
    assert f == pytest.approx(closed, rel=1e-4)

    model, gmh = preset("gmh")
    held = ("I_s", "I_a", "I_g")

    def closed_form(d: float) -> float:
        return math.sqrt(gmh["C_s"] / (gmh["I_c"] + gmh["M_s"] * d**2)) / (2 * math.pi)

    # His club's head where Table 3 puts it (the default reading): Table 3's frequency again.
    preset_f = shaft_frequency(model, gmh, held)
    assert preset_f == pytest.approx(closed_form(gmh["z3"] - gmh["z4"]), rel=1e-4)
    assert preset_f == pytest.approx(f, rel=1e-3)
    # The head following his fitted, shorter club's face: a stiffer-feeling shaft.
    follows = shaft_frequency(model, {**gmh, "head_follows_face": 1.0}, held)
    assert follows == pytest.approx(closed_form(gmh["z3"] - (gmh["z5"] + gmh["d_face"])), rel=1e-4)
    assert follows > preset_f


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


GOLFERS = ("bjh", "gmh", "gw")


def _z1_from_n0(golfer: str, p: dict) -> dict:
    return {**p, "z1": p["z1"] - p["y1"]}


def _absolute_angles(golfer: str, p: dict) -> dict:
    arm, grip = p["theta_arm0"], p["theta_grip0"]
    return {**p, "theta_arm0": arm + math.pi / 2, "theta_grip0": grip - arm}


def _no_slopes(golfer: str, p: dict) -> dict:
    return {**p, "tau_s2": 0.0, "tau_a2": 0.0}


@pytest.mark.parametrize(
    "change, percent",
    [
        ({"z_g": 0.06}, (-6.0, -6.7, -5.1)),
        ({"z_g": 0.12}, (-14.6, -14.7, -11.3)),
        ({"theta_s0": -2.0}, (1.2, -3.2, 0.9)),
        ({"theta_s0": -1.3}, (-2.7, -0.4, -2.7)),
        ({"theta_s0": -1.0}, (-7.7, -2.9, -7.2)),
        (_z1_from_n0, (1.4, 6.0, 9.4)),
        ({"head_follows_face": 1.0}, (0.2, 0.2, 0.1)),
        ({"C_sa": 1000.0}, (0.7, 2.7, 2.2)),
        ({"C_sa": 20000.0}, (0.1, 0.6, 0.2)),
        ({"y_ball": 0.0}, (-0.6, 0.1, -0.5)),
        ({"y_ball": 0.3}, (0.4, -0.3, 0.4)),
        ({"C_d": 0.0}, (0.7, 0.8, 0.8)),
        ({"lam": 50.0}, (-1.7, 1.4, 0.7)),
        ({"lam": 200.0}, (-0.3, -0.8, -0.3)),
        ({"D_sa": 0.0}, (-0.1, -0.4, -0.1)),
        ({"D_w": 0.0}, (-0.4, -0.0, -0.0)),
        (_absolute_angles, (-49.3, -36.5, -41.2)),
        (_no_slopes, (-0.3, 0.0, 0.0)),
    ],
    ids=lambda v: v.__name__.strip("_") if callable(v) else str(v),
)
def test_open_choices_move_the_speed_as_docs_model_says(change, percent) -> None:
    """The figures of docs/model.md ("Open modelling choices", "Best-fit vectors"), printed to
    0.1 %: each within 0.05 percentage point, so a changed model or a stale page fails."""
    for golfer, expected in zip(GOLFERS, percent):
        model, params = preset(golfer)
        varied = change(golfer, params) if callable(change) else {**params, **change}
        moved = 100.0 * (impact_speed(model, varied) / impact_speed(model, params) - 1.0)
        assert moved == pytest.approx(expected, abs=0.05 + 1e-9), golfer
