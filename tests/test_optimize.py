"""Near-optimal swings (sections 2(b), 3(b)) against the paper's figures.

2(b): t_w within 5 ms of 0.140 s (the paper's optimum is sharp in t_w) and an impact speed of
at least 65.5 m/s (the paper's 65.69 less the 0.2 m/s by which a flat optimum along τa1 may be
missed); τa1 is not checked — the optimum is flat along it (NOTES.md).
Golfers: the gains are printed beside the paper's 1.8, 6.5, 3.3 % and must be positive with
the shoulder angle at impact held (to 1e-3 rad) at the matched swing's.
"""

from __future__ import annotations

import json

import pytest

from sim.optimize import optimize
from sim.presets import PAPER_NEAR_OPTIMAL, preset
from sim.progress import Cancelled

PAPER_GAIN = {"bjh": 1.8, "gmh": 6.5, "gw": 3.3}


def test_section_2b():
    model, params = preset("lampsas-2b")
    r = optimize(model, params, "paper")
    print(
        f"\n2(b): t_w {r.parameters['t_w']:.4f} s, tau_a1 {r.parameters['tau_a1']:.0f} N m/s, "
        f"v {r.impact_speed:.3f} m/s (paper 0.140 s, 16236, 65.69)"
    )
    assert abs(r.parameters["t_w"] - 0.140) < 0.005
    assert r.impact_speed >= 65.5


@pytest.mark.parametrize("golfer", ["bjh", "gmh", "gw"])
def test_golfer_gain(golfer):
    model, params = preset(golfer)
    r = optimize(model, params, "paper")
    a1, tw, v = PAPER_NEAR_OPTIMAL[golfer]
    print(
        f"\n{golfer}: tau_a1 {r.parameters['tau_a1']:.0f} (paper {a1:.0f}), t_w "
        f"{r.parameters['t_w']:.4f} (paper {tw}), v {r.impact_speed:.2f} (paper {v}), gain "
        f"{r.gain_percent:.1f} % (paper {PAPER_GAIN[golfer]} %), {r.n_simulations} sims, "
        f"{r.wall_time_s:.2f} s"
    )
    assert r.gain_percent > 0.0
    assert abs(r.shoulder_impact - r.shoulder_bound) < 1e-3
    d = json.loads(json.dumps(r.to_dict()))
    assert {"impact_speed", "gain_percent", "history", "baseline_history", "free"} <= set(d)


def test_timing_set_no_worse_than_paper():
    model, params = preset("gw")
    paper = optimize(model, params, "paper")
    timing = optimize(model, params, "timing")
    assert timing.impact_speed >= paper.impact_speed - 1e-9
    assert abs(timing.shoulder_impact - timing.shoulder_bound) < 1e-3


def test_optimize_cancel_budget_progress():
    model, params = preset("gmh")
    with pytest.raises(Cancelled):
        optimize(model, params, cancel=lambda: True)
    # A tenth of the unhurried search's time: expiry is certain on any machine, and the search
    # cut short has run fewer simulations than the whole one (however slow the machine).
    optimize(model, params, "paper", time_budget=0.0)  # kernels loaded: the time is the search's
    unhurried = optimize(model, params, "timing")
    budget = 0.1 * unhurried.wall_time_s
    events = []
    r = optimize(model, params, "timing", progress=events.append, time_budget=budget)
    assert r.stopped_early, (budget, r.wall_time_s)
    assert r.n_simulations < unhurried.n_simulations
    assert r.impact_speed >= r.baseline_speed - 1e-9
    fractions = [e.fraction for e in events]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0


def test_budget_spent_before_the_first_batch_returns_the_given_swing():
    """A zero budget expires before any trial: the golfer's own swing comes back, stopped early."""
    model, params = preset("gmh")
    r = optimize(model, params, "paper", time_budget=0.0)
    assert r.stopped_early
    assert r.impact_speed == pytest.approx(r.baseline_speed, rel=1e-12)
    assert r.parameters["t_w"] == pytest.approx(params["t_w"])
