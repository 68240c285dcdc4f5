"""The speed landscape: one batch of 64 × 64 swings, its marked optimum against the stored
near-optimal speed, its contours, the shoulder-constraint line and band, JSON-ready."""

from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib.path import Path as MplPath
from scipy.interpolate import RegularGridInterpolator

from sim.landscape import SHOULDER_BAND, speed_landscape
from sim.models import ParameterError
from sim.optimize import optimize
from sim.presets import preset
from sim.simulate import simulate, simulate_batch


@pytest.fixture(scope="module", params=["gmh", "bjh", "gw"])
def golfer(request):
    model, params = preset(request.param)
    opt = optimize(model, params, "paper")
    land = speed_landscape(model, params, opt.parameters, shoulder_bound=opt.shoulder_bound)
    return request.param, model, params, opt, land


def test_marked_optimum_is_the_stored_near_optimal_speed(golfer):
    name, model, params, opt, land = golfer
    best = land.marks["optimum"]
    # The resolution: the spread of the grid's speeds over the cell holding the mark.  It is a
    # real bound here (well under a launch monitor's 0.5 m/s), not a loose one.
    assert 0.0 < best.resolution < 0.5
    print(
        f"\n{name}: landscape optimum {best.speed:.3f} m/s at t_w {best.x:.4f} s, "
        f"tau_a1 {best.y:.0f}; stored {opt.impact_speed:.3f} m/s at {opt.parameters['t_w']:.4f}, "
        f"{opt.parameters['tau_a1']:.0f}; resolution {best.resolution:.3f} m/s"
    )
    assert abs(best.speed - opt.impact_speed) <= best.resolution
    near = land.marks["near_optimal"]
    assert near.speed == pytest.approx(opt.impact_speed, abs=1e-9)
    assert (near.x, near.y) == (opt.parameters["t_w"], opt.parameters["tau_a1"])
    fit = land.marks["fitted"]
    assert fit.speed == pytest.approx(opt.baseline_speed, abs=1e-9)
    assert fit.in_slice  # the paper's free set: only t_w and tau_a1 differ
    # The mark lies on the constraint: re-simulated there, the shoulders end on the held angle
    # (to what a linear interpolation across one cell gives) at the speed the mark says.
    again = simulate(model, {**opt.parameters, "t_w": best.x, "tau_a1": best.y})
    assert abs(again.impact_angles["theta_shoulders"] - opt.shoulder_bound) < 0.01
    assert abs(again.impact_speed - best.speed) <= best.resolution


def test_the_grid_is_one_batch_of_real_swings(golfer):
    _, model, params, opt, land = golfer
    assert land.speed.shape == (64, 64) and land.n_simulations == 64 * 64 + 2
    rng = np.random.default_rng(1)
    j, i = rng.integers(0, 64, 3), rng.integers(0, 64, 3)
    check = simulate_batch(
        model, {**opt.parameters, "t_w": land.x.values[i], "tau_a1": land.y.values[j]}
    )
    assert np.allclose(check.impact_speed, land.speed[j, i], atol=1e-9)
    theta = check.impact_angles()[:, 0] - opt.shoulder_bound
    assert np.allclose(theta, land.shoulder_offset[j, i], atol=1e-9)
    # Both marked swings lie inside the gridded spans.
    for mark in land.marks.values():
        assert land.x.values[0] <= mark.x <= land.x.values[-1]
        assert land.y.values[0] <= mark.y <= land.y.values[-1]
    assert np.allclose(np.diff(np.log(land.y.values)), np.log(land.y.values[1] / land.y.values[0]))


def _bilinear(land, x, y, z):
    """z at (x, y), bilinear on the grid in its own coordinates (log10 for tau_a1)."""
    grid = (np.log10(land.y.values), land.x.values)
    # Path vertices on the grid's edge may sit a rounding error outside it.
    interp = RegularGridInterpolator(grid, z, bounds_error=False, fill_value=None)
    return float(interp((np.log10(y), x)))


def test_contours_constraint_line_and_band(golfer):
    _, _, _, opt, land = golfer
    assert land.contours, "no contour lines"
    for c in land.contours:
        for path in c.paths:
            for x, y in path[:: max(1, len(path) // 10)]:
                assert _bilinear(land, x, y, land.speed) == pytest.approx(c.level, abs=1e-6)
    assert [c.kind for c in land.contours].count("margin") == 1
    assert land.constraint
    for path in land.constraint:
        for x, y in path:
            assert abs(_bilinear(land, x, y, land.shoulder_offset)) < 1e-9
    # The band holds every node within SHOULDER_BAND of the held angle and the marked optimum.
    inside = np.abs(land.shoulder_offset) <= SHOULDER_BAND
    assert inside.any() and not inside.all()
    polygons = [MplPath(np.c_[np.array(p)[:, 0], np.log10(np.array(p)[:, 1])]) for p in land.band]
    best = land.marks["optimum"]
    assert any(poly.contains_point((best.x, np.log10(best.y))) for poly in polygons)
    margin = land.margin
    assert margin["x"][0] <= best.x <= margin["x"][1] and margin["fraction"] == 0.99


def test_landscape_is_json_ready(golfer):
    _, _, _, _, land = golfer
    d = json.loads(json.dumps(land.to_dict(), allow_nan=False))
    assert len(d["speed"]) == 64 and len(d["speed"][0]) == 64
    assert d["x"]["name"] == "t_w" and d["y"]["name"] == "tau_a1" and d["y"]["log"]
    assert set(d["marks"]) == {"fitted", "near_optimal", "optimum"}
    assert d["shoulder_constraint"]["band"] == SHOULDER_BAND


def test_arm_club_landscape_has_no_constraint():
    model, params = preset("lampsas-2b")
    opt = optimize(model, params, "paper")
    land = speed_landscape(model, params, opt.parameters, shape=(32, 40))
    assert land.speed.shape == (32, 40) and land.shoulder_offset is None
    best = land.marks["optimum"]
    assert best.speed == np.nanmax(land.speed)
    assert abs(best.speed - opt.impact_speed) <= best.resolution
    assert "shoulder_constraint" not in land.to_dict()


def test_other_axes_and_bad_requests():
    model, params = preset("gmh")
    land = speed_landscape(model, params, axes=("t_a", "tau_a2"), shape=(8, 8))
    assert land.x.name == "t_a" and not land.y.log and set(land.marks) >= {"fitted"}
    with pytest.raises(ParameterError, match="'tau_smx' is not a timing parameter"):
        speed_landscape(model, params, axes=("tau_smx", "t_w"))
    with pytest.raises(ParameterError, match="two different parameters"):
        speed_landscape(model, params, axes=("t_w", "t_w"))
    with pytest.raises(ParameterError, match="log10"):
        speed_landscape(model, params, spans={"tau_a1": (-1.0, 10.0)})
    with pytest.raises(ParameterError, match="empty"):
        speed_landscape(model, params, spans={"t_w": (0.2, 0.1)})
    with pytest.raises(ParameterError, match="at least 2"):
        speed_landscape(model, params, shape=(1, 64))
