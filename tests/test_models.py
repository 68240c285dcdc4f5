"""Parameters are validated with errors that name the parameter; the models are what they say."""

import math

import numpy as np
import pytest

from sim.models import MODELS, ParameterError, get_model
from sim.presets import PRESETS, preset, standard_man
from sim.simulate import simulate, simulate_batch


@pytest.mark.parametrize(
    "bad, message",
    [
        ({"M_a": -1.0}, "'M_a' = -1"),
        ({"I_c": 0.0}, "'I_c' = 0"),
        ({"z2": math.nan}, "'z2' = nan"),
        ({"phi": 2.0}, "'phi' = 2"),
        ({"C_w": -5.0}, "'C_w' = -5"),
        ({"theta_wlim": -2.0}, "violates its stop 'theta_wlim'"),
        ({"bogus": 1.0}, "unknown parameter 'bogus'"),
    ],
)
def test_invalid_parameters_raise_a_clear_error(bad: dict, message: str) -> None:
    model, params = preset("lampsas")
    with pytest.raises(ParameterError, match=message.replace("(", r"\(")):
        get_model(model).rows({**params, **bad})


def test_batch_error_names_the_set() -> None:
    model, params = preset("gmh")
    masses = np.array([7.35, 7.35, -1.0])
    with pytest.raises(ParameterError, match=r"'M_a' = -1 \(set 2\)"):
        simulate_batch(model, {**params, "M_a": masses}, 3)


def test_missing_parameter_is_named() -> None:
    model, params = preset("bjh")
    del params["tau_smx"]
    with pytest.raises(ParameterError, match="'tau_smx' of model 'shoulder-arm-club' is required"):
        simulate(model, params)


def test_unknown_model_and_preset() -> None:
    with pytest.raises(ParameterError, match="unknown model 'triple'"):
        get_model("triple")
    with pytest.raises(ParameterError, match="unknown preset 'tiger'"):
        preset("tiger")


def test_every_preset_reaches_the_ball_and_starts_on_its_stops() -> None:
    for name in PRESETS:
        model, params = preset(name)
        result = simulate(model, params, sample=0.01)
        assert result.reached_ball, name
        hist = result.history
        # Starting at rest: zero speed at t = 0, and the face passes the ball line at impact.
        # 10 µm: the integrator carries cos θ and sin θ as states and finds impact on them;
        # the history recomputes the face from θ, and the two agree to the RK4 error.
        assert hist["head_speed"][0] == pytest.approx(0.0, abs=1e-12)
        assert hist["head_y"][-1] == pytest.approx(params.get("y_ball", 0.15), abs=1e-5)
        assert hist["t"][-1] == pytest.approx(result.impact_time, abs=1e-12)


def test_head_starts_in_front_and_passes_behind_the_hub() -> None:
    """NOTES.md: the head starts in front, passes behind n0 and comes forward to the ball."""
    for name in ("lampsas", "bjh"):
        result = simulate(*preset(name), sample=0.005)
        y = result.history["head_y"]
        assert y[0] > 0.15 and y.min() < 0.0


def test_shoulder_arm_club_geometry() -> None:
    """Shoulder joint y1 from n0, wrist |z2| from it, face |z5| from the wrist with the shaft straight."""
    model, params = preset("bjh")
    hist = simulate(model, params, sample=0.01).history
    shoulder = np.hypot(hist["shoulder_y"], hist["shoulder_z"])
    arm = np.hypot(hist["wrist_y"] - hist["shoulder_y"], hist["wrist_z"] - hist["shoulder_z"])
    np.testing.assert_allclose(shoulder, params["y1"], atol=1e-12)
    np.testing.assert_allclose(arm, -params["z2"], atol=1e-12)
    club0 = math.hypot(
        hist["head_y"][0] - hist["wrist_y"][0], hist["head_z"][0] - hist["wrist_z"][0]
    )
    assert club0 == pytest.approx(-params["z5"], abs=1e-12)
    # Starting shoulder turn −π/2 puts the left shoulder down the plane from the hub.
    assert hist["shoulder_y"][0] == pytest.approx(0.0, abs=1e-12)
    assert hist["shoulder_z"][0] == pytest.approx(-params["y1"], abs=1e-12)


