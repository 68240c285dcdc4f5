"""What-if: a fitted swing re-simulated with changed timing, the golfer's strengths held."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.viewer.scene import HISTORY_KEYS, motion_from_history
from sim.models import ParameterError
from sim.presets import preset
from sim.sequence import kinematic_sequence
from sim.simulate import simulate
from sim.whatif import check_changes, sliders, timing_names, what_if

MODEL, PARAMS = preset("gmh")


@pytest.mark.parametrize("t_w", [0.0, 0.05, 0.1215, 0.2])
def test_the_speed_is_what_simulate_gives_for_that_setting(t_w):
    r = what_if(MODEL, PARAMS, {"t_w": t_w})
    direct = simulate(MODEL, {**PARAMS, "t_w": t_w}, sample=0.005)
    # The same integrator on the same numbers: equal, far inside the 0.01 m/s the page shows.
    assert r.impact_speed == pytest.approx(direct.impact_speed, abs=1e-9)
    assert r.impact_time == pytest.approx(direct.impact_time, abs=1e-12)
    # The history ends on the ball: its last sample is the sampled run at the impact instant
    # (interpolated inside an RK4 step, so within micrometres per second of the event's speed).
    assert r.history["head_speed"][-1] == pytest.approx(direct.impact_speed, abs=1e-4)
    assert r.history["t"][-1] == pytest.approx(direct.impact_time, abs=1e-6)


def test_strengths_and_body_are_held_and_the_history_drives_the_3d_view():
    r = what_if(MODEL, PARAMS, {"tau_a1": 2712.0, "t_w": 0.1215})
    for name, value in PARAMS.items():
        if name not in ("tau_a1", "t_w"):
            assert r.parameters[name] == value, name
    assert r.changes == {"tau_a1": 2712.0, "t_w": 0.1215}
    assert set(HISTORY_KEYS) <= set(r.history)
    motion = motion_from_history("what-if", r.history, PARAMS["phi"])
    assert motion.points.shape == (len(r.history["t"]), 5, 3)
    assert r.shoulder_impact is not None and math.isfinite(r.shoulder_impact)
    # The angular speeds come along, so the kinematic-sequence chart follows the slider too.
    seq = kinematic_sequence(r.history)
    assert [s.name for s in seq.segments] == ["shoulders", "arms", "club"]
    d = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    assert d["impact_speed"] == r.impact_speed and d["message"] == ""


def test_no_change_is_the_fit():
    r = what_if(MODEL, PARAMS, {})
    assert r.impact_speed == pytest.approx(simulate(MODEL, PARAMS).impact_speed, abs=1e-9)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"tau_smx": 200.0}, "'tau_smx' is held in a what-if of model 'shoulder-arm-club'"),
        ({"z2": -0.7}, "'z2' is held in a what-if"),
        ({"tau_x": 1.0}, "'tau_x' is not a parameter of model"),
        ({"t_w": math.nan}, "'t_w' = nan is not a finite number"),
        ({"t_w": math.inf}, "'t_w' = inf is not a finite number"),
        ({"t_w": 0.5}, r"'t_w' = 0.5 s is outside \[-0.1, 0.4\] s: wrist release"),
        ({"tau_a1": 50.0}, r"'tau_a1' = 50 N m/s is outside \[100, 100000\]"),
        ({"t_s": "0.2"}, "'t_s' must be a number, got str"),
        ({"t_a": True}, "'t_a' must be a number, got bool"),
    ],
)
def test_rejected_inputs_carry_the_models_message(changes, message):
    with pytest.raises(ParameterError, match=message):
        what_if(MODEL, PARAMS, changes)


def test_a_swing_that_never_reaches_the_ball_is_a_result():
    r = what_if(MODEL, {**PARAMS, "t_max": 0.1}, {"t_w": 0.1})
    assert not r.reached_ball and r.impact_speed is None
    assert "never brings the club to the ball" in r.message


def test_sliders_hold_the_fitted_and_searched_values():
    names = [s.name for s in sliders(MODEL)]
    assert names == list(timing_names(MODEL))
    assert set(names) == {"tau_a1", "t_w", "tau_s2", "tau_a2", "t_s", "t_a"}
    for s in sliders(MODEL):
        assert s.lower <= PARAMS[s.name] <= s.upper
    arm = {s.name: s for s in sliders("arm-club")}
    assert set(arm) == {"tau_a0", "tau_a1", "tau_a2", "t_w"} and arm["tau_a1"].log
    with pytest.raises(ParameterError, match="unknown model"):
        sliders("no-such-model")


@settings(max_examples=60, deadline=None)
@given(
    st.dictionaries(
        st.sampled_from(["t_w", "tau_a1", "tau_s2", "t_s", "tau_a2", "t_a", "tau_smx", "bogus"]),
        st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-(10**6), 10**6)),
        max_size=3,
    )
)
def test_any_input_is_a_result_or_a_parameter_error(changes):
    try:
        checked = check_changes(MODEL, changes)
    except ParameterError:
        return  # the messages are checked above
    r = what_if(MODEL, PARAMS, checked)
    assert r.reached_ball == (r.impact_speed is not None)
    if r.reached_ball:
        assert math.isfinite(r.impact_speed) and r.impact_speed > 0
