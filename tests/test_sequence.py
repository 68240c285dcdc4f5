"""The kinematic sequence: its peaks are the peaks of the stored histories."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sim.optimize import optimize
from sim.presets import preset
from sim.sequence import SequenceError, kinematic_sequence
from sim.simulate import simulate


@pytest.fixture(scope="module")
def stored():
    """G. M. Hunt's near-optimal result as the service stores it: JSON, None for NaN.

    With the shaft-and-head mass centre following his fitted face (``head_follows_face=1``):
    then his fitted arms peak after the club, the out-of-order swing these tests need.  Where
    Table 3 puts it (the default, docs/session.md) his fitted swing peaks in order.
    """
    model, params = preset("gmh")
    params = {**params, "head_follows_face": 1.0}
    return json.loads(json.dumps(optimize(model, params, "paper").to_dict()))


@pytest.mark.parametrize("key", ["baseline_history", "history"])
def test_peaks_are_the_stored_histories_peaks(stored, key):
    h = stored[key]
    seq = kinematic_sequence(h)
    assert [s.name for s in seq.segments] == ["shoulders", "arms", "club"]
    t = np.asarray(h["t"])
    for s, channel in zip(seq.segments, ("omega_shoulders", "omega_arm", "omega_grip")):
        w = np.asarray(h[channel])
        assert s.key == channel
        assert s.peak_omega == w.max()
        assert s.peak_time == t[np.argmax(w)]
        assert np.array_equal(s.omega, w)
    assert seq.order == [s.name for s in sorted(seq.segments, key=lambda s: s.peak_time)]
    times = [s.peak_time for s in seq.segments]
    assert seq.gaps == pytest.approx(np.diff(times).tolist())
    assert seq.proximal_to_distal == bool(np.all(np.diff(times) >= 0))
    print(
        f"\n{key}: "
        + ", ".join(
            f"{s.name} {s.peak_omega:.1f} rad/s at {s.peak_time:.3f} s" for s in seq.segments
        )
    )


def test_fit_and_near_optimal_sequences_differ_as_the_physics_says(stored):
    fit = kinematic_sequence(stored["baseline_history"])
    best = kinematic_sequence(stored["history"])
    # GMH's fitted arms are still speeding up at impact, after the club peaks; the near-optimal
    # timing peaks shoulders, arms and club in turn.
    assert not fit.proximal_to_distal and fit.order[-1] == "arms"
    assert best.proximal_to_distal and best.order == ["shoulders", "arms", "club"]
    assert best.segment("club").peak_omega > fit.segment("club").peak_omega
    assert best.summary() == (
        "Peaks: shoulders at 0.135 s, arms at 0.185 s, club at 0.257 s: in order, from the body "
        "outward."
    )
    late = 1e3 * (fit.segment("arms").peak_time - fit.segment("club").peak_time)
    assert fit.summary().endswith(f"the arms peak after the club, {late:.0f} ms late.")


def test_peak_times_agree_with_a_finely_sampled_swing(stored):
    """The 5 ms history's peaks within one sample of a 0.5 ms history's, their values within
    1 % (a parabola's top between samples is at most ω'' Δt²/8 away)."""
    model, _ = preset("gmh")
    fine = kinematic_sequence(simulate(model, stored["parameters"], sample=0.0005).history)
    coarse = kinematic_sequence(stored["history"])
    for a, b in zip(coarse.segments, fine.segments):
        assert abs(a.peak_time - b.peak_time) <= 0.005 + 1e-9
        assert a.peak_omega == pytest.approx(b.peak_omega, rel=0.01)


def test_arm_club_has_two_segments_and_bad_histories_are_refused():
    model, params = preset("lampsas-2b")
    seq = kinematic_sequence(simulate(model, params, sample=0.005).history)
    assert [s.key for s in seq.segments] == ["omega_arm", "omega_club"]
    d = seq.to_dict()
    assert json.loads(json.dumps(d))["order"] == seq.order
    with pytest.raises(SequenceError, match="at least two segments"):
        kinematic_sequence({"t": [0.0, 0.1], "head_speed": [0.0, 1.0]})
    with pytest.raises(SequenceError, match="no times"):
        kinematic_sequence({"omega_arm": [0.0]})
    with pytest.raises(SequenceError, match="samples"):
        kinematic_sequence({"t": [0.0, 0.1], "omega_arm": [1.0], "omega_club": [1.0, 2.0]})
    # A missing sample (JSON null) is skipped, not taken for a peak.
    s = kinematic_sequence(
        {"t": [0.0, 0.1, 0.2], "omega_arm": [1.0, None, 2.0], "omega_club": [0, 3, 1]}
    )
    assert s.segment("arms").peak_time == 0.2 and s.segment("club").peak_time == 0.1
