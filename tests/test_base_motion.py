"""A moving hub (docs/model.md, "A moving hub"): its prescribed path in the plane enters the
chain's equations as the base's inertial force, and the rest of the code follows it.

Tolerances, with reasons:
- a fixed hub written as a hub path of zeros gives the paper's swing bit for bit: the hub's
  terms add exact zeros (the chain's docstring);
- the batch integrator against DOP853 at rtol 1e-10: 0.01 m/s, as for the presets
  (tests/test_dynamics.py);
- the energy ledger balances to 1e-6 of the work done, as for the presets: the integration
  error is ~1e-10;
- equivalences of the frame (a hub moving steadily changes nothing in the hub's frame; one
  accelerating upward is stronger gravity): angles within 1e-7 rad, the RK4 error of the same
  equations written two ways (the zero acceleration of a straight spline is exact only to
  rounding);
- a fit of a recording made with the hub's path recovers the strengths within 5 % and the
  speed within 1 % (the paper's golfers' identification, docs/model.md), and without the path
  it does not (the inertial force is then put down to the torques).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from sim.base_motion import hub_parameters
from sim.chain import HUB_POINTS, hub_track
from sim.fit import fit
from sim.models import get_model
from sim.presets import preset
from sim.recording import Recording
from sim.reference import reference_swing
from sim.simulate import simulate, simulate_batch

#: A hub that shifts 8 cm toward the target and 4 cm up the plane over the downswing.
T = np.linspace(-0.05, 0.4, 300)


def _shift(t: np.ndarray) -> np.ndarray:
    ease = np.clip(t / 0.25, 0.0, 1.0)
    ease = ease * ease * (3.0 - 2.0 * ease)
    return np.column_stack([0.08 * ease, 0.04 * ease])


PATH = hub_parameters(T, _shift(T), (T[0], T[-1]))


def _still() -> dict[str, float]:
    return {**PATH, **{f"hub_{a}{k}": 0.0 for a in "yz" for k in range(HUB_POINTS)}}


def test_a_still_hub_path_is_the_fixed_hub_bit_for_bit():
    for name in ("gmh", "bjh", "lampsas-2b"):
        model, params = preset(name)
        plain = simulate(model, params, sample=0.01)
        still = simulate(model, {**params, **_still()}, sample=0.01)
        assert still.impact_speed == plain.impact_speed
        assert still.impact_time == plain.impact_time
        assert np.array_equal(still.history["head_y"], plain.history["head_y"])


def test_the_recorded_hubs_offset_moves_the_swing_whole():
    """hub_ez e: n0 follows the recorded path less e, so every point sits e lower and the
    swing is the same (angles and speeds to rounding, 1e-12: the control points less e are
    the same spline less e, its acceleration unchanged)."""
    model, params = preset("gmh")
    plain = simulate(model, {**params, **PATH}, sample=0.01)
    lifted = simulate(model, {**params, **PATH, "hub_ez": 0.02}, sample=0.01)
    assert lifted.impact_time == pytest.approx(plain.impact_time, abs=1e-12)
    assert lifted.impact_speed == pytest.approx(plain.impact_speed, abs=1e-12)
    for name in ("theta_shoulders", "theta_arm", "theta_grip", "head_y", "wrist_y"):
        assert np.allclose(lifted.history[name], plain.history[name], rtol=0, atol=1e-12), name
    for name in ("head_z", "wrist_z", "shoulder_z"):
        moved = np.asarray(lifted.history[name]) - np.asarray(plain.history[name])
        assert np.allclose(moved, -0.02, rtol=0, atol=1e-12), name


def test_the_spline_follows_a_smooth_path_and_stills_a_noisy_one():
    rows = get_model("shoulder-arm-club").rows({**preset("gmh")[1], **PATH})
    along = hub_track(rows, T)[0, :, :2]
    assert np.abs(along - _shift(T)).max() < 5e-4
    # A hub that only shakes with its markers' 2 mm noise comes out still: accelerations of
    # noise differentiated twice would be tens of m/s².
    rng = np.random.default_rng(0)
    noisy = rng.normal(0.0, 0.002, (120, 2))
    t = np.linspace(0.0, 0.25, 120)
    still = hub_parameters(t, noisy, (0.0, 0.25))
    rows = get_model("shoulder-arm-club").rows({**preset("gmh")[1], **still})
    tt = np.linspace(0.0, 0.25, 200)
    v = hub_track(rows, tt)[0, :, 2:]
    acceleration = np.gradient(v, tt, axis=0)
    assert np.abs(acceleration).max() < 0.5


@pytest.mark.parametrize("name", ["gmh", "bjh", "gw"])
def test_batch_matches_the_reference_and_the_ledger_balances(name):
    model, params = preset(name)
    params = {**params, **PATH, "C_d": 0.4}
    row = get_model(model).rows(params)[0]
    ref = reference_swing(row)
    batch = simulate_batch(model, params, 1)
    assert batch.impact_speed[0] == pytest.approx(ref.impact_speed, abs=0.01)
    balance = (
        ref.work_driving + ref.work_base - ref.dissipated - ref.delta_kinetic - ref.delta_potential
    )
    assert abs(balance) < 1e-6 * ref.work_driving
    assert abs(ref.work_base) > 1.0  # the hub really works on the chain


def _angles(params: dict[str, float], t: np.ndarray) -> np.ndarray:
    return simulate_batch("shoulder-arm-club", params, 1, t_samples=t).states[0, :, :4]


def test_a_steadily_moving_hub_changes_nothing_in_its_frame():
    """Galilean invariance: a hub at constant velocity leaves the angles as they were, and
    the positions the fixed hub's plus its path (without drag: the air does not move with the
    hub)."""
    params = {**preset("gmh")[1], "C_d": 0.0}
    t = np.linspace(0.0, 0.2, 41)
    steady = hub_parameters(T, np.column_stack([0.3 * T, -0.1 * T]), (T[0], T[-1]))
    np.testing.assert_allclose(_angles({**params, **steady}, t), _angles(params, t), atol=1e-7)
    moving = simulate_batch("shoulder-arm-club", {**params, **steady}, 1, t_samples=t)
    fixed = simulate_batch("shoulder-arm-club", params, 1, t_samples=t)
    np.testing.assert_allclose(
        moving.positions()["head"][0] - fixed.positions()["head"][0],
        np.column_stack([0.3 * t, -0.1 * t]),
        atol=1e-6,
    )


def test_a_hub_accelerating_up_the_plane_is_stronger_gravity():
    """The equivalence principle: the hub accelerating at a up the plane is gravity g cos φ + a
    in the plane, for the fixed hub (without drag, which sees the hub's speed)."""
    params = {**preset("gmh")[1], "C_d": 0.0}
    a = 3.0
    up = hub_parameters(T, np.column_stack([0 * T, 0.5 * a * T**2]), (T[0], T[-1]))
    g = params.get("g", 9.81)
    phi = params["phi"]
    heavier = {**params, "g": g + a / np.cos(phi)}
    t = np.linspace(0.0, 0.2, 41)
    np.testing.assert_allclose(_angles({**params, **up}, t), _angles(heavier, t), atol=1e-7)


def test_a_fit_with_the_hub_path_recovers_the_golfer():
    model, params = preset("gmh")
    truth = {**params, **PATH}
    swing = simulate(model, truth)
    t = np.arange(0.0, swing.impact_time, 0.01)
    batch = simulate_batch(model, truth, 1, t_samples=t)
    pos = batch.positions()
    hub = hub_track(batch.rows, t)[0, :, :2]
    recording = Recording(t=t, wrist=pos["wrist"][0], club=pos["head"][0], hub=hub).with_noise(
        0.003, seed=4
    )
    moved = fit(recording, model)
    for name in ("tau_smx", "tau_amx", "tau_wmx"):
        assert moved.parameters[name] == pytest.approx(params[name], rel=0.05), name
    assert moved.impact_speed == pytest.approx(swing.impact_speed, rel=0.01)
    # Without the hub's path the fit must put its inertial force down to the torques.
    fixed = fit(dataclasses.replace(recording, hub=None), model)
    assert fixed.cost > 2.0 * moved.cost
