"""What the 3-D viewer shows, in lab coordinates, built from stored results.

The paper's swing is planar: every History (docs/sim-api.md) gives swing-plane (y, z) positions
with the hub n0 at the origin, y horizontal toward the target and z up the plane.  The plane is
inclined by phi to the vertical, so in the lab (x toward the target, y from the golfer toward
the ball line, z vertically up) a plane point (y, z) sits at

    x = y,   y_lab = -z sin(phi),   z_lab = z cos(phi)

(going *down* the plane moves toward the ball, away from the golfer).  The ground is the
horizontal plane through the lowest club-head position of the swings shown.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

# Chain points in the order drawn: hub n0, shoulder joint, wrist, shaft (flex) joint, club head.
CHAIN = ("n0", "shoulder", "wrist", "shaft", "head")
# Segment i joins CHAIN[i] and CHAIN[i + 1]: the shoulders, an arm, the grip, the lower shaft.
SEGMENTS = ("shoulders", "arms", "grip", "shaft")


def plane_to_lab(y: np.ndarray, z: np.ndarray, phi: float) -> np.ndarray:
    """Swing-plane coordinates (n,) and (n,) -> lab points (n, 3)."""
    y = np.asarray(y, dtype=float)
    z = np.asarray(z, dtype=float)
    return np.stack([y, -z * np.sin(phi), z * np.cos(phi)], axis=-1)


@dataclass(frozen=True)
class Motion:
    """One sampled swing in lab coordinates."""

    label: str
    t: np.ndarray  # (n,) s
    points: np.ndarray  # (n, 5, 3) the CHAIN points
    head_speed: np.ndarray  # (n,) m/s
    wrist_speed: np.ndarray  # (n,) m/s
    torques: dict[str, np.ndarray]  # tau_s, tau_a, tau_w (n,) N m
    impact_time: float | None
    impact_speed: float | None

    def index_at(self, t: float) -> int:
        """Index of the last sample at or before ``t``, clamped to the recorded span."""
        return int(np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.t) - 1))


def motion_from_capture(
    label: str, t: np.ndarray, in_plane: Mapping[str, np.ndarray], phi: float
) -> Motion:
    """The captured swing itself, every frame of the whole capture: its hub, lead shoulder,
    wrist and club head in the swing plane ((frames, 2) m from n0, NaN where not seen, as
    :meth:`sim.capture.Capture.in_plane` gives them), ``t`` (s) from the top.  The club is
    drawn straight, its shaft joint half-way from the wrist to the head; gaps are bridged for
    display (the fit never sees the bridge); speeds are finite differences.  A capture has
    no torques."""
    from sim.capture.segment import bridge

    n = len(t)
    if n < 2:
        raise SceneDataError(f"{label} needs at least two frames")
    zeros = np.zeros((n, 2))
    hub = bridge(in_plane["hub"]) if "hub" in in_plane else zeros
    wrist, head = bridge(in_plane["wrist"]), bridge(in_plane["club"])
    shoulder = bridge(in_plane["lead_shoulder"]) if "lead_shoulder" in in_plane else hub
    planar = [hub, shoulder, wrist, 0.5 * (wrist + head), head]
    points = np.stack([plane_to_lab(p[:, 0], p[:, 1], phi) for p in planar], axis=1)

    def speed(p: np.ndarray) -> np.ndarray:
        return np.asarray(np.linalg.norm(np.gradient(p, t, axis=0), axis=1))

    return Motion(
        label=label,
        t=np.asarray(t, dtype=float),
        points=points,
        head_speed=speed(points[:, 4]),
        wrist_speed=speed(points[:, 2]),
        torques={},
        impact_time=None,
        impact_speed=None,
    )


class SceneDataError(ValueError):
    """A stored History is not the shape docs/sim-api.md promises."""


HISTORY_KEYS = (
    "t",
    "shoulder_y",
    "shoulder_z",
    "wrist_y",
    "wrist_z",
    "shaft_y",
    "shaft_z",
    "head_y",
    "head_z",
    "head_speed",
    "wrist_speed",
    "tau_s",
    "tau_a",
    "tau_w",
)


def motion_from_history(
    label: str,
    history: Mapping[str, Sequence[float]],
    phi: float,
    impact_time: float | None = None,
    impact_speed: float | None = None,
) -> Motion:
    missing = [k for k in HISTORY_KEYS if k not in history]
    if missing:
        raise SceneDataError(f"{label} history lacks {', '.join(missing)}")
    arr = {k: np.asarray(history[k], dtype=float) for k in HISTORY_KEYS}
    n = len(arr["t"])
    if n < 2 or any(len(v) != n for v in arr.values()):
        raise SceneDataError(f"{label} history needs at least two samples of equal length")
    zeros = np.zeros(n)
    planar = [
        (zeros, zeros),
        (arr["shoulder_y"], arr["shoulder_z"]),
        (arr["wrist_y"], arr["wrist_z"]),
        (arr["shaft_y"], arr["shaft_z"]),
        (arr["head_y"], arr["head_z"]),
    ]
    points = np.stack([plane_to_lab(y, z, phi) for y, z in planar], axis=1)
    return Motion(
        label=label,
        t=arr["t"],
        points=points,
        head_speed=arr["head_speed"],
        wrist_speed=arr["wrist_speed"],
        torques={k: arr[k] for k in ("tau_s", "tau_a", "tau_w")},
        impact_time=impact_time,
        impact_speed=impact_speed,
    )


@dataclass(frozen=True)
class WhatIfSource:
    """What a what-if re-simulates: the fit's model and full parameter set, and the
    near-optimal swing's (its timing is one of the what-if's presets)."""

    model: str
    parameters: dict[str, float]
    optimal: dict[str, float] | None = None


@dataclass(frozen=True)
class SwingScene:
    """Everything one swing's viewer page shows."""

    title: str
    phi: float
    motions: list[Motion]
    # Recorded marker positions in the lab, by marker name ("wrist", "club", "shoulder").
    recorded: dict[str, np.ndarray] = field(default_factory=dict)
    whatif: WhatIfSource | None = None

    @property
    def ground_z(self) -> float:
        lowest = [float(m.points[:, 4, 2].min()) for m in self.motions]
        lowest += [float(p[:, 2].min()) for p in self.recorded.values() if len(p)]
        return min(lowest) if lowest else -1.5

    @property
    def t_end(self) -> float:
        return max(float(m.t[-1]) for m in self.motions)

    @property
    def t_start(self) -> float:
        """0 (the top), or earlier when a whole capture is shown from its first frame."""
        return min(0.0, *(float(m.t[0]) for m in self.motions))

    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        """Lab bounding box (lo, hi) of every point shown."""
        pts = [m.points.reshape(-1, 3) for m in self.motions] + list(self.recorded.values())
        allp = np.concatenate([p for p in pts if len(p)], axis=0)
        return allp.min(axis=0), allp.max(axis=0)


