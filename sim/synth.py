"""Synthetic swing recordings: a model swing sampled like Cochran & Stobbs's photographs.

The paper's golfers' coordinates (appendix B) are not available, so the honest test of
identification is to simulate a known parameter vector, sample the wrist, club-face centre
(and shoulder joint) every 10 ms as the photographs were, add measurement noise, and ask a
fit to recover the vector (NOTES.md, "Swing data").
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from sim.models import Model, ParameterError, get_model
from sim.recording import Recording
from sim.simulate import sample_times, simulate_batch

#: Cochran & Stobbs's photographs are 10 ms apart.
SAMPLE_INTERVAL = 0.01


def synthesize(
    model: str | Model,
    params: Mapping[str, float],
    noise_mm: float = 3.0,
    seed: int = 0,
    dt: float = SAMPLE_INTERVAL,
    shoulder: bool = False,
) -> Recording:
    """A recording of the model swing: positions at t = 0, dt, 2 dt, … strictly before impact,
    with independent Gaussian noise of ``noise_mm`` (mm) on every coordinate (``seed`` fixes it).

    Like a real recording it ends at the last sample before the ball, so a fit must simulate
    past its own impact.  ``shoulder`` adds the lead shoulder joint to a full swing
    (shoulder-arm-club: the arm-club models have no shoulder to record).  An elementary swing
    records what it has — the shoulder (torso), shoulder and wrist (torso-arms) — up to the
    last sample before its end (shoulders square, hands at the ball line).
    """
    model = get_model(model) if isinstance(model, str) else model
    if shoulder and "shoulders" not in model.bodies:
        raise ParameterError(f"model {model.name!r} has no shoulder joint to record")
    elementary = "head" not in model.markers
    if not (noise_mm >= 0.0 and np.isfinite(noise_mm)):
        raise ParameterError(f"noise {noise_mm!r} mm must be finite and non-negative")
    if not (dt > 0.0 and np.isfinite(dt)):
        raise ParameterError(f"sample interval {dt!r} s must be positive")
    first = simulate_batch(model, params, 1)
    if not first.ok[0]:
        raise ParameterError("the swing never reaches the ball: nothing to record")
    t_impact = float(first.impact_time[0])
    t = sample_times(t_impact, dt)
    t = t[t < t_impact]
    pos = simulate_batch(model, params, 1, t_samples=t).positions()
    clean = Recording(
        t=t,
        wrist=pos["wrist"][0] if "wrist" in pos else None,
        club=pos["head"][0] if "head" in pos else None,
        shoulder=pos["shoulder"][0] if shoulder or elementary else None,
    )
    return clean.with_noise(noise_mm * 1e-3, seed) if noise_mm > 0.0 else clean
