"""A whole captured swing: markers mapped, axes and hand read, the downswing found.

:func:`import_capture` runs the steps on a file's bytes (C3D or TRC, told apart by content):

1. read the markers (m, file axes, NaN where not seen);
2. map them (:mod:`sim.capture.mapping`) to the lead wrist, club face, shoulders, hub, ball;
3. read the up axis, the target direction and the hand off the swing, and mirror a
   left-hander into the model's right-handed frame (:mod:`sim.capture.frame`);
4. segment the downswing (:mod:`sim.capture.segment`) in the plane of the whole capture;
5. fit the swing plane (SVD, as :meth:`sim.recording.Recording.from_markers_3d`) to the
   downswing, place n0 at the mean hub, and project: the :class:`Recording` a fit takes runs
   from the top to the last frame before impact, times from the top, gaps left as gaps.

A :class:`Capture` keeps the whole capture (the derived points in the file's axes, every
frame), the segmentation with its reasons, the mapping and the hand, so that it can be
stored as JSON (:meth:`Capture.to_json`), rebuilt exactly (:meth:`Capture.from_json`) and
re-segmented at times a coach sets (:meth:`Capture.resegment`).  A store that keeps the
points as arrays takes the rest from :meth:`Capture.summary` and rebuilds with
:meth:`Capture.from_summary`: no step of either goes through a Python list per frame.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from sim.capture.c3dfile import read_c3d
from sim.capture.clean import clean
from sim.capture.club import Body, Club, club_shape, estimate_offset, face_path, find_club
from sim.capture.errors import CaptureError
from sim.capture.fill import fill_gaps
from sim.capture.frame import LabFrame, lab_frame
from sim.capture.hub import hands_hub
from sim.capture.mapping import (
    BUILT_IN,
    Handedness,
    MarkerMap,
    Resolved,
    any_wrist,
    choose,
    derive,
)
from sim.capture.markers import MarkerData
from sim.capture.segment import Segmentation, make, peak_speed, segment
from sim.capture.sniff import sniff
from sim.capture.trc import read_trc
from sim.gaps import gap_problem, runs
from sim.measured import IMPACT_SPEED_S, REAL_SWING, SPEED_WEIGHT
from sim.progress import Progress, ProgressCallback
from sim.recording import (
    IMPACT_SPEED_MAX,
    Recording,
    RecordingError,
    SwingPlane,
    functional_plane,
    swing_plane,
)

if TYPE_CHECKING:
    from sim.fit import FitResult

#: How far a fit may move the model's t = 0 from the segmented top (s): the segmentation's
#: top is within 10 ms of the truth on noisy captures; the fitted one within a millisecond.
T_TOP_WINDOW = 0.03
#: Rounds of the global stage a real swing's fit adds to the caller's (sim.fit's ``restarts``):
#: its seven more freedoms give more basins, and one more round of starts took the three real
#: captures' RMS from 7.5-10.1 to 6.7-8.6 mm, before their speeds were data (docs/model.md,
#: "Real swings in the planar model").
REAL_SWING_RESTARTS = 1
#: Whole fits of a capture (paper's model, then a real swing's freedoms), each from the next
#: seed of the global stage's starts; the lowest cost is kept.  A real swing's cost has many
#: basins of much the same depth, and which one a single seed's search ends in turns on
#: rounding: one seed alone left the three real captures' RMS anywhere between 5.5 and 39 mm
#: (docs/model.md, "A real swing's fit takes the best of four").
TRIES = 4
#: What a capture's fit frees of the recorded hub's offset from n0 (sim.models.HUB_OFFSET):
#: its height in the plane, markers on the acromions lying above the shoulder joints.  Freed
#: along the plane's y too, it followed the capture's other distortions (docs/model.md).
HUB_LIFT = ("hub_ez",)


def fit_capture(
    recording: Recording,
    model: str = "shoulder-arm-club",
    start: Mapping[str, float] | None = None,
    progress: ProgressCallback | None = None,
    time_budget: float | None = None,
    **options: Any,
) -> FitResult:
    """:func:`sim.fit.fit` of a capture's recording: the model's t = 0 fitted within
    T_TOP_WINDOW of the segmented top, and, when the paper's model leaves more than
    :data:`sim.fit_quality.RMS_MM` (it does not describe the swing: a real one's 23-25 mm),
    the fit again with a real swing's freedoms (:data:`sim.measured.REAL_SWING`, docs/model.md,
    "Real swings in the planar model") from where the first ended, with
    :data:`REAL_SWING_RESTARTS` more rounds of global starts; the better of the two.  Both fits
    take the face's speeds over the last frames before impact as data (weight
    :data:`sim.measured.SPEED_WEIGHT`): the positions of a real swing do not pin its speed.
    ``options`` go to both fits (cancel, seed, restarts ...).  The whole is tried ``TRIES``
    times, from seeds ``seed`` onwards, and the lowest cost kept; the budget, if any, is
    shared out among the tries left."""
    from sim.body_check import body_assumed, on_capture

    t0 = time.monotonic()
    # The second fit starts from the first's parameters, body and all: whether the body was
    # assumed is the caller's start's.
    if options.get("assumed_body") is None:
        options["assumed_body"] = body_assumed(start)
    seed = int(options.pop("seed", 0))
    best: FitResult | None = None
    stages: list[dict[str, Any]] = []
    n_simulations = 0
    for k in range(TRIES):
        left = None if time_budget is None else time_budget - (time.monotonic() - t0)
        if left is not None and left <= 0.0 and best is not None:
            break
        lo, hi = k / TRIES, (k + 1) / TRIES
        tried = _fit_once(
            recording,
            model,
            start,
            _share(progress, lo, hi),
            None if left is None else max(left, 0.0) / (TRIES - k),
            seed=seed + k,
            **options,
        )
        n_simulations += tried.n_simulations
        stages.append({"stage": f"try {k + 1} (seed {seed + k})", "cost": tried.cost})
        if best is None or tried.cost < best.cost:
            best = tried
        if tried.stopped_early:
            break
    assert best is not None  # the first try always runs
    if best.body_note is not None:
        best.body_note = on_capture(best.body_note)
    best.n_simulations = n_simulations
    best.wall_time_s = time.monotonic() - t0
    best.stages = [*best.stages, *stages]
    return best


def _share(progress: ProgressCallback | None, lo: float, hi: float) -> ProgressCallback | None:
    """``progress`` with its fraction mapped onto [lo, hi]."""
    if progress is None:
        return None
    report = progress
    return lambda p: report(Progress(lo + (hi - lo) * p.fraction, p.best_cost, p.message))


def _fit_once(
    recording: Recording,
    model: str,
    start: Mapping[str, float] | None,
    progress: ProgressCallback | None,
    time_budget: float | None,
    **options: Any,
) -> FitResult:
    """One try of :func:`fit_capture`: the paper's model, then, when it leaves more than
    ``RMS_MM``, a real swing's freedoms from where it ended; the better of the two."""
    from sim.fit import MAX_RESTARTS, fit
    from sim.fit_quality import RMS_MM

    t0 = time.monotonic()
    # A hub measured from markers on top of the shoulders sits above the centre of their turn:
    # how far is fitted (docs/model.md, "The recorded hub's offset").
    hub = HUB_LIFT if recording.hub is not None and model == "shoulder-arm-club" else ()
    first = fit(
        recording,
        model,
        start=start,
        progress=_share(progress, 0.0, 0.5),
        time_budget=time_budget,
        t_top_window=T_TOP_WINDOW,
        extra_free=hub,
        speed_weight=SPEED_WEIGHT,
        **options,
    )
    if model != "shoulder-arm-club" or first.rms_residual_mm <= RMS_MM or first.stopped_early:
        return first
    left = None if time_budget is None else max(time_budget - (time.monotonic() - t0), 0.0)
    deeper = {
        **options,
        "restarts": min(options.get("restarts", 0) + REAL_SWING_RESTARTS, MAX_RESTARTS),
    }
    second = fit(
        recording,
        model,
        start={**first.parameters, **REAL_SWING},
        progress=_share(progress, 0.5, 1.0),
        time_budget=left,
        t_top_window=T_TOP_WINDOW,
        extra_free=(*REAL_SWING, *hub),
        speed_weight=SPEED_WEIGHT,
        **deeper,
    )
    best = second if second.cost < first.cost else first
    best.n_simulations = first.n_simulations + second.n_simulations
    best.wall_time_s = time.monotonic() - t0
    paper = {"stage": "the paper's model", "cost": first.cost, "rms_mm": first.rms_residual_mm}
    best.stages = [*first.stages, paper, *second.stages]
    return best