def build_scene(
    title: str,
    phi: float,
    recording: Mapping[str, np.ndarray] | None,
    fit: Mapping[str, Any] | None,
    optimize: Mapping[str, Any] | None,
    captured: Motion | None = None,
) -> SwingScene:
    """A scene from a recording's arrays and the latest fit and optimize result dicts.

    ``recording`` maps ``t``, ``wrist``, ``club`` (and optionally ``shoulder``) to arrays
    ((n,) and (n, 2)), the shape :mod:`app.arrays` stores a swing's samples in; ``captured``
    the whole capture a C3D or TRC swing came from (:func:`motion_from_capture`), shown after
    the fitted and near-optimal swings.
    """
    motions: list[Motion] = []
    if fit and fit.get("history"):
        motions.append(
            motion_from_history(
                "fitted", fit["history"], phi, fit.get("impact_time"), fit.get("impact_speed")
            )
        )
    if optimize and optimize.get("history"):
        motions.append(
            motion_from_history(
                "near-optimal", optimize["history"], phi, None, optimize.get("impact_speed")
            )
        )
    recorded: dict[str, np.ndarray] = {}
    for name in ("wrist", "club", "shoulder"):
        if recording is not None and recording.get(name) is not None:
            yz = np.asarray(recording[name], dtype=float)
            yz = yz[np.isfinite(yz).all(axis=1)]  # a marker not seen in a sample is not drawn
            recorded[name] = plane_to_lab(yz[:, 0], yz[:, 1], phi)
    if captured is not None:
        motions.append(captured)
    if not motions:
        raise SceneDataError("this swing has no fitted or near-optimal motion yet: run a fit first")
    whatif = None
    if fit and isinstance(fit.get("model"), str) and isinstance(fit.get("parameters"), dict):
        optimal = (optimize or {}).get("parameters")
        whatif = WhatIfSource(
            fit["model"], dict(fit["parameters"]), dict(optimal) if optimal else None
        )
    return SwingScene(title=title, phi=phi, motions=motions, recorded=recorded, whatif=whatif)
