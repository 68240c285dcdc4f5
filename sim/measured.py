"""What a capture measured, for the model that is fitted to it and beside what the fit reports.

A capture measures more than marker positions (docs/model.md, "Real swings in the planar
model"): the plane's inclination (so gravity in it is g cos φ), where the club face met the
ball (the ball line y_ball), how the hub moved (the base motion, :mod:`sim.base_motion`), and
the club-head speed and time at impact.  :func:`recording_start` turns the first three into
held parameters of the fit; :func:`compare` sets the last two beside the fitted swing's.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from sim.base_motion import hub_parameters
from sim.recording import Recording
from sim.trials import Space

#: A real swing's freedoms beyond the paper's vector, and where a fit starts them
#: (docs/model.md, "Real swings in the planar model"): the torques' build-up rate λ, the
#: wrists' late braking (the slope τ_w2 after t_w2) and the recorded wrist point's offset from
#: the hinge on the grip (e_wy, e_wz) and on the arm (e_ay, e_az: a marker on the back of the
#: wrist moves with the forearm as the wrist uncocks).
REAL_SWING: dict[str, float] = {
    "lam": 30.0,
    "tau_w2": 0.0,
    "t_w2": 0.2,
    "e_wy": 0.0,
    "e_wz": 0.0,
    "e_ay": 0.0,
    "e_az": 0.0,
}
#: A capture's club-head speed at impact is measured over this long before it (s): the face's
#: central differences at the recorded frames there (sim.capture's ``_impact``).
IMPACT_SPEED_S = 0.015
#: The weight (mm per m/s) of those speeds in a real swing's fit (sim.capture.fit_capture): rows
#: w (v_model − v_capture) beside the markers' mm, so that a 1 % miss of a 40-50 m/s head costs
#: as much as one 10 mm marker error.  The positions alone do not pin the speed of a real swing:
#: fits of near-equal RMS differ in it by up to 12 points (docs/model.md, "Real swings").
SPEED_WEIGHT = 25.0
#: The grid a fit starts them from (sim.fit's "real swing" stage): build-up rates λ (1/s), the
#: wrists' late slope τ_w2 (N m/s) from t_w2 (s), and the shoulders' late slope τ_s2 from t_s
#: (a real torso slows before impact, the paper's golfers' after it) — 72 starts, kept as
#: sim.multistart keeps them: 6 iterations of all, then 20 of the best 3.
REAL_SWING_GRID = {
    "lam": (5.0, 10.0, 30.0),
    "t_w2": (0.15, 0.22),
    "tau_w2": (-2000.0, 0.0, 2000.0),
    "t_s": (0.15, 0.25),
    "tau_s2": (-2000.0, 0.0),
}
REAL_SWING_KEEP = ((6, 12), (20, 3))


def real_swing_starts(space: Space, x: np.ndarray) -> np.ndarray:
    """Starts (k, n) in ``space``: x with every combination of :data:`REAL_SWING_GRID`'s values
    of the parameters the space frees."""
    axes = [
        (space.names.index(name), values)
        for name, values in REAL_SWING_GRID.items()
        if name in space.names
    ]
    starts = []
    for combination in itertools.product(*(values for _, values in axes)):
        y = x.copy()
        for (i, _), value in zip(axes, combination):
            y[i] = value
        starts.append(y)
    out: np.ndarray = np.clip(np.array(starts), space.lower, space.upper)
    return out


def late_speeds(recording: Recording) -> tuple[np.ndarray, np.ndarray]:
    """The samples k of the last :data:`IMPACT_SPEED_S` before the recording's impact whose
    central differences it holds, and the face's speed there over the ground, |c_{k+1} −
    c_{k−1}| / (t_{k+1} − t_{k−1}) (m/s); none without an impact time or a club."""
    c = recording.club
    if recording.impact_time is None or c is None:
        return np.zeros(0, dtype=int), np.zeros(0)
    t = np.asarray(recording.t)
    k = np.arange(1, len(t) - 1)
    k = k[t[k] >= recording.impact_time - IMPACT_SPEED_S]
    v = np.linalg.norm(c[k + 1] - c[k - 1], axis=1) / (t[k + 1] - t[k - 1])
    seen = np.isfinite(v)
    return k[seen], v[seen]


def recording_start(recording: Recording) -> dict[str, float]:
    """The parameters a recording prescribes: ``phi`` and ``y_ball`` when it measured them,
    and the hub's path (``hub_*``) over its samples when its hub moved."""
    out: dict[str, float] = {}
    if recording.phi is not None:
        out["phi"] = recording.phi
    if recording.y_ball is not None:
        out["y_ball"] = recording.y_ball
    if recording.hub is not None:
        seen = np.isfinite(recording.hub).all(axis=1)
        t = recording.t[seen]
        out.update(hub_parameters(recording.t, recording.hub, (float(t[0]), float(t[-1]))))
    return out


@dataclass(frozen=True)
class Comparison:
    """The fitted impact beside the measured one: speeds (m/s) and times (s, the recording's
    clock), and the differences (fitted − measured: %, s); and beside a speed another
    instrument stated (``stated_speed``, at ``stated_time`` or at impact when that is None),
    the fit's head speed at that same instant (``fitted_at_stated``)."""

    measured_speed: float | None
    fitted_speed: float
    measured_time: float | None
    fitted_time: float
    stated_speed: float | None = None
    stated_time: float | None = None
    fitted_at_stated: float | None = None

    @property
    def speed_difference_percent(self) -> float | None:
        if self.measured_speed is None:
            return None
        return 100.0 * (self.fitted_speed / self.measured_speed - 1.0)

    @property
    def time_difference_s(self) -> float | None:
        return None if self.measured_time is None else self.fitted_time - self.measured_time

    @property
    def stated_difference_percent(self) -> float | None:
        if self.stated_speed is None or self.fitted_at_stated is None:
            return None
        return 100.0 * (self.fitted_at_stated / self.stated_speed - 1.0)

    def to_dict(self) -> dict[str, Any]:
        return {
            "measured_speed": self.measured_speed,
            "fitted_speed": self.fitted_speed,
            "speed_difference_percent": self.speed_difference_percent,
            "measured_time": self.measured_time,
            "fitted_time": self.fitted_time,
            "time_difference_s": self.time_difference_s,
            "stated_speed": self.stated_speed,
            "stated_time": self.stated_time,
            "fitted_at_stated": self.fitted_at_stated,
            "stated_difference_percent": self.stated_difference_percent,
        }


def compare(
    recording: Recording,
    impact_speed: float,
    impact_time: float,
    t_top: float,
    speed_at: Callable[[float], float],
) -> Comparison | None:
    """The fit's impact (its speed, and its time ``impact_time`` on the model's clock, which
    starts at ``t_top`` on the recording's) beside what the recording measured, and the fit's
    head speed ``speed_at(t)`` (t on the model's clock) beside a speed stated at an instant;
    None when the recording measured and stated nothing."""
    stated = recording.stated_speed
    if recording.impact_speed is None and recording.impact_time is None and stated is None:
        return None
    at = recording.stated_time
    return Comparison(
        recording.impact_speed,
        float(impact_speed),
        recording.impact_time,
        t_top + impact_time,
        stated_speed=stated,
        stated_time=at,
        fitted_at_stated=None
        if stated is None
        else float(impact_speed if at is None else speed_at(at - t_top)),
    )