#: Without shoulders, the hands' arc over this long before the fastest frame (s) stands in
#: for the hub while the axes are read.
ARC_S = 0.15
#: Derived points, in the order they are reported.
POINTS = ("wrist", "club", "hub", "lead_shoulder", "trail_shoulder", "ball")


def read_markers(data: bytes, units: str | None = None) -> MarkerData:
    """The markers of a C3D or TRC file's bytes (told apart by content)."""
    kind = sniff(data)
    if kind == "c3d":
        return read_c3d(data, units)
    if kind == "trc":
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise CaptureError(f"TRC is not UTF-8 text (byte {exc.start})") from None
        return read_trc(text, units)
    raise CaptureError(f"a {kind.upper()} file holds no 3-D markers: give a C3D or TRC file")


@dataclass(frozen=True, eq=False)
class Capture:
    """A whole captured swing (see the module).

    ``source`` what was read (format, rate, first frame, frames, units, all labels);
    ``resolved`` the mapping applied; ``frame`` the axes and hand; ``t`` (frames,) s from the
    first frame; ``lab`` the derived points (frames, 3) in the file's axes, m, unmirrored;
    ``segmentation``; ``plane`` the downswing's swing plane in the model frame; ``hub`` n0
    there; ``recording`` the downswing as a fit takes it; ``report`` what the import did
    to the file's points: ``dropped_points`` (computed and jumping points, with reasons),
    ``filled`` (each marker's frames rebuilt from its stand-ins, and how), ``club`` (the
    clusters found by motion and the face offset, with reasons) and ``hub`` (the centre of
    the hands' arc and its σ, for a capture without shoulders).
    """

    source: dict[str, Any]
    resolved: Resolved
    frame: LabFrame
    t: np.ndarray
    lab: dict[str, np.ndarray]
    segmentation: Segmentation
    plane: SwingPlane
    hub: np.ndarray
    recording: Recording
    report: dict[str, Any] = field(default_factory=dict)

    # -- the whole capture, for display --------------------------------------------------

    def in_plane(self) -> dict[str, np.ndarray]:
        """Every derived point of every frame in the swing plane, (frames, 2) m relative to
        n0 (the downswing's plane; NaN where not seen)."""
        origin = self.plane.project(self.hub)
        return {k: self.plane.project(self.frame.to_model(p)) - origin for k, p in self.lab.items()}

    def plane_to_lab(self) -> np.ndarray:
        """(3, 3) matrix A with lab = A @ [y, z, 1]: in-plane points (a fitted swing's
        history, say) in the file's axes, m, unmirrored, for overlaying on the capture."""
        origin = self.plane.project(self.hub)
        n0 = self.frame.to_lab(self.plane.lift(origin))
        return np.column_stack(
            [self.frame.to_lab(self.plane.y_axis), self.frame.to_lab(self.plane.z_axis), n0]
        )

    def dropped(self) -> dict[str, Any]:
        """Frames with a derived point not seen: counts over the capture and the downswing,
        and the 1-based file frames of each gap per point ({point: [[first, last], ...]})."""
        first = int(self.source["first_frame"])
        lo, hi = np.searchsorted(self.t, [self.segmentation.t_top, self.segmentation.t_impact])
        gaps = {k: ~np.isfinite(p).all(axis=1) for k, p in self.lab.items() if k != "ball"}
        anywhere = np.any(list(gaps.values()), axis=0)
        return {
            "frames": int(anywhere.sum()),
            "downswing_frames": int(anywhere[lo:hi].sum()),
            "fitted_samples": int(self.recording.dropped.sum()),
            "gaps": {
                k: [[first + int(a), first + int(b)] for a, b in runs(g)]
                for k, g in gaps.items()
                if g.any()
            },
            "points": list(self.report.get("dropped_points", [])),
        }

    # -- storage -------------------------------------------------------------------------

    def summary(self) -> dict[str, Any]:
        """JSON-ready: what was read off the capture (source, mapping, labels used, frame, rate,
        plane, dropped frames, the import's report), without the trajectories or the
        segmentation."""
        return {
            "source": self.source,
            "mapping": self.resolved.mapping.to_json(),
            "labels_used": self.resolved.to_json(self.frame.handedness),
            "frame": self.frame.to_json(),
            "rate": self.source["rate"],
            "plane": {
                "phi": self.plane.phi,
                "plane_residual_mm": self.plane.residual_mm,
                "plane_to_lab": self.plane_to_lab().tolist(),
            },
            "dropped": self.dropped(),
            "report": self.report,
        }

    def to_json(self) -> dict[str, Any]:
        """JSON-ready: everything needed to rebuild this capture exactly (floats in full
        precision, ``null`` for points not seen), plus the results a page shows."""
        return {
            **self.summary(),
            "lab": {k: _rows(p) for k, p in self.lab.items()},
            "segmentation": self.segmentation.to_json(),
            "recording": self.recording.to_json(),
        }

    @classmethod
    def from_json(cls, obj: dict[str, Any]) -> Capture:
        """Rebuild a stored capture (the segmentation as stored)."""
        try:
            lab = {k: _points(v, k) for k, v in obj["lab"].items()}
            seg = obj["segmentation"]
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise CaptureError(f"not a stored capture ({type(exc).__name__}: {exc})") from None
        return cls.from_summary(obj, lab, seg)

    @classmethod
    def from_summary(
        cls,
        summary: Mapping[str, Any],
        lab: Mapping[str, np.ndarray],
        seg: Mapping[str, Any],
    ) -> Capture:
        """Rebuild a capture from its :meth:`summary`, its points (``lab``: (frames, 3) m in
        the file's axes, NaN where not seen) and a segmentation (:meth:`Segmentation.to_json`)."""
        try:
            frame = summary["frame"]
            mapping = MarkerMap.from_json(summary["mapping"])
            source = dict(summary["source"])
            points = {k: np.asarray(v, dtype=float).reshape(-1, 3) for k, v in lab.items()}
            t = np.arange(len(points["club"])) / float(source["rate"])
            resolved = Resolved.from_json(mapping, summary["labels_used"], frame["handedness"])
            report = dict(summary.get("report", {}))
            labframe = LabFrame(
                up_axis=str(frame["up_axis"]),
                up_reason=str(frame["up_reason"]),
                handedness=frame["handedness"],
                handedness_reason=str(frame["handedness_reason"]),
                rotation=np.array(frame["rotation"], dtype=float),
            )
            segmentation = Segmentation(
                float(seg["t_top"]),
                float(seg["t_impact"]),
                str(seg["top_reason"]),
                str(seg["impact_reason"]),
                (float(seg["window"][0]), float(seg["window"][1])),
                bool(seg["given"]),
            )
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise CaptureError(f"not a stored capture ({type(exc).__name__}: {exc})") from None
        captured = _assemble(source, resolved, labframe, t, points, segmentation)
        return replace(captured, report=report)

    def resegment(self, t_top: float | None = None, t_impact: float | None = None) -> Capture:
        """The capture with the top and/or impact a person set (capture clock, s)."""
        seg = self.segmentation
        new = make(
            self.t,
            seg.t_top if t_top is None else float(t_top),
            seg.t_impact if t_impact is None else float(t_impact),
            seg.top_reason if t_top is None else "given",
            seg.impact_reason if t_impact is None else "given",
            given=True,
        )
        captured = _assemble(self.source, self.resolved, self.frame, self.t, self.lab, new)
        return replace(captured, report=self.report)


