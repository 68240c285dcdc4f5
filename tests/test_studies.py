"""Studies: torque factoring against Williams's √ law (figure 16), exact size similarity
(section 4), sensitivities (appendix D); cancel, budget, progress."""

from __future__ import annotations

import json
import math

import pytest

from sim.presets import preset
from sim.progress import Cancelled
from sim.studies import run_study

pytestmark = pytest.mark.slow  # each study runs several searches


def test_factoring_follows_sqrt_law():
    """Speed ∝ √f within 3 % and duration ∝ 1/√f within 5 % over 0.6–1.4: the law is exact
    only for a fixed swing pattern, and re-optimising each factor moves τ_a1 and t_w a little
    (figure 16's points sit off the curves by about this much)."""
    out = run_study("factoring", *preset("gmh"))
    for row in out["rows"]:
        print(
            f"\nf {row['factor']}: v {row['impact_speed']:.2f} ratio {row['speed_ratio']:.4f} "
            f"(sqrt {row['sqrt_factor']:.4f}), duration ratio {row['duration_ratio']:.4f}"
        )
        assert abs(row["speed_ratio"] / math.sqrt(row["factor"]) - 1.0) < 0.03
        assert abs(row["duration_ratio"] * math.sqrt(row["factor"]) - 1.0) < 0.05
    json.dumps(out)


def test_scaling_is_exact():
    out = run_study("scaling", *preset("gw"))
    for row in out["rows"]:
        assert row["speed_ratio"] == pytest.approx(math.sqrt(row["L"]), rel=1e-4)
        assert row["duration_ratio"] == pytest.approx(math.sqrt(row["L"]), rel=1e-3)


def test_sensitivity_elasticities():
    """Strength raises the best speed; a heavier club head lowers it (appendix D's signs)."""
    out = run_study("sensitivity", *preset("gmh"))
    e = {row["parameter"]: row["elasticity"] for row in out["rows"]}
    print("\n" + ", ".join(f"{k} {v:+.3f}" for k, v in e.items()))
    assert e["tau_smx"] > 0 and e["tau_wmx"] > 0
    assert e["M_s"] < 0
    json.dumps(out)


def test_study_cancel_budget_progress():
    model, params = preset("gmh")
    with pytest.raises(Cancelled):
        run_study("factoring", model, params, cancel=lambda: True)
    full = run_study("factoring", model, params)
    assert not full["stopped_early"]
    events = []
    budget = 0.1 * full["wall_time_s"]
    out = run_study("factoring", model, params, progress=events.append, time_budget=budget)
    assert out["stopped_early"]
    # The inner searches get what is left of the budget, and a search cut short by it is no
    # row: the rows there are are the whole study's first ones, to the last digit (the
    # searches are deterministic).
    assert len(out["rows"]) < len(full["rows"])
    for row, whole in zip(out["rows"], full["rows"]):
        assert (row["factor"], row["impact_speed"]) == (whole["factor"], whole["impact_speed"])
    fractions = [e.fraction for e in events]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0
