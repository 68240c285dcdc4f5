"""Gaps in a recorded downswing: which are acceptable, and the release they must not hide.

A marker that was not seen in a sample is a gap (NaN in both of its coordinates).  A fit drops
those samples from its residuals instead of interpolating them (an interpolated club head at
40 m/s is a guess, not a measurement).  Two kinds of gap leave too little to fit:

- more than ``MAX_MISSING`` of a marker's samples missing in the downswing;
- a gap longer than ``MAX_GAP_S`` spanning the release, the few tens of milliseconds in which
  the wrist uncocks and the club head gains most of its speed.

The release is located in the data: the instant at which the wrist-cock angle (club angle
minus arm angle, both in the swing plane) has recovered half of its change from its most
cocked value to its value at the end of the downswing.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

MAX_MISSING = 0.20
MAX_GAP_S = 0.030


@dataclass(frozen=True)
class GapProblem:
    """What is wrong: ``marker`` (the recording's name for it), the 0-based ``first`` and
    ``last`` samples concerned and the ``problem`` in words."""

    marker: str
    first: int
    last: int
    problem: str


def missing(points: np.ndarray) -> np.ndarray:
    """Samples (rows) of an (n, k) marker array that are gaps."""
    return np.asarray(np.isnan(points).any(axis=1))


def runs(gap: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) sample of each run of consecutive gaps."""
    edges = np.diff(np.concatenate([[0], gap.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1))


def _angle(v: np.ndarray) -> np.ndarray:
    return np.asarray(np.arctan2(v[:, 0], -v[:, 1]))


def release_time(t: np.ndarray, wrist: np.ndarray, club: np.ndarray) -> float | None:
    """The release (s): half-way through the wrist uncocking (see the module); None when
    fewer than three samples see both markers."""
    seen = ~(missing(wrist) | missing(club))
    if seen.sum() < 3:
        return None
    ts = t[seen]
    arm = np.unwrap(_angle(wrist[seen]))
    cock = np.unwrap(_angle(club[seen] - wrist[seen]) - arm)
    k = int(np.argmin(cock))
    half = 0.5 * (cock[k] + cock[-1])
    after = np.flatnonzero(cock[k:] >= half)
    if not after.size or after[0] == 0:
        return float(ts[k])
    j = k + int(after[0])
    return float(np.interp(half, cock[j - 1 : j + 1], ts[j - 1 : j + 1]))


def gap_problem(t: np.ndarray, markers: Mapping[str, np.ndarray]) -> GapProblem | None:
    """The first rule the gaps of ``markers`` ({name: (n, 2 or 3)}) break, or None.

    The release rule applies where ``markers`` hold ``wrist`` and ``club``.
    """
    n = len(t)
    for name, points in markers.items():
        gap = missing(points)
        if gap.sum() > MAX_MISSING * n:
            spans = runs(gap)
            return GapProblem(
                name,
                int(spans[0][0]),
                int(spans[-1][1]),
                f"{int(gap.sum())} of {n} samples missing ({gap.mean():.0%}), more than "
                f"the {MAX_MISSING:.0%} a fit can do without",
            )
    if "wrist" not in markers or "club" not in markers:
        return None  # an elementary swing has no release
    dt = float(np.median(np.diff(t))) if n > 1 else 0.0
    release = release_time(t, markers["wrist"], markers["club"])
    if release is None:
        return None
    for name, points in markers.items():
        for first, last in runs(missing(points)):
            length = (last - first + 1) * dt
            before = t[first] - dt
            after = t[last] + dt
            if length > MAX_GAP_S + 1e-9 and before <= release <= after:
                return GapProblem(
                    name,
                    int(first),
                    int(last),
                    f"a {1e3 * length:.0f} ms gap spans the release at t = {release:.3f} s "
                    f"(at most {1e3 * MAX_GAP_S:.0f} ms there)",
                )
    return None