def _stated(speed: float | None, at: float | None) -> dict[str, Any] | None:
    """A stated club-head speed and its instant as the capture keeps them, or None."""
    if speed is None:
        if at is not None:
            raise CaptureError("a stated instant needs the speed stated", field="t_stated")
        return None
    if not (math.isfinite(speed) and 0.0 < speed <= IMPACT_SPEED_MAX):
        raise CaptureError(
            f"{speed!r} m/s is outside (0, {IMPACT_SPEED_MAX:g}]", field="stated_speed"
        )
    if at is not None and not math.isfinite(at):
        raise CaptureError(f"{at!r} s is not a time", field="t_stated")
    return {"speed": float(speed), "t": None if at is None else float(at)}


def _rows(p: np.ndarray) -> list[list[float] | None]:
    return [None if not np.isfinite(row).all() else [float(v) for v in row] for row in p]


def _points(rows: Any, name: str) -> np.ndarray:
    if not isinstance(rows, list):
        raise ValueError(f"lab.{name} is not a list")
    return np.array([[np.nan] * 3 if r is None else r for r in rows], dtype=float).reshape(-1, 3)


def import_capture(
    data: bytes | MarkerData,
    mapping: MarkerMap | str | None = None,
    handedness: Handedness | None = None,
    up_axis: str | None = None,
    units: str | None = None,
    t_top: float | None = None,
    t_impact: float | None = None,
    stated_speed: float | None = None,
    t_stated: float | None = None,
) -> Capture:
    """Import a whole-swing capture (see the module).

    ``data`` the file's bytes (C3D or TRC) or markers already read; ``mapping`` a
    :class:`MarkerMap`, a built-in's name or None for the built-in the file's manufacturer
    names, else the first that fits; ``handedness`` ``right``/``left`` or None to read it off
    the swing; ``up_axis`` (``z``, ``-y`` ...) or None to read it; ``units`` (``mm``, ``m``)
    overriding the file's; ``t_top``/``t_impact`` (s from the first frame) overriding the
    segmentation; ``stated_speed`` a club-head speed another instrument stated (m/s: a launch
    monitor's, or the capture system's report), at ``t_stated`` (s from the first frame) or at
    impact when that is None, which a fit's speed is shown beside.  Every problem is a one-line
    :class:`CaptureError`.
    """
    stated = _stated(stated_speed, t_stated)
    markers = data if isinstance(data, MarkerData) else read_markers(data, units)
    if isinstance(mapping, str):
        if mapping not in BUILT_IN:
            raise CaptureError(
                f"unknown mapping {mapping!r} (built in: {', '.join(BUILT_IN)})", field="mapping"
            )
        mapping = BUILT_IN[mapping]
    resolved = choose(mapping, markers.labels, handedness, markers.manufacturer)
    markers, dropped = clean(markers, resolved.used())
    labels, rate = markers.labels, markers.rate
    points, fills = fill_gaps(labels, markers.points, resolved.stand_ins)
    report: dict[str, Any] = {
        "dropped_points": dropped,
        "filled": [f.to_json(markers.first_frame) for f in fills],
        "club": None,
        "hub": None,
    }
    face = None
    club = None
    if resolved.club_by_motion:
        club = find_club(labels, points, rate, resolved.used())
        resolved = replace(resolved, club=club.head, club_shaft=club.shaft)
        body = club_shape(labels, points, club)
        face = face_path(labels, points, club, resolved.mapping.face_offset_m or 0.0, body)
    core = derive(resolved, None, labels, points, face)
    if not np.isfinite(core["club"]).all(axis=1).any():
        raise CaptureError("the club is not seen in any frame", marker=_names(resolved.club))
    if "hub" in core and not np.isfinite(core["hub"]).all(axis=1).any():
        raise CaptureError(
            "the hub is not seen in any frame", marker=_names(resolved.hub or resolved.shoulders)
        )
    peak, velocity = peak_speed(core["club"], rate)
    if "hub" in core:
        hub_at, hub_name = _seen_near(core["hub"], peak), "hub"
    else:
        # No shoulders: the centre of the hands' arc just before the fastest frame stands in
        # for the hub while the axes are read.
        wrist = np.mean([points[:, labels.index(x)] for x in any_wrist(resolved)], axis=0)
        frames = np.arange(len(points))
        near = (frames >= peak - int(ARC_S * rate)) & (frames <= peak)
        hub_at, _ = hands_hub(np.asarray(wrist), core["club"], near, model=False)
        hub_name = "centre of the hands' arc"
    head_at = _seen_near(core["club"], peak)
    frame = lab_frame(hub_at, head_at, velocity[peak], peak / rate, up_axis, handedness, hub_name)
    if handedness is None:
        again = choose(resolved.mapping, labels, frame.handedness, markers.manufacturer)
        resolved = replace(again, club=resolved.club, club_shaft=resolved.club_shaft)
    if club is not None:
        face, report["club"], rebuilt = _club_face(
            labels, points, club, body, resolved, frame, rate
        )
        if rebuilt.any():
            report["filled"].append(
                {
                    "label": "club face",
                    **_frames_json(rebuilt, markers.first_frame),
                    "from": list(club.head + club.shaft),
                    "how": "rigid-body fit of the club's markers seen (a head marker is not)",
                    "rms_mm": None,
                }
            )
    lab = derive(resolved, frame.handedness, labels, points, face)
    for name in ("wrist", "lead_shoulder"):
        if name in lab and not np.isfinite(lab[name]).all(axis=1).any():
            raise CaptureError(
                f"the {name.replace('_', ' ')} is not seen in any frame",
                marker=_names(resolved.to_json(frame.handedness)[name]),
            )
    source = {
        "format": markers.source,
        "rate": rate,
        "first_frame": markers.first_frame,
        "n_frames": markers.n_frames,
        "units": markers.units,
        "labels": list(labels),
    }
    if stated is not None:
        if stated["t"] is not None and not 0.0 <= stated["t"] <= float(markers.t[-1]):
            raise CaptureError(
                f"{stated['t']!r} s is outside the capture's 0-{float(markers.t[-1]):.4f} s",
                field="t_stated",
            )
        source["stated"] = stated
    t = markers.t

    def segmentation() -> Segmentation:
        seg = _segment(t, lab, frame, rate)
        if t_top is None and t_impact is None:
            return seg
        return make(
            t,
            seg.t_top if t_top is None else float(t_top),
            seg.t_impact if t_impact is None else float(t_impact),
            seg.top_reason if t_top is None else "given",
            seg.impact_reason if t_impact is None else "given",
            given=True,
        )

    if "hub" not in lab:
        lab["hub"] = np.broadcast_to(hub_at, lab["club"].shape)
        # Segment about the provisional hub, place the hub over the downswing found, and once
        # more about it (the top depends on the hub only through the hands' angle).
        for _ in range(2):
            seg = segmentation()
            down = (t >= seg.t_top - 1e-9) & (t < seg.t_impact)
            model = {k: frame.to_model(p) for k, p in lab.items()}
            n0, fitted = hands_hub(model["wrist"], model["club"], down)
            lab["hub"] = np.broadcast_to(frame.to_lab(n0), lab["club"].shape).copy()
        first = markers.first_frame + int(np.flatnonzero(down)[0])
        report["hub"] = {
            "how": "the centre of the hands' arc in the swing plane over the downswing "
            f"(frames {first}-{first + int(down.sum()) - 1}, {int(down.sum())} frames): "
            "the capture has no shoulders",
            "sigma_mm": [1e3 * float(x) for x in fitted.sigma],
            "radius_m": fitted.radius,
            "arc_rms_mm": fitted.rms_mm,
        }
    lab = {k: lab[k] for k in POINTS if k in lab}
    seg = segmentation()
    return replace(_assemble(source, resolved, frame, t, lab, seg), report=report)


