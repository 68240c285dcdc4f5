"""The kinematic sequence: angular speeds of shoulders, arms and club, and when each peaks.

The chart coaches know from 3-D capture systems.  An efficient downswing peaks from the body
outward — shoulders, then arms, then club — each segment braking as the next speeds up.  The
speeds are the absolute angular velocities ω of the model's bodies in the swing plane
(``omega_<body>`` of a History, rad/s, positive in the downswing sense), read from the histories
``sim.simulate`` already produces, so nothing is re-simulated.  The club is the grip body (the
club above the shaft's flex point, which the hands hold and a capture system's shaft markers
follow); the head segment below the flex point adds the shaft's 4 Hz wobble and is left out.
The rigid club of the arm-club model is its ``club`` body.

Peaks are the largest sampled ω up to the end of the history (impact for a stored fit or
near-optimal swing), so they are exactly the peaks of the stored arrays; their times are good
to the history's sampling step (5 ms for stored results).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

#: Segments in proximal-to-distal order: (display name, History keys to try, first found).
SEGMENTS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("shoulders", ("omega_shoulders",)),
    ("arms", ("omega_arm",)),
    ("club", ("omega_grip", "omega_club")),
)


class SequenceError(ValueError):
    """A History lacks the angular speeds a kinematic sequence needs."""


@dataclass(frozen=True)
class SegmentSpeed:
    """One segment's angular speed ω(t) (rad/s) and its peak."""

    name: str
    key: str
    omega: np.ndarray
    peak_index: int
    peak_time: float
    peak_omega: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "key": self.key,
            "omega": [round(float(w), 7) for w in self.omega],
            "peak_time": self.peak_time,
            "peak_omega": self.peak_omega,
        }


@dataclass(frozen=True)
class KinematicSequence:
    """The segments' speeds on common times ``t`` (s), in proximal-to-distal order."""

    t: np.ndarray
    segments: tuple[SegmentSpeed, ...]

    @property
    def order(self) -> list[str]:
        """Segment names in the order their speeds peak (ties keep the body order)."""
        return [s.name for s in sorted(self.segments, key=lambda s: s.peak_time)]

    @property
    def proximal_to_distal(self) -> bool:
        """True when each segment peaks no earlier than the one inside it."""
        times = [s.peak_time for s in self.segments]
        return all(a <= b for a, b in pairwise(times))

    @property
    def gaps(self) -> list[float]:
        """Time from each segment's peak to the next outer segment's (s; negative: too early)."""
        times = [s.peak_time for s in self.segments]
        return [b - a for a, b in pairwise(times)]

    def summary(self) -> str:
        """One plain sentence: when each segment peaks, and whether in order from the body out
        (times to the millisecond, s)."""
        peaks = ", ".join(f"{s.name} at {s.peak_time:.3f} s" for s in self.segments)
        if self.proximal_to_distal:
            return f"Peaks: {peaks}: in order, from the body outward."
        late = [
            (inner, outer)
            for inner, outer in pairwise(self.segments)
            if outer.peak_time < inner.peak_time
        ]
        inner, outer = late[0]
        return (
            f"Peaks: {peaks}: the {inner.name} peak after the {outer.name}, "
            f"{1e3 * (inner.peak_time - outer.peak_time):.0f} ms late."
        )

    def segment(self, name: str) -> SegmentSpeed:
        for s in self.segments:
            if s.name == name:
                return s
        raise KeyError(name)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "t": [round(float(x), 7) for x in self.t],
            "segments": [s.to_dict() for s in self.segments],
            "order": self.order,
            "proximal_to_distal": self.proximal_to_distal,
            "gaps": self.gaps,
            "summary": self.summary(),
        }


def _array(values: ArrayLike | Sequence[float | None]) -> np.ndarray:
    """A History channel as floats, a None sample (JSON's NaN) as NaN."""
    return np.array(values, dtype=float)


def kinematic_sequence(history: Mapping[str, Any]) -> KinematicSequence:
    """The kinematic sequence of one History (docs/sim-api.md): ``t`` and ``omega_<body>``
    lists or arrays, None for a missing sample.  Segments the model lacks (the arm-club models
    have no shoulders) are left out."""
    if "t" not in history:
        raise SequenceError("the history has no times 't'")
    t = _array(history["t"])
    segments = []
    for name, keys in SEGMENTS:
        key = next((k for k in keys if k in history), None)
        if key is None:
            continue
        omega = _array(history[key])
        if omega.shape != t.shape:
            raise SequenceError(f"{key} has {omega.size} samples, t has {t.size}")
        if not np.isfinite(omega).any():
            raise SequenceError(f"{key} has no finite sample")
        i = int(np.nanargmax(omega))
        segments.append(SegmentSpeed(name, key, omega, i, float(t[i]), float(omega[i])))
    if len(segments) < 2:
        raise SequenceError(
            "the history lacks the angular speeds omega_<body> of at least two segments "
            "(results stored before they were recorded: re-run the fit)"
        )
    return KinematicSequence(t, tuple(segments))
