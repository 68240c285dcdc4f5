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
re-segmented at times a coach sets (:meth:`Capture.resegment`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from sim.capture.c3dfile import read_c3d
from sim.capture.errors import CaptureError
from sim.capture.frame import LabFrame, lab_frame
from sim.capture.mapping import BUILT_IN, Handedness, MarkerMap, Resolved, choose, derive
from sim.capture.markers import MarkerData
from sim.capture.segment import Segmentation, make, peak_speed, segment
from sim.capture.sniff import sniff
from sim.capture.trc import read_trc
from sim.gaps import gap_problem, runs
from sim.recording import Recording, RecordingError, SwingPlane, swing_plane

#: How far a fit may move the model's t = 0 from the segmented top (s): the segmentation's
#: top is within 10 ms of the truth on noisy captures; the fitted one within a millisecond.
T_TOP_WINDOW = 0.03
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
    there; ``recording`` the downswing as a fit takes it.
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
        }

    # -- storage -------------------------------------------------------------------------

    def to_json(self) -> dict[str, Any]:
        """JSON-ready: everything needed to rebuild this capture exactly (floats in full
        precision, ``null`` for points not seen), plus the results a page shows."""
        return {
            "source": self.source,
            "mapping": self.resolved.mapping.to_json(),
            "labels_used": self.resolved.to_json(self.frame.handedness),
            "frame": self.frame.to_json(),
            "rate": self.source["rate"],
            "lab": {k: _rows(p) for k, p in self.lab.items()},
            "segmentation": self.segmentation.to_json(),
            "plane": {
                "phi": self.plane.phi,
                "plane_residual_mm": self.plane.residual_mm,
                "plane_to_lab": self.plane_to_lab().tolist(),
            },
            "dropped": self.dropped(),
            "recording": self.recording.to_json(),
        }

    @classmethod
    def from_json(cls, obj: dict[str, Any]) -> Capture:
        """Rebuild a stored capture (the segmentation as stored)."""
        try:
            seg = obj["segmentation"]
            frame = obj["frame"]
            mapping = MarkerMap.from_json(obj["mapping"])
            source = dict(obj["source"])
            lab = {k: _points(v, k) for k, v in obj["lab"].items()}
            t = np.arange(len(lab["club"])) / float(source["rate"])
            resolved = choose(mapping, source["labels"], frame["handedness"])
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
        return _assemble(source, resolved, labframe, t, lab, segmentation)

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
        return _assemble(self.source, self.resolved, self.frame, self.t, self.lab, new)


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
) -> Capture:
    """Import a whole-swing capture (see the module).

    ``data`` the file's bytes (C3D or TRC) or markers already read; ``mapping`` a
    :class:`MarkerMap`, a built-in's name or None for the first built-in that fits;
    ``handedness`` ``right``/``left`` or None to read it off the swing; ``up_axis``
    (``z``, ``-y`` ...) or None to read it; ``units`` (``mm``, ``m``) overriding the file's;
    ``t_top``/``t_impact`` (s from the first frame) overriding the segmentation.  Every
    problem is a one-line :class:`CaptureError`.
    """
    markers = data if isinstance(data, MarkerData) else read_markers(data, units)
    if isinstance(mapping, str):
        if mapping not in BUILT_IN:
            raise CaptureError(
                f"unknown mapping {mapping!r} (built in: {', '.join(BUILT_IN)})", field="mapping"
            )
        mapping = BUILT_IN[mapping]
    resolved = choose(mapping, markers.labels, handedness)
    core = derive(resolved, None, markers.labels, markers.points)
    for name in ("club", "hub"):
        if not np.isfinite(core[name]).all(axis=1).any():
            labels = resolved.club if name == "club" else resolved.hub or resolved.shoulders
            raise CaptureError(f"the {name} is not seen in any frame", marker=_names(labels))
    peak, velocity = peak_speed(core["club"], markers.rate)
    hub_at, head_at = _seen_near(core["hub"], peak), _seen_near(core["club"], peak)
    frame = lab_frame(hub_at, head_at, velocity[peak], peak / markers.rate, up_axis, handedness)
    if handedness is None:
        resolved = choose(resolved.mapping, markers.labels, frame.handedness)
    lab = derive(resolved, frame.handedness, markers.labels, markers.points)
    lab = {k: lab[k] for k in POINTS if k in lab}
    for name in ("wrist", "lead_shoulder"):
        if name in lab and not np.isfinite(lab[name]).all(axis=1).any():
            raise CaptureError(
                f"the {name.replace('_', ' ')} is not seen in any frame",
                marker=_names(resolved.to_json(frame.handedness)[name]),
            )
    source = {
        "format": markers.source,
        "rate": markers.rate,
        "first_frame": markers.first_frame,
        "n_frames": markers.n_frames,
        "units": markers.units,
        "labels": list(markers.labels),
    }
    t = markers.t
    model = {k: frame.to_model(p) for k, p in lab.items()}
    rough = _plane(model, np.ones(len(t), dtype=bool), ("wrist", "club"))
    centre = rough.project(np.nanmean(model["hub"], axis=0))
    flat = {k: rough.project(p) - centre for k, p in model.items()}
    seg = segment(t, flat["wrist"], flat["club"], flat["hub"], flat.get("ball"), markers.rate)
    if t_top is not None or t_impact is not None:
        seg = make(
            t,
            seg.t_top if t_top is None else float(t_top),
            seg.t_impact if t_impact is None else float(t_impact),
            seg.top_reason if t_top is None else "given",
            seg.impact_reason if t_impact is None else "given",
            given=True,
        )
    return _assemble(source, resolved, frame, t, lab, seg)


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
    plane = _plane(model, down, ("wrist", "club", "lead_shoulder"))
    hub_rows = model["hub"][down]
    hub_rows = hub_rows[np.isfinite(hub_rows).all(axis=1)]
    if not len(hub_rows):
        raise CaptureError("the hub is not seen in the downswing", marker="hub")
    hub = hub_rows.mean(axis=0)
    origin = plane.project(hub)
    marks = {
        k: plane.project(model[src][down]) - origin
        for k, src in (("wrist", "wrist"), ("club", "club"), ("shoulder", "lead_shoulder"))
        if src in model
    }
    ts = t[down] - seg.t_top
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
            shoulder=marks.get("shoulder"),
            phi=plane.phi,
            plane_residual_mm=plane.residual_mm,
        )
    except RecordingError as exc:
        first = int(source["first_frame"]) + int(np.flatnonzero(down)[0])
        frames = None if exc.row is None else (first + exc.row - 1, first + exc.row - 1)
        labels = resolved.to_json(frame.handedness)
        key = {"shoulder": "lead_shoulder"}.get(exc.field or "", exc.field or "")
        marker = _names(labels[key]) if key in labels else exc.field
        raise CaptureError(exc.problem, marker=marker, frames=frames) from None
    return Capture(source, resolved, frame, t, lab, seg, plane, hub, recording)