def _frames_json(mask: np.ndarray, first_frame: int) -> dict[str, Any]:
    return {
        "frames": [[first_frame + int(a), first_frame + int(b)] for a, b in runs(mask)],
        "n_frames": int(mask.sum()),
    }


def _club_face(
    labels: tuple[str, ...],
    points: np.ndarray,
    club: Club,
    body: Body,
    resolved: Resolved,
    frame: LabFrame,
    rate: float,
) -> tuple[np.ndarray, dict[str, Any], np.ndarray]:
    """The face centre's path of a club found by its motion, with its face offset (the
    mapping's, or estimated now that the up axis is known), the report, and the frames the
    club's rigid body rebuilt it in while a head marker was not seen."""
    offset = resolved.mapping.face_offset_m
    if offset is None:
        offset, why = estimate_offset(labels, points, club, frame.rotation[2], rate, body)
    else:
        why = f"the face centre is {1e3 * offset:.0f} mm beyond the head cluster's centroid "
        why += "along the shaft axis, as the mapping gives"
    face = face_path(labels, points, club, offset, body)
    head_seen = np.isfinite(points[:, [labels.index(x) for x in club.head]]).all(axis=(1, 2))
    made = {
        "head": list(club.head),
        "shaft": list(club.shaft),
        "reason": club.reason,
        "face_offset_m": offset,
        "face_reason": why,
    }
    return face, made, ~head_seen & np.isfinite(face).all(axis=1)


