"""Identification on synthetic recordings of the paper's golfers (docs/model.md, "Identification").

Each golfer's best-fit vector is simulated, sampled every 10 ms up to the ball with 3 mm
Gaussian noise (seed 1), and fitted from a start 20 % off in every parameter (alternating
signs).  Tolerances, with reasons:
- RMS residual within 20 % of the 3 mm noise: with ~100 coordinates and 13 parameters the RMS of
  pure noise after fitting is 3 √(91/104) = 2.8 mm ± 0.2 mm; and the fit must reach a cost no
  higher than that of the generating parameters (it then explains the data as well as the truth);
- impact speed within 1 %, and τ_smx, τ_amx, z2, z5, θ_arm0, θ_grip0 within 5 % — or within 3σ
  where the fit itself flags the parameter poorly identified: B. J. Hunt's τ_amx, his arms on
  their stop until late so that it trades against τ_a1, τ_a2, t_a.
"""

from __future__ import annotations

import importlib
import json
import math

import numpy as np
import pytest

from sim.fit import ARM_CLUB_FREE, FD_STEP, FREE, RANGES, T_POST, Residuals, fit, jacobian
from sim.presets import TABLE_3, TABLE_3_COMMON, VECTOR_NAMES, preset
from sim.progress import Cancelled, Tracker
from sim.simulate import simulate
from sim.synth import synthesize
from sim.trials import Evaluator, Space

pytestmark = pytest.mark.slow  # fits and searches: seconds each

NOISE_MM = 3.0
WELL_DETERMINED = ("tau_smx", "tau_amx", "z2", "z5", "theta_arm0", "theta_grip0")


def perturbed(
    params: dict[str, float], names: tuple[str, ...], fraction: float = 0.2
) -> dict[str, float]:
    """Every free parameter off by ±fraction, signs alternating down the vector."""
    out = dict(params)
    for i, name in enumerate(names):
        out[name] = params[name] * (1.0 + fraction * (-1) ** i)
    return out


def truth_cost(model: str, params: dict[str, float], rec, result) -> float:
    ev = Evaluator(model, params, Tracker(), t_samples=np.asarray(rec.t), t_post=T_POST)
    res = Residuals(
        ev, rec, result.shoulder_impact["target"], result.shoulder_impact["weight_mm_per_rad"]
    )
    space = Space.of(FREE[model], RANGES)
    r = res(space.names, space.vector(params)[None, :])[0]
    return 0.5 * float(r @ r)


@pytest.fixture(scope="module")
def golfer_fits():
    out = {}
    for golfer in ("bjh", "gmh", "gw"):
        model, params = preset(golfer)
        rec = synthesize(model, params, noise_mm=NOISE_MM, seed=1)
        out[golfer] = (model, params, rec, fit(rec, model, start=perturbed(params, VECTOR_NAMES)))
    return out


@pytest.mark.parametrize("golfer", ["bjh", "gmh", "gw"])
def test_fit_recovers_golfer(golfer_fits, golfer):
    model, params, rec, result = golfer_fits[golfer]
    print(
        f"\n{golfer}: rms {result.rms_residual_mm:.3f} mm, speed {result.impact_speed:.3f} m/s, "
        f"{result.n_simulations} simulations, {result.wall_time_s:.2f} s"
    )
    for name in VECTOR_NAMES:
        sigma = result.uncertainties[name]
        print(
            f"  {name:12s} true {params[name]:11.4f}  fitted {result.parameters[name]:11.4f}  "
            f"sigma {'-' if sigma is None else f'{sigma:.4g}':>9}"
            f"{'  *' if name in result.poorly_identified else ''}"
        )
    assert abs(result.rms_residual_mm / NOISE_MM - 1.0) < 0.2
    assert result.cost <= truth_cost(model, params, rec, result) * (1 + 1e-6)
    true_speed = simulate(model, params).impact_speed
    assert abs(result.impact_speed / true_speed - 1.0) < 0.01
    for name in WELL_DETERMINED:
        err = abs(result.parameters[name] - params[name])
        if name in result.poorly_identified:
            assert err < 3.0 * result.uncertainties[name], name
        else:
            assert err < 0.05 * abs(params[name]), name
    # The paper's asterisks: switch times after the last sample leave no trace in the data.
    assert "t_s" in result.poorly_identified


def test_fit_result_json(golfer_fits):
    *_, result = golfer_fits["gmh"]
    d = json.loads(json.dumps(result.to_dict()))
    for key in (
        "model",
        "parameters",
        "uncertainties",
        "poorly_identified",
        "rms_residual_mm",
        "residuals_mm",
        "impact_speed",
        "impact_time",
        "history",
        "fitted",
        "n_simulations",
        "wall_time_s",
    ):
        assert key in d, key
    assert set(d["uncertainties"]) == set(VECTOR_NAMES)
    assert len(d["residuals_mm"]["wrist"]) == len(d["residuals_mm"]["t"]) == len(d["fitted"]["t"])
    assert {"tau_s", "tau_a", "tau_w", "head_speed"} <= set(d["history"])
    assert d["stopped_early"] is False


