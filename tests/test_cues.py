"""Coaching cues: every number a sentence prints is the parameter difference it names, and each
change's gain alone is what ``sim.simulate`` gives for that change alone."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from sim.cues import MIN_GAIN, MIN_TIME_CHANGE, arm_build_up, coaching_cues
from sim.models import ParameterError, get_model
from sim.optimize import optimize
from sim.presets import preset
from sim.simulate import simulate

# Printed precisions (sim.cues.seconds / millis / rate): half a unit of the last digit.
S_TOL, MS_TOL, RATE_TOL = 0.0005, 0.5, 0.5


@pytest.fixture(scope="module")
def gmh():
    model, params = preset("gmh")
    return model, params, optimize(model, params, "paper")


def numbers(sentence: str, unit: str) -> list[float]:
    pattern = {"s": r"(-?\d+\.\d{3}) s\b", "ms": r"(\d+) ms\b", "N m/s": r"(\d+) N m/s"}[unit]
    return [float(x) for x in re.findall(pattern, sentence)]


def test_gmh_cues_name_the_parameter_differences(gmh):
    model, params, opt = gmh
    c = coaching_cues(model, params, opt.parameters)
    by_key = {cue.key: cue for cue in c.cues}
    assert set(by_key) == {"arm_build_up", "wrist_release"}
    p0, p1 = params, opt.parameters

    build = by_key["arm_build_up"]
    (fig,) = build.figures
    # T_a = τ_amx / τ_a1, the fit's strength held.
    assert fig.now == pytest.approx(p0["tau_amx"] / p0["tau_a1"], rel=1e-12)
    assert fig.target == pytest.approx(p0["tau_amx"] / p1["tau_a1"], rel=1e-12)
    target, now = numbers(build.sentence, "s")
    assert abs(target - fig.target) <= S_TOL and abs(now - fig.now) <= S_TOL
    assert build.sentence.startswith("Build arm torque over")
    assert "hold the arms back" in build.sentence  # GMH's optimum builds the arms slower

    wrist = by_key["wrist_release"]
    (fig,) = wrist.figures
    assert (fig.now, fig.target) == (p0["t_w"], p1["t_w"])
    (at,) = numbers(wrist.sentence, "s")
    (later,) = numbers(wrist.sentence, "ms")
    assert abs(at - p1["t_w"]) <= S_TOL
    assert abs(later - 1e3 * (p1["t_w"] - p0["t_w"])) <= MS_TOL
    assert "later than now" in wrist.sentence

    print(f"\n{c.summary}")
    for cue in c.cues:
        print(
            f"  {cue.sentence}  alone {cue.alone.gain:+.2f} m/s, in the whole {cue.in_whole:+.2f}"
        )


def test_gain_alone_is_the_change_alone_simulated(gmh):
    model, params, opt = gmh
    c = coaching_cues(model, params, opt.parameters)
    base = simulate(model, params)
    assert c.speed_now == pytest.approx(base.impact_speed, abs=1e-9)
    assert c.speed_target == pytest.approx(opt.impact_speed, abs=1e-9)
    for cue in c.cues:
        changed = {n: opt.parameters[n] for n in cue.parameters}
        alone = simulate(model, {**params, **changed})
        # The batch and the one-swing call run the same integrator on the same numbers.
        assert cue.alone.impact_speed == pytest.approx(alone.impact_speed, abs=1e-9)
        assert cue.alone.gain == pytest.approx(alone.impact_speed - base.impact_speed, abs=1e-9)
        offset = alone.impact_angles["theta_shoulders"] - base.impact_angles["theta_shoulders"]
        assert cue.alone.shoulder_offset == pytest.approx(offset, abs=1e-9)
        without = simulate(model, {**opt.parameters, **{n: params[n] for n in cue.parameters}})
        assert cue.in_whole == pytest.approx(opt.impact_speed - without.impact_speed, abs=1e-9)
    gains = [cue.alone.gain for cue in c.cues]
    assert gains == sorted(gains, reverse=True)  # biggest gain alone first
    # Alone, GMH's slower arm build-up turns the shoulders well past the held angle: said so.
    build = next(cue for cue in c.cues if cue.key == "arm_build_up")
    assert any("further round at impact" in n for n in build.notes)


def test_late_slope_sentences_carry_their_numbers():
    model, params = preset("gmh")
    # A target that eases off the shoulders from 0.180 s and adds to the arms from 0.010 s.
    target = {**params, "tau_s2": -900.0, "t_s": 0.18, "tau_a2": 2000.0, "t_a": 0.01}
    c = coaching_cues(model, params, target)
    by_key = {cue.key: cue for cue in c.cues}
    shoulder = by_key["shoulder_late"]
    # GMH's fitted τ_s2 = 35.3 acts after 0.328 s, after impact: it does nothing now.
    assert shoulder.sentence.startswith("Ease off the shoulders from 0.180 s")
    assert "now there is no such change before impact" in shoulder.sentence
    (at,) = numbers(shoulder.sentence, "s")
    (slope,) = numbers(shoulder.sentence, "N m/s")
    start_fig, slope_fig = shoulder.figures
    assert (start_fig.name, start_fig.now, start_fig.target) == ("t_s", params["t_s"], 0.18)
    assert (slope_fig.name, slope_fig.now, slope_fig.target) == ("tau_s2", params["tau_s2"], -900)
    assert abs(at - 0.18) <= S_TOL and abs(slope - 900.0) <= RATE_TOL

    arms = by_key["arm_late"]
    # GMH builds arm torque over 0.040 s; from 0.010 s the slope still raises it.
    assert params["tau_amx"] / params["tau_a1"] > 0.01
    assert arms.sentence.startswith("Add to the arms from 0.010 s")
    (slope,) = numbers(arms.sentence, "N m/s")
    assert abs(slope - 2000.0) <= RATE_TOL

    # Both faded, at different times: the sentence names the two of each.
    now = {**params, "tau_s2": -400.0, "t_s": 0.15}
    c2 = coaching_cues(model, now, target)
    cue = next(cue for cue in c2.cues if cue.key == "shoulder_late")
    assert cue.sentence == (
        "Ease off the shoulders from 0.180 s instead of 0.150 s: let their torque fall at "
        "900 N m/s instead of falling at 400 N m/s."
    )


def test_small_or_worthless_changes_are_not_told(gmh):
    model, params, opt = gmh
    # A wrist release 2 ms later is below what a coach can ask for.
    nudge = {**params, "t_w": params["t_w"] + 0.5 * MIN_TIME_CHANGE}
    assert coaching_cues(model, params, nudge).cues == ()
    c = coaching_cues(model, params, params)
    assert c.cues == () and "already near its best" in c.summary
    assert set(c.unchanged) == {"tau_a1", "t_w", "tau_s2", "t_s", "tau_a2", "t_a"}
    # A positive shoulder slope on a torque already at its maximum changes nothing: no cue.
    capped = {**params, "tau_s2": 500.0, "t_s": 0.1}
    assert [cue.key for cue in coaching_cues(model, params, capped).cues] == []
    for cue in coaching_cues(model, params, opt.parameters).cues:
        assert abs(cue.alone.gain) >= MIN_GAIN or abs(cue.in_whole) >= MIN_GAIN


def test_uncertain_changes_are_hints(gmh):
    model, params, opt = gmh
    dt = opt.parameters["t_w"] - params["t_w"]
    sigmas = {"t_w": dt, "tau_a1": 1.0, "tau_amx": 0.1}
    c = coaching_cues(model, params, opt.parameters, sigmas)
    wrist = next(cue for cue in c.cues if cue.key == "wrist_release")
    assert wrist.hint and wrist.figures[0].sigma == dt
    assert f"±{1e3 * dt:.0f} ms" in wrist.notes[-1]
    build = next(cue for cue in c.cues if cue.key == "arm_build_up")
    assert not build.hint
    # σ_T of T = τ_amx/τ_a1 to first order.
    t = params["tau_amx"] / params["tau_a1"]
    expected = t * math.hypot(0.1 / params["tau_amx"], 1.0 / params["tau_a1"])
    assert build.figures[0].sigma == pytest.approx(expected, rel=1e-5)
    undetermined = coaching_cues(model, params, opt.parameters, {"t_w": None})
    wrist = next(cue for cue in undetermined.cues if cue.key == "wrist_release")
    assert wrist.hint and "does not pin" in wrist.notes[-1]


def test_arm_club_build_up_is_the_polynomial_root():
    model, params = preset("lampsas-2b")
    # Section 2(b)'s optimum is flat along τa1 (a change worth < MIN_GAIN): a slower ramp and a
    # quadratic term make a change worth telling.
    target = {**params, "tau_a1": 3000.0, "tau_a2": 2.0e4}
    c = coaching_cues(model, params, target)
    m = get_model(model)
    build = next(cue for cue in c.cues if cue.key == "arm_build_up")
    assert build.sentence == (
        f"Build arm torque over {build.figures[0].target:.3f} s instead of "
        f"{build.figures[0].now:.3f} s: let the arms gather speed more gradually."
    )
    (fig,) = build.figures
    for p, value in ((params, fig.now), (target, fig.target)):
        c0, c1, c2 = (p.get(k, 0.0) for k in ("tau_a0", "tau_a1", "tau_a2"))
        assert c0 + c1 * value + c2 * value**2 == pytest.approx(p["tau_amx"], rel=1e-9)
        assert value == arm_build_up(m, p)
    assert build.alone.shoulder_offset is None  # no shoulders in this model
    ts = np.linspace(0.0, fig.now, 50, endpoint=False)
    assert (params.get("tau_a0", 0.0) + params["tau_a1"] * ts < params["tau_amx"]).all()


def test_coaching_is_json_ready_and_rejects_a_swing_that_misses(gmh):
    model, params, opt = gmh
    d = json.loads(json.dumps(coaching_cues(model, params, opt.parameters).to_dict()))
    assert d["cues"][0]["figures"][0]["difference"] == pytest.approx(
        d["cues"][0]["figures"][0]["target"] - d["cues"][0]["figures"][0]["now"]
    )
    assert d["gain"] == pytest.approx(opt.impact_speed - opt.baseline_speed, abs=1e-9)
    with pytest.raises(ParameterError, match="fitted swing never reaches the ball"):
        coaching_cues(model, {**params, "t_max": 0.05}, opt.parameters)
    with pytest.raises(ParameterError, match="unknown parameter 'tau_x'"):
        coaching_cues(model, params, {**opt.parameters, "tau_x": 1.0})