def _segment(
    t: np.ndarray, lab: dict[str, np.ndarray], frame: LabFrame, rate: float
) -> Segmentation:
    """The segmentation in the mean plane of the whole capture."""
    model = {k: frame.to_model(p) for k, p in lab.items()}
    rough = _plane(model, np.ones(len(t), dtype=bool), ("wrist", "club"))
    centre = rough.project(np.nanmean(model["hub"], axis=0))
    flat = {k: rough.project(p) - centre for k, p in model.items()}
    return segment(t, flat["wrist"], flat["club"], flat["hub"], flat.get("ball"), rate)


def _names(labels: Any) -> str:
    if isinstance(labels, dict):
        labels = [v for v in labels.values() if v]
    if isinstance(labels, str):
        return labels
    return "/".join(str(x) for x in labels or ())


def _seen_near(p: np.ndarray, k: int) -> np.ndarray:
    """The point at frame k, or at the nearest frame where it was seen."""
    seen = np.flatnonzero(np.isfinite(p).all(axis=1))
    return np.asarray(p[seen[np.argmin(np.abs(seen - k))]])


def _plane(model: dict[str, np.ndarray], frames: np.ndarray, names: tuple[str, ...]) -> SwingPlane:
    pts = np.concatenate([model[k][frames] for k in names if k in model])
    pts = pts[np.isfinite(pts).all(axis=1)]
    if len(pts) < 3:
        raise CaptureError("too few markers seen to fit the swing plane", marker="club")
    return swing_plane(pts)