@pytest.mark.parametrize("golfer", ["bjh", "gmh"])
def test_jacobian_smooth_in_starting_angles(golfer):
    """Central differences at two step sizes agree: the stop law is continuous on entry
    (sim.chain.STOP_RAMP), so the starting-angle columns are derivatives, not rounding noise
    from a start 0 ± 1 ulp on the stop.  2 % allows for the
    kinks the torque caps put in the cost, which the larger step averages over."""
    model, params = preset(golfer)
    rec = synthesize(model, params, noise_mm=NOISE_MM, seed=1)
    ev = Evaluator(model, params, Tracker(), t_samples=np.asarray(rec.t), t_post=T_POST)
    res = Residuals(ev, rec, 0.0, 10.0)
    space = Space.of(FREE[model], RANGES)
    x = space.vector(params)
    cols = [space.names.index(n) for n in ("theta_arm0", "theta_grip0", "z2", "z5", "tau_wmx")]
    a = jacobian(res, space.names, x, cols, space, FD_STEP)
    b = jacobian(res, space.names, x, cols, space, 0.1 * FD_STEP)
    rel = np.linalg.norm(a - b, axis=0) / np.linalg.norm(a, axis=0)
    assert (rel < 0.02).all(), rel


def test_shoulder_constraint_influence(golfer_fits):
    """The shoulder-angle target θ_s* moved by ±0.5 rad (29°) barely moves a well-measured fit:
    the markers fix the shoulder angle at impact to ~0.01 rad (figures printed for the report)."""
    model, params, rec, base = golfer_fits["gmh"]
    for target in (-0.5, 0.5):
        r = fit(rec, model, start=base.parameters, shoulder_impact=target)
        dv = 100.0 * (r.impact_speed / base.impact_speed - 1.0)
        moved = {n: 100.0 * (r.parameters[n] / base.parameters[n] - 1.0) for n in WELL_DETERMINED}
        print(
            f"\ntheta_s* = {target:+.1f} rad: speed {dv:+.3f} %, shoulder at impact "
            f"{r.shoulder_impact['fitted']:.4f} rad (base {base.shoulder_impact['fitted']:.4f}), "
            + ", ".join(f"{n} {v:+.2f} %" for n, v in moved.items())
        )
        assert abs(dv) < 0.5
        assert abs(r.shoulder_impact["fitted"] - base.shoulder_impact["fitted"]) < 0.05
        assert all(abs(v) < 1.0 for v in moved.values())


def test_arm_club_flex_fit():
    """Section 2(c): τa0, τa1, τa2, τ_wmx, t_w and Q(1), Q(2) fitted to arm and club angles."""
    truth = {
        **TABLE_3_COMMON,
        **TABLE_3["gmh"],
        "tau_a0": 60.0,
        "tau_a1": 900.0,
        "tau_a2": -500.0,
        "tau_wmx": 25.0,
        "t_w": 0.12,
        "theta_a0": -2.6,
        "theta_w0": -1.9,
    }
    rec = synthesize("arm-club-flex", truth, noise_mm=NOISE_MM, seed=1)
    result = fit(rec, "arm-club-flex", start=perturbed(truth, ARM_CLUB_FREE))
    assert abs(result.rms_residual_mm / NOISE_MM - 1.0) < 0.2
    assert abs(result.impact_speed / simulate("arm-club-flex", truth).impact_speed - 1.0) < 0.01
    for name in ("tau_a0", "tau_wmx", "t_w", "theta_a0", "theta_w0"):
        assert abs(result.parameters[name] / truth[name] - 1.0) < 0.05, name
    assert set(result.uncertainties) == set(ARM_CLUB_FREE)


def test_fit_cancel_budget_progress():
    model, params = preset("gw")
    rec = synthesize(model, params, noise_mm=NOISE_MM, seed=2)
    with pytest.raises(Cancelled):
        fit(rec, model, cancel=lambda: True)
    start = perturbed(params, VECTOR_NAMES)
    # A tenth of the time the whole fit takes here and now: expiry is certain, however
    # fast or loaded the machine.
    whole = fit(rec, model, start=start)
    budget = 0.1 * whole.wall_time_s
    events = []
    result = fit(rec, model, start=start, progress=events.append, time_budget=budget)
    assert result.stopped_early
    # The budget stopped the search part-way: fewer simulations than the whole fit's (an
    # order, not a time, so it holds however loaded the machine).
    assert result.n_simulations < whole.n_simulations
    assert math.isfinite(result.rms_residual_mm)
    fractions = [e.fraction for e in events]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0


def test_simulation_count_is_every_swing_integrated(monkeypatch):
    """n_simulations counts every row the integrator was handed: trials, Jacobians, the result's
    sampled swings."""
    # The module, not the function sim.simulate that shares its name.
    simulate_module = importlib.import_module("sim.simulate")
    model, params = preset("gmh")
    rec = synthesize(model, params, noise_mm=NOISE_MM, seed=1)
    rows = []
    integrate = simulate_module.integrate_batch

    def counting(batch, *args, **kwargs):
        rows.append(batch.shape[0])
        return integrate(batch, *args, **kwargs)

    monkeypatch.setattr(simulate_module, "integrate_batch", counting)
    result = fit(rec, model, start=params, time_budget=1.0)
    assert result.n_simulations == sum(rows) > 0
