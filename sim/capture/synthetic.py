"""Whole synthetic swings as a motion-capture lab records them: 3-D labelled markers.

A model downswing (:mod:`sim.simulate`) becomes a capture of the whole swing, with a known
truth for every step of the import to be checked against:

- address: the club at the impact position, still;
- backswing: the downswing played backwards on a clock slowed 3× on average and eased in
  and out (smoothstep), so that the takeaway starts from rest;
- a pause at the top; the top (the model's t = 0) is the end of the pause;
- the downswing itself, exactly the model's;
- follow-through: the model's own continuation past impact on a clock that decays
  exponentially (time constant ``FOLLOW_THROUGH_S``), so positions and velocities are
  continuous at impact and the club comes to rest along the model's path;
- a finish, still.

The swing plane is placed in the lab inclined ``phi`` to the vertical, its target line
``yaw`` from lab x, with n0 at ``HUB_LAB``; the lab's up axis is z or y; markers follow the
plug-in-gait (or another built-in) convention: two wrist markers 25 mm either side of each
wrist joint, an acromion marker on each shoulder, C7, a club-head and a ball marker, and as
many filler markers as asked.  Independent Gaussian noise of ``noise_mm`` is added to every
marker coordinate.  A left-handed capture is the mirror image of the right-handed one
(reflected through a vertical plane containing the target line, left and right labels
swapped), exactly as a left-handed golfer with the same body would swing.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sim.capture.mapping import BUILT_IN, MarkerMap
from sim.capture.markers import MarkerData
from sim.models import ParameterError, get_model
from sim.simulate import simulate_batch

#: n0 in the lab (m, z up): 1.45 m above the floor, a metre from the lab origin.
HUB_LAB = np.array([0.6, -1.0, 1.45])
ADDRESS_S = 0.3
BACKSWING_SLOWDOWN = 3.0
PAUSE_S = 0.08
FOLLOW_THROUGH_S = 0.1
FINISH_S = 0.3
#: Half the distance between the two markers of a wrist bar (m).
WRIST_BAR = 0.025
#: Trail wrist: this far down the club from the lead wrist (m), both hands on the grip.
TRAIL_HAND = 0.09
#: C7 sits behind and above the middle of the shoulder line (m).
C7_OFFSET = (0.0, 0.08, 0.05)


@dataclass(frozen=True)
class Truth:
    """What the capture was made from: capture-clock times (s from the first frame) of the
    top (the model's t = 0) and of impact, the model's impact time, the in-plane ball line
    y, and the frames whose markers were dropped ({label: frame indices})."""

    t_top: float
    t_impact: float
    impact_time: float
    y_ball: float
    dropped: Mapping[str, np.ndarray]


def _clock(impact_time: float, rate: float, extra_s: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Capture times, the model time shown at each (address, backswing, pause, downswing,
    follow-through, finish) and the capture time of the top."""
    t_back = BACKSWING_SLOWDOWN * impact_time
    t_top = ADDRESS_S + extra_s / 2 + t_back + PAUSE_S
    t_imp = t_top + impact_time
    t_end = t_imp + 5 * FOLLOW_THROUGH_S + FINISH_S + extra_s / 2
    t = np.arange(0.0, t_end, 1.0 / rate)
    s = np.clip((t - (t_top - PAUSE_S - t_back)) / t_back, 0.0, 1.0)
    tau = impact_time * (1.0 - s * s * (3.0 - 2.0 * s))
    down = (t >= t_top) & (t <= t_imp)
    tau[down] = t[down] - t_top
    after = t > t_imp
    tau[after] = impact_time + FOLLOW_THROUGH_S * (
        1.0 - np.exp(-(t[after] - t_imp) / FOLLOW_THROUGH_S)
    )
    return t, tau, t_top


def _plane_axes(phi: float, yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """Lab unit vectors (z up) of in-plane y (toward the target) and z (up the plane) for a
    right-handed golfer, who faces f = target × up with the ball in front of him."""
    target = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    facing = np.cross(target, up)
    return target, np.cos(phi) * up - np.sin(phi) * facing


def synthetic_capture(
    model: str,
    params: Mapping[str, float],
    rate: float = 240.0,
    noise_mm: float = 3.0,
    seed: int = 0,
    phi: float = 0.61,
    yaw: float = 0.3,
    up: str = "z",
    left_handed: bool = False,
    drop_fraction: float = 0.0,
    convention: str = "plug-in-gait",
    ball: bool = True,
    fillers: int = 0,
    extra_s: float = 0.0,
) -> tuple[MarkerData, Truth]:
    """A whole swing of ``model`` with ``params`` captured at ``rate`` Hz (see the module).

    ``up`` the lab's vertical axis (``z``, or ``y`` with x and z horizontal);
    ``drop_fraction`` the fraction of frames, spread evenly, in which one marker (chosen at
    random among those the import uses: lead wrist, shoulders, club) is missing; ``fillers``
    extra markers on the torso (a 40-marker lab file, say); ``extra_s`` seconds of stillness
    added at address and finish.  Positions in m (MarkerData converts on
    writing).  Returns the capture and the :class:`Truth`.
    """
    spec = get_model(model)
    if "shoulders" not in spec.bodies:
        raise ParameterError(f"model {spec.name!r} has no shoulders to place acromion markers on")
    first = simulate_batch(spec, params, 1)
    if not first.ok[0]:
        raise ParameterError("the swing never reaches the ball: nothing to capture")
    impact_time = float(first.impact_time[0])
    t, tau, t_top = _clock(impact_time, rate, extra_s)
    grid, where = np.unique(tau, return_inverse=True)
    run = simulate_batch(spec, params, 1, t_samples=grid, t_post=2 * FOLLOW_THROUGH_S)
    pos = {k: v[0][where] for k, v in run.positions().items()}
    at_impact = simulate_batch(spec, params, 1, t_samples=np.array([impact_time])).positions()
    e_y, e_z = _plane_axes(phi, yaw)

    def lab(yz: np.ndarray) -> np.ndarray:
        return np.asarray(HUB_LAB + yz[..., :1] * e_y + yz[..., 1:] * e_z)

    wrist, head, shoulder = lab(pos["wrist"]), lab(pos["head"]), lab(pos["shoulder"])
    normal = np.cross(e_y, e_z)
    shaft = head - wrist
    shaft /= np.linalg.norm(shaft, axis=1, keepdims=True)
    trail_wrist = wrist + TRAIL_HAND * shaft
    across = np.cross(shaft, normal)
    points = {
        "lead_wrist_a": wrist + WRIST_BAR * across,
        "lead_wrist_b": wrist - WRIST_BAR * across,
        "trail_wrist_a": trail_wrist + WRIST_BAR * across,
        "trail_wrist_b": trail_wrist - WRIST_BAR * across,
        "lead_shoulder": shoulder,
        "trail_shoulder": 2 * HUB_LAB - shoulder,
        "c7": np.broadcast_to(HUB_LAB + np.array(C7_OFFSET), shoulder.shape),
        "club": head,
    }
    if ball:
        points["ball"] = np.broadcast_to(lab(at_impact["head"][0, 0]), head.shape)
    rng = np.random.default_rng(seed)
    for k in range(fillers):
        offset = rng.uniform(-0.25, 0.25, 3)
        points[f"filler_{k}"] = np.broadcast_to(HUB_LAB + offset, head.shape)

    labels = _labels(BUILT_IN[convention], list(points), left_handed)
    xyz = np.stack([points[k] for k in points], axis=1)
    xyz = xyz + rng.normal(0.0, noise_mm * 1e-3, xyz.shape)
    used = ("lead_wrist_a", "lead_wrist_b", "lead_shoulder", "trail_shoulder", "club")
    mapped = [i for i, k in enumerate(points) if k in used]
    dropped: dict[str, list[int]] = {}
    # Spread evenly (one frame in every 1/drop_fraction, at a random place in it), so that
    # every stretch of the swing, the downswing included, loses its share.
    step = 1.0 / drop_fraction if drop_fraction > 0 else 2.0 * len(t)
    for frame in (np.arange(0.0, len(t), step) + rng.uniform(0.0, step)).astype(int):
        if frame >= len(t) or drop_fraction <= 0:
            continue
        m = int(rng.choice(mapped))
        xyz[frame, m] = np.nan
        dropped.setdefault(labels[m], []).append(int(frame))
    if left_handed:
        # The right-hander's capture reflected through the vertical plane containing the
        # target line through n0, noise and gaps included: his exact mirror image.
        facing = np.cross(e_y, np.array([0.0, 0.0, 1.0]))
        xyz = xyz - 2.0 * ((xyz - HUB_LAB) @ facing)[..., None] * facing
    if up == "y":
        xyz = np.stack([xyz[..., 0], xyz[..., 2], -xyz[..., 1]], axis=-1)
    elif up != "z":
        raise ParameterError(f"up axis {up!r}: expected 'y' or 'z'")
    y_ball = float(at_impact["head"][0, 0, 0])
    truth = Truth(
        t_top=t_top,
        t_impact=t_top + impact_time,
        impact_time=impact_time,
        y_ball=y_ball,
        dropped={k: np.array(v) for k, v in dropped.items()},
    )
    return MarkerData(labels=tuple(labels), rate=rate, points=xyz, source="synthetic"), truth


def _labels(mapping: MarkerMap, names: list[str], left_handed: bool) -> list[str]:
    """File labels for the generator's points under a built-in convention (the first
    alternative of each slot); a left-hander's lead side is his right."""
    lead, trail = ("right", "left") if left_handed else ("left", "right")

    def first(label: str) -> str:
        return label.split("|")[0]

    wrists = {side: getattr(mapping, f"{side}_wrist") for side in ("left", "right")}
    out = {
        "lead_wrist_a": first(wrists[lead][0]),
        "lead_wrist_b": first(wrists[lead][1]),
        "trail_wrist_a": first(wrists[trail][0]),
        "trail_wrist_b": first(wrists[trail][1]),
        "lead_shoulder": first(getattr(mapping, f"{lead}_shoulder")),
        "trail_shoulder": first(getattr(mapping, f"{trail}_shoulder")),
        "c7": "C7",
        "club": first(mapping.club[0]),
        "ball": first(mapping.ball or "BALL"),
    }
    return [out.get(k, k.upper()) for k in names]


def write_capture(path: Path, model: str, params: Mapping[str, float], **options: Any) -> Truth:
    """A :func:`synthetic_capture` written to ``path``: C3D (by the ``c3d`` library) unless
    the name ends in ``.trc``; the truth returned."""
    from sim.capture.trc import write_trc

    markers, truth = synthetic_capture(model, params, **options)
    if path.suffix.lower() == ".trc":
        path.write_text(write_trc(markers, path.name))
    else:
        path.write_bytes(markers.to_c3d())
    return truth