def _impact(
    t: np.ndarray,
    face: np.ndarray,
    seg: Segmentation,
    plane: SwingPlane,
    origin: np.ndarray,
    rate: float,
) -> tuple[float, float, float | None]:
    """What the capture measured at impact (recording clock): the ball line (the face's
    in-plane y then), the time, and the face's speed over the ground (None with fewer than two
    frames to measure it from).

    The speed is the face's by central differences at the frames of the last IMPACT_SPEED_S
    before impact whose differences see no frame after it (a ball slows the head within a frame
    of contact: the GEARS iron's from 40.5 to 32.8 m/s), a straight line through them carried
    to the impact instant: a model head gaining 300 m/s² is 2 % slower 1.5 frames before impact
    at 240 Hz, and the line averages the frames' noise (on 18 synthetic captures with 3 mm noise
    at 240 and 500 Hz: +0.2 % on average, 1.7 % sd, against the model's impact speed).
    """
    last = int(np.searchsorted(t, seg.t_impact, side="right")) - 2
    frames = [k for k in range(max(last, 0), 0, -1) if k + 1 < len(t)]
    frames = [k for k in frames if t[k] >= seg.t_impact - IMPACT_SPEED_S] or frames[:2]
    v = np.array([np.linalg.norm(face[k + 1] - face[k - 1]) * rate / 2.0 for k in frames])
    ok = np.isfinite(v)
    speed = None
    if ok.sum() >= 2:
        line = np.polyfit(t[frames][ok] - seg.t_impact, v[ok], 1)
        speed = float(np.polyval(line, 0.0))
    seen = np.isfinite(face).all(axis=1)
    at = np.array([np.interp(seg.t_impact, t[seen], face[seen, j]) for j in range(3)])
    return float((plane.project(at) - origin)[0]), seg.t_impact - seg.t_top, speed