def test_torque_laws_follow_the_paper() -> None:
    """Section 3 torques: shoulder τ_smx tanh(λt) (+ slope after t_s), arm ramp to τ_amx,
    wrist τ_wmx tanh(λ(t − t_w)); section 2(b): arm ramp capped at 265, wrist 36 tanh."""
    model, params = preset("gmh")
    h = simulate(model, params, sample=0.01).history
    t = h["t"]
    expected_s = np.clip(
        params["tau_smx"] * np.tanh(100 * t) + params["tau_s2"] * np.maximum(t - params["t_s"], 0),
        -185.54,
        185.54,
    )
    np.testing.assert_allclose(h["tau_s"], expected_s, atol=1e-9)
    expected_a = np.clip(np.minimum(params["tau_a1"] * t, params["tau_amx"]), -162.04, 162.04)
    np.testing.assert_allclose(h["tau_a"], expected_a, atol=1e-9)
    np.testing.assert_allclose(
        h["tau_w"], params["tau_wmx"] * np.tanh(100 * (t - params["t_w"])), atol=1e-9
    )
    model, params = preset("lampsas-2b")
    h = simulate(model, params, sample=0.01).history
    np.testing.assert_allclose(h["tau_a"], np.minimum(16236 * h["t"], 265.0), atol=1e-9)
    np.testing.assert_allclose(h["tau_w"], 36 * np.tanh(100 * (h["t"] - 0.14)), atol=1e-9)


def test_wrist_stop_holds_then_releases() -> None:
    """The Lampsas-2b wrist stop carries torque early and unloads at the release time."""
    result = simulate(*preset("lampsas-2b"), sample=0.002)
    h = result.history
    assert h["tau_stop_w"][(h["t"] > 0.01) & (h["t"] < 0.1)].min() > 0.0
    assert np.all(h["tau_stop_w"][h["t"] > result.release_time + 1e-9] == 0.0)
    assert 0.05 < result.release_time < result.impact_time


def test_standard_man_scales_like_bernard_hunt() -> None:
    """Scaled to 1.93 m the standard man's arm is 1.93/1.83 as long, like B. J. Hunt's data."""
    std = standard_man()
    tall = standard_man(1.93, 90.0)
    assert tall["z1"] / std["z1"] == pytest.approx(1.93 / 1.83)
    assert tall["I_a"] / std["I_a"] == pytest.approx((1.93 / 1.83) ** 2)
    heavy = standard_man(1.83, 105.0)
    assert heavy["M_a"] / std["M_a"] == pytest.approx(105 / 90)
    assert simulate("shoulder-arm-club", std).reached_ball
    with pytest.raises(ParameterError, match="height"):
        standard_man(3.0, 90.0)


def test_models_are_registered() -> None:
    assert set(MODELS) == {"arm-club", "arm-club-flex", "shoulder-arm-club", "torso", "torso-arms"}
    from sim.presets import TABLE_3, TABLE_3_COMMON

    flex = {
        **TABLE_3["gmh"],
        **TABLE_3_COMMON,
        "theta_a0": -2.6,
        "theta_w0": -2.0,
        "tau_a0": 0.0,
        "tau_a1": 2000.0,
        "tau_amx": 180.0,
        "tau_wmx": 30.0,
        "t_w": 0.1,
    }
    result = simulate("arm-club-flex", flex, sample=0.01)
    assert result.reached_ball and 30.0 < result.impact_speed < 60.0
    # The flexible shaft really bends: the shaft spring carries torque during the swing.
    assert np.abs(result.history["tau_shaft"]).max() > 1.0
