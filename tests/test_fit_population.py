"""A fit that is global by construction, honest about its σ and its residual, on a population of
synthetic golfers (``sim.population``: arm ramps 5–120 ms, t_w 0–60 ms, strengths ±40 %, body
inertias ±25 %, each of the paper's golfers' geometry; 3 mm noise every 10 ms), each fitted from
the default start with his body given, as the service gives it.

Tolerances, with reasons:
- a fit must explain the data at least as well as the truth does (cost at or below the truth's,
  within 1 %: the optimiser's own tolerance), the global-minimum test; and pass the population's
  test (``sim.population.success``): RMS within 1.2× the noise, speed within 0.5 %, strengths
  within 3 % — or, for a strength the fit flags as poorly identified, within 3σ;
- the noise estimate (``sim.noise``) is uncertain by about 13 % on one 10 ms recording, so
  single recordings are checked within 45 % (3.5σ) and the mean of twenty within 6 %.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import replace

import numpy as np
import pytest

from sim.fit import FREE, RANGES, T_POST, Residuals, fit
from sim.fit_quality import MESSAGE
from sim.models import ParameterError
from sim.noise import marker_noise
from sim.population import draw_golfers, success
from sim.presets import preset
from sim.progress import Tracker
from sim.simulate import simulate
from sim.synth import synthesize
from sim.trials import Evaluator, Space

pytestmark = pytest.mark.slow  # a population of fits: tens of seconds

fit_module = importlib.import_module("sim.fit")
NOISE_MM = 3.0
POPULATION = 12
SEED = 3


def truth_cost(params: dict[str, float], rec) -> float:
    ev = Evaluator(
        "shoulder-arm-club", params, Tracker(), t_samples=np.asarray(rec.t), t_post=T_POST
    )
    res = Residuals(ev, rec, 0.0, 10.0)
    space = Space.of(FREE["shoulder-arm-club"], RANGES)
    r = res(space.names, space.vector(params)[None, :])[0]
    return 0.5 * float(r @ r)


def test_population_fits_reach_the_global_minimum():
    """Each fit at the global minimum, passing the population's test, and its impact speed's
    σ an honest one: the truth within 3σ of every fit (over 300 golfers of seed 1 the largest
    was 2.8σ; over 500, 94.0 % lay within 2σ: docs/model.md, "σ"), σ itself between 0.02 and 1 % of
    the speed (it was 0.05-0.3 %)."""
    failures, speeds = [], []
    for i, golfer in enumerate(draw_golfers(POPULATION, SEED)):
        rec = synthesize("shoulder-arm-club", golfer.params, NOISE_MM, seed=1000 * SEED + i)
        result = fit(rec, start=golfer.body())
        true_speed = simulate("shoulder-arm-club", golfer.params).impact_speed
        d = result.to_dict()
        cost_ok = result.cost <= 1.01 * truth_cost(golfer.params, rec)
        if not (cost_ok and success(golfer.params, true_speed, d, sigma_aware=True)):
            failures.append((i, golfer.base, result.rms_residual_mm, result.cost))
        sd = d["impact_speed_sigma"]
        if not (
            sd is not None
            and 2e-4 <= sd / true_speed <= 1e-2
            and abs(result.impact_speed - true_speed) <= 3.0 * sd
        ):
            speeds.append((i, golfer.base, result.impact_speed, true_speed, sd))
    assert not failures
    assert not speeds


def test_fit_held_in_a_wrong_basin_warns(monkeypatch):
    """One start (the default's) and no probe: the local search alone lands this golfer (a 6 ms
    arm ramp, far from the default's 40 ms) in a wrong basin, and the result says so, naming
    where the residual is largest."""
    golfer = draw_golfers(38, 0)[37]
    rec = synthesize("shoulder-arm-club", golfer.params, NOISE_MM, seed=37)
    monkeypatch.setattr(fit_module, "STARTS", 1)
    monkeypatch.setattr(fit_module, "PROBE_TAU_A2", ())
    held = fit(rec, start=golfer.body())
    assert held.rms_residual_mm > 2.0 * NOISE_MM
    assert held.warning is not None and held.warning.message.startswith(MESSAGE)
    assert held.warning.marker in ("wrist", "club")
    assert held.warning.phase in ("early downswing", "mid downswing", "late downswing")
    assert held.warning.t_start < held.warning.t_end
    assert held.to_dict()["warning"]["message"] == held.warning.message
    monkeypatch.undo()
    free = fit(rec, start=golfer.body())
    assert free.warning is None and free.rms_residual_mm < 1.2 * NOISE_MM


def test_fit_cut_short_warns():
    model, params = preset("gw")
    rec = synthesize(model, params, NOISE_MM, seed=2)
    result = fit(rec, model, time_budget=1e-3)
    assert result.stopped_early and result.warning is not None


def test_restarts_search_deeper_and_are_checked():
    model, params = preset("gmh")
    rec = synthesize(model, params, NOISE_MM, seed=1)
    once = fit(rec, model)
    deeper = fit(rec, model, restarts=1)
    assert deeper.cost <= once.cost * (1 + 1e-9)
    assert deeper.n_simulations > once.n_simulations
    assert sum(s["stage"].startswith("global search") for s in deeper.stages) == 2
    for bad in (-1, 21, 1.5):
        with pytest.raises(ParameterError, match="restarts"):
            fit(rec, model, restarts=bad)


def test_marker_noise_from_the_data():
    model, params = preset("gmh")
    clean = synthesize(model, params, 0.0)
    # The rigid distances' own motion at 10 ms: a fraction of a millimetre.
    assert marker_noise(clean) < 0.5e-3
    estimates = [marker_noise(clean.with_noise(NOISE_MM * 1e-3, seed)) for seed in range(20)]
    assert all(abs(e / (NOISE_MM * 1e-3) - 1.0) < 0.45 for e in estimates)
    assert abs(np.mean(estimates) / (NOISE_MM * 1e-3) - 1.0) < 0.06
    # Gaps: a marker unseen in a quarter of its samples changes little.
    noisy = synthesize(model, params, NOISE_MM, seed=4, shoulder=True)
    wrist = noisy.wrist.copy()
    wrist[5:9] = np.nan
    gappy = replace(noisy, wrist=wrist)
    assert abs(marker_noise(gappy) / marker_noise(noisy) - 1.0) < 0.2


def test_held_fits_move_only_what_is_free_and_keep_their_order():
    """sim.multistart.held_fits on a cost whose minimum is known: each row converges to the
    minimum over its free coordinates, its held one exactly where it started, rows in order."""
    from sim.multistart import held_fits

    target = np.array([1.0, -2.0, 0.5])

    def fun(X):
        return (X - target) * np.array([1.0, 3.0, 10.0])

    X0 = np.array([[0.0, 0.0, 0.0], [4.0, 1.0, -1.0], [2.0, 2.0, 2.0]])
    held = np.array([[True, False, False], [False, True, False], [False, False, True]])
    lower, upper, scale = np.full(3, -10.0), np.full(3, 10.0), np.ones(3)
    X, costs, expired = held_fits(fun, X0, lower, upper, scale, held, 30)
    assert not expired
    expected = np.where(held, X0, target)
    # Levenberg–Marquardt on a quadratic converges to rounding in 30 iterations.
    np.testing.assert_allclose(X, expected, atol=1e-9)
    np.testing.assert_array_equal(X[held], X0[held])
    np.testing.assert_allclose(costs, 0.5 * (fun(expected) ** 2).sum(axis=1), rtol=1e-9)


def test_sigma_covers_a_strength_the_curvature_pins_too_tightly(monkeypatch):
    """Golfer 81 of seed 0 (B. J. Hunt's geometry, a 75 ms arm ramp): the arm's cap trades
    with its ramp, and the fit ends with τ_amx 8 % low where the cost rises far more slowly
    than its curvature says.  The curvature's σ alone puts the truth over 10σ away; σ from the
    profile (sim.fit._profile_sigma) puts it within 2σ.  The other strengths, well
    determined, keep their curvature's σ within 10 %."""
    golfer = draw_golfers(82, 0)[81]
    rec = synthesize("shoulder-arm-club", golfer.params, NOISE_MM, seed=81)
    profiled = fit(rec, start=golfer.body())
    monkeypatch.setattr(fit_module, "PROFILED", {})
    curvature = fit(rec, start=golfer.body())
    truth = golfer.params["tau_amx"]
    err = abs(profiled.parameters["tau_amx"] - truth)
    assert err > 0.05 * truth  # the case: the data hold the cap 5 % or more from the truth
    assert abs(curvature.parameters["tau_amx"] - truth) > 10.0 * curvature.uncertainties["tau_amx"]
    assert err <= 2.0 * profiled.uncertainties["tau_amx"]
    for name in ("tau_smx", "tau_wmx"):
        ratio = profiled.uncertainties[name] / curvature.uncertainties[name]
        assert 1.0 <= ratio < 1.1, (name, ratio)


def test_the_profile_follows_a_valley_that_turns(monkeypatch):
    """Golfer 9 of seed 1 (B. J. Hunt's geometry): the fit builds the arm's torque from its late
    slope (τ_a1 at its bound, τ_a2 ≈ 2600 N m/s from t_a ≈ 7 ms) with τ_amx 10 % low, and the
    fit started from the truth ends in the same minimum.  Held at the true cap the rest fits
    again from the truth to Δχ² 0.3, but from the fit's point to Δχ² 99: the profile's held
    fits from x alone stop at the valley's wall and put the truth 9σ away.  Started also from
    the search's other minima near x (sim.fit._near_ends) they follow it: within 2σ."""
    golfer = draw_golfers(10, 1)[9]
    rec = synthesize("shoulder-arm-club", golfer.params, NOISE_MM, seed=1009)
    followed = fit(rec, start=golfer.body())
    # From x alone: neither other minima, nor the valley's starts, nor the probe's rows that
    # keep the build-up and its second round, whose minima widen σ too.
    monkeypatch.setattr(fit_module, "PROFILE_ENDS", 0)
    monkeypatch.setattr(fit_module, "_valley_starts", lambda *args: [])
    monkeypatch.setattr(fit_module, "PROBE_RAMP_DIFFERS", math.inf)
    monkeypatch.setattr(fit_module, "PROBE_ROUNDS", 1)
    walled = fit(rec, start=golfer.body())
    truth = golfer.params["tau_amx"]
    err = abs(followed.parameters["tau_amx"] - truth)
    assert err > 0.05 * truth  # the case: the data hold the cap 5 % or more from the truth
    assert abs(walled.parameters["tau_amx"] - truth) > 5.0 * walled.uncertainties["tau_amx"]
    assert err <= 2.0 * followed.uncertainties["tau_amx"]


def _seed_1(i: int):
    """Golfer i of seed 1 (the 500 of docs/model.md's table), his recording and true speed."""
    golfer = draw_golfers(i + 1, 1)[i]
    rec = synthesize("shoulder-arm-club", golfer.params, NOISE_MM, seed=1000 + i)
    return golfer, rec, simulate("shoulder-arm-club", golfer.params).impact_speed


@pytest.mark.parametrize("i", [357, 447])
def test_the_profile_starts_along_the_valley(monkeypatch, i):
    """Golfers 357 and 447 of seed 1 (B. J. Hunt's geometry): the fit ends where the fit from
    the truth ends, or lower, with τ_amx 7 and 13 % low.  Held at the truth's cap, the rest
    fits again to Δχ² 5.1 and 1.6 from the valley's starts (sim.fit._valley_starts: x with its
    late slope moved to the top, and the law that keeps x's torque history under the held
    cap, sim.arm_torque.same_history), and to 153 and 54 from x.  With them the truth is within
    3σ; from x and the search's other minima alone it was 6.6σ and 4.6σ away."""
    golfer, rec, speed = _seed_1(i)
    along = fit(rec, start=golfer.body())
    monkeypatch.setattr(fit_module, "_valley_starts", lambda *args: [])
    walled = fit(rec, start=golfer.body())
    truth = golfer.params["tau_amx"]
    assert along.cost == pytest.approx(walled.cost, rel=1e-6)  # the same minimum
    assert abs(walled.parameters["tau_amx"] - truth) > 3.0 * walled.uncertainties["tau_amx"]
    assert abs(along.parameters["tau_amx"] - truth) <= 3.0 * along.uncertainties["tau_amx"]
    assert success(golfer.params, speed, along.to_dict(), True, speed_sigma_aware=True)


@pytest.fixture(scope="module")
def golfer_270():
    golfer, rec, speed = _seed_1(270)
    return golfer, rec, speed, fit(rec, start=golfer.body())


def test_the_probe_reaches_the_truths_branch(golfer_270):
    """Golfer 270 of seed 1 (B. J. Hunt's geometry, a 18 ms arm ramp): the search ends on a
    slow ramp (τ_a1 816 N m/s) whose rising slope of 3000 N m/s from the top builds the arms'
    torque instead (cost 850.8).  The first probe keeps that law's branch (692.5), above the
    truth's cost (675.9); probed about in turn, with the rows that keep the arms' rate of
    build-up (sim.arm_torque.build_up), it reaches a fast ramp with a falling slope from
    0.19 s (621.3)."""
    golfer, rec, speed, result = golfer_270
    assert result.cost <= truth_cost(golfer.params, rec)
    assert sum(s["stage"] == "branches" for s in result.stages) == 2
    assert success(golfer.params, speed, result.to_dict(), True, speed_sigma_aware=True)


@pytest.mark.parametrize(
    ("name", "value"),
    [("PROBE_RAMP_DIFFERS", math.inf), ("PROBE_ROUNDS", 1)],
    ids=["rows keeping tau_a1 only", "one probe"],
)
def test_without_either_the_probe_misses_it(golfer_270, monkeypatch, name, value):
    """Each of the two is needed: without the rows that keep the build-up, or with one probe,
    the fit ends at 692.5 with τ_amx 17 % low, beyond 3σ."""
    golfer, rec, speed, _ = golfer_270
    monkeypatch.setattr(fit_module, name, value)
    result = fit(rec, start=golfer.body())
    assert result.cost > 1.01 * truth_cost(golfer.params, rec)
    assert not success(golfer.params, speed, result.to_dict(), True, speed_sigma_aware=True)


def test_the_populations_test_judges_by_sigma_only_when_asked():
    """``success``: RMS within 1.2× the noise, speed within 0.5 %, strengths within 3 %; a
    strength (sigma_aware), or the speed too (speed_sigma_aware), outside its tolerance passes
    within 3σ of the fit's own σ, and never without a σ."""
    truth = {"tau_smx": 200.0, "tau_amx": 150.0, "tau_wmx": 30.0}
    good = {
        "parameters": dict(truth),
        "uncertainties": {"tau_smx": 1.0, "tau_amx": 1.0, "tau_wmx": 0.1},
        "rms_residual_mm": 3.0,
        "impact_speed": 50.0,
        "impact_speed_sigma": 0.1,
    }
    assert success(truth, 50.0, good)
    assert not success(truth, 50.0, {**good, "rms_residual_mm": 3.7})
    arm = {**good, "parameters": {**truth, "tau_amx": 160.0}}  # +6.7 %
    assert not success(truth, 50.0, arm, sigma_aware=True)  # 10σ
    wide = {**arm, "uncertainties": {**good["uncertainties"], "tau_amx": 4.0}}  # 2.5σ
    assert not success(truth, 50.0, wide) and success(truth, 50.0, wide, sigma_aware=True)
    slow = {**good, "impact_speed": 49.72}  # −0.56 %, 2.8σ
    assert not success(truth, 50.0, slow, sigma_aware=True)
    assert success(truth, 50.0, slow, sigma_aware=True, speed_sigma_aware=True)
    unknown = {**slow, "impact_speed_sigma": None}
    assert not success(truth, 50.0, unknown, sigma_aware=True, speed_sigma_aware=True)
    assert not success(truth, 50.0, {**slow, "impact_speed": 49.6}, True, speed_sigma_aware=True)


def test_no_speed_sigma_where_the_speed_leans_on_what_the_data_do_not_determine():
    """Golfer 22 of seed 1: the late torque slopes (τ_s2, τ_a2, t_s, t_a) move no recorded
    point (no σ), yet they move the impact speed: its σ is unknown, not a number that leaves
    them out."""
    golfer = draw_golfers(23, 1)[22]
    rec = synthesize("shoulder-arm-club", golfer.params, NOISE_MM, seed=1022)
    result = fit(rec, start=golfer.body())
    assert any(result.uncertainties[n] is None for n in ("tau_s2", "tau_a2", "t_s", "t_a"))
    assert result.impact_speed_sigma is None
    assert result.to_dict()["impact_speed_sigma"] is None