def _assemble(
    source: dict[str, Any],
    resolved: Resolved,
    frame: LabFrame,
    t: np.ndarray,
    lab: dict[str, np.ndarray],
    seg: Segmentation,
) -> Capture:
    """Plane, n0 and the downswing Recording for a segmentation."""
    model = {k: frame.to_model(p) for k, p in lab.items()}
    down = (t >= seg.t_top - 1e-9) & (t < seg.t_impact)
    if down.sum() < 2:
        raise CaptureError(
            f"the downswing {seg.t_top:.4f}-{seg.t_impact:.4f} s holds {int(down.sum())} frames",
            field="segmentation",
        )
    hub_rows = model["hub"][down]
    if not np.isfinite(hub_rows).all(axis=1).any():
        raise CaptureError("the hub is not seen in the downswing", marker="hub")
    hub = np.nanmean(hub_rows, axis=0)
    # The hub moves where it is measured (the shoulders' midpoint); a hands-and-club capture's
    # is one point, fixed.
    moving = bool(np.nanmax(np.ptp(hub_rows[np.isfinite(hub_rows).all(axis=1)], axis=0)) > 0.0)
    try:
        plane = functional_plane(
            t[down], model["club"][down], model["wrist"][down], hub_rows if moving else None
        )
    except RecordingError as exc:
        raise CaptureError(exc.problem, marker="club") from None
    origin = plane.project(hub)
    # The wrist and face go to the fit; the shoulders set the hub (their markers sit on the
    # acromions, not at the model's shoulder joint: docs/model.md, "Real swings").
    marks = {k: plane.project(model[k][down]) - origin for k in ("wrist", "club")}
    track = plane.project(hub_rows) - origin if moving else None
    ts = t[down] - seg.t_top
    y_ball, impact_time, impact_speed = _impact(
        t, model["club"], seg, plane, origin, float(source["rate"])
    )
    stated = source.get("stated") or {}
    stated_time = None if stated.get("t") is None else float(stated["t"]) - seg.t_top
    if stated_time is not None and stated_time < 0.0:
        raise CaptureError(
            f"the stated speed's instant {stated['t']:.4f} s is before the top at "
            f"{seg.t_top:.4f} s",
            field="t_stated",
        )
    problem = gap_problem(ts, marks)
    if problem is not None:
        first = int(source["first_frame"]) + int(np.flatnonzero(down)[0])
        labels = resolved.to_json(frame.handedness)
        key = {"shoulder": "lead_shoulder"}.get(problem.marker, problem.marker)
        raise CaptureError(
            problem.problem + " in the downswing",
            marker=_names(labels[key]),
            frames=(first + problem.first, first + problem.last),
        )
    try:
        recording = Recording(
            t=ts,
            wrist=marks["wrist"],
            club=marks["club"],
            phi=plane.phi,
            plane_residual_mm=plane.residual_mm,
            hub=track,
            y_ball=y_ball,
            impact_time=impact_time,
            impact_speed=impact_speed,
            stated_speed=stated.get("speed"),
            stated_time=stated_time,
        )
    except RecordingError as exc:
        if exc.field in ("stated_speed", "stated_time"):
            field = {"stated_time": "t_stated"}.get(exc.field, exc.field)
            raise CaptureError(exc.problem, field=field) from None
        first = int(source["first_frame"]) + int(np.flatnonzero(down)[0])
        frames = None if exc.row is None else (first + exc.row - 1, first + exc.row - 1)
        labels = resolved.to_json(frame.handedness)
        key = {"shoulder": "lead_shoulder"}.get(exc.field or "", exc.field or "")
        marker = _names(labels[key]) if key in labels else exc.field
        raise CaptureError(exc.problem, marker=marker, frames=frames) from None
    return Capture(source, resolved, frame, t, lab, seg, plane, hub, recording)
