"""Marker mappings: which of a file's labels are the lead wrist, the club, the shoulders, the hub.

A :class:`MarkerMap` is plain data (JSON), so that a coach can save his lab's and pick it at
upload.  Slots are anatomical (``left_wrist``, ``right_wrist``, ``left_shoulder``,
``right_shoulder``); the golfer's handedness picks the lead side (a right-hander leads with
his left).  Each label in a slot may list alternatives separated by ``|`` (the first one the
file has is used).  Labels match whatever the case, blanks, ``_ - .`` and a
``Subject:`` prefix (Vicon Nexus and OptiTrack Motive prefix the subject's name).

- ``left_wrist``/``right_wrist``: one label, or two averaged (a wrist bar's radial and ulnar
  markers, whose midpoint is the wrist joint);
- ``club``: one label on the face centre, or two on the shaft, grip side first, the face
  centre ``face_offset_m`` beyond the second along the shaft line;
- ``left_shoulder``/``right_shoulder``: acromion markers; their midpoint is n0 (the hub), the
  lead one stands for the shoulder joint, their line gives the shoulder turn;
- ``hub``: optional, one label or two averaged, overriding the shoulders' midpoint;
- ``ball``: optional; with it impact is the club's crossing of the ball line.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from sim.capture.errors import CaptureError

Handedness = Literal["right", "left"]
Label = str
#: File labels listed in an error before "... and N more".
LABELS_SHOWN = 60
SIDES = ("left", "right")


def lead_side(handedness: Handedness) -> str:
    """The side a golfer leads with: a right-hander's left."""
    return "left" if handedness == "right" else "right"


def other(handedness: Handedness) -> Handedness:
    return "left" if handedness == "right" else "right"


def _normal(label: str) -> str:
    """A label as matched: no subject prefix, case, blanks or ``_ - .``."""
    return re.sub(r"[\s_\-.]", "", label.rsplit(":", 1)[-1]).casefold()


class MarkerMap(BaseModel):
    """A marker mapping (see the module)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str = Field(min_length=1, max_length=64)
    left_wrist: tuple[Label, ...] | None = Field(default=None, min_length=1, max_length=2)
    right_wrist: tuple[Label, ...] | None = Field(default=None, min_length=1, max_length=2)
    left_shoulder: Label | None = None
    right_shoulder: Label | None = None
    club: tuple[Label, ...] = Field(min_length=1, max_length=2)
    face_offset_m: float = Field(default=0.0, ge=-0.5, le=0.5, allow_inf_nan=False)
    hub: tuple[Label, ...] | None = Field(default=None, min_length=1, max_length=2)
    ball: Label | None = None

    @field_validator("left_wrist", "right_wrist", "club", "hub", mode="before")
    @classmethod
    def _one_or_list(cls, v: object) -> object:
        return (v,) if isinstance(v, str) else v

    @field_validator(
        "left_wrist", "right_wrist", "left_shoulder", "right_shoulder", "club", "hub", "ball"
    )
    @classmethod
    def _labels_non_empty(cls, v: str | tuple[str, ...] | None) -> str | tuple[str, ...] | None:
        for label in (v,) if isinstance(v, str) else v or ():
            if not all(_normal(a) for a in label.split("|")) or len(label) > 200:
                raise ValueError(f"{label!r} is not a label (or |-separated alternatives)")
        return v

    @classmethod
    def from_json(cls, obj: object) -> MarkerMap:
        """Validate JSON data (a dict or a JSON string); errors name the field, one line."""
        try:
            if isinstance(obj, str | bytes):
                return cls.model_validate_json(obj)
            return cls.model_validate(obj)
        except ValidationError as exc:
            err = exc.errors()[0]
            where = ".".join(str(p) for p in err["loc"]) or "mapping"
            raise CaptureError(err["msg"], field=f"mapping.{where}") from None

    def to_json(self) -> dict[str, object]:
        return self.model_dump(mode="json")


#: The club-head labels the built-in mappings look for.
CLUB_HEAD = "ClubHead|Club|CH|ClubFace|Head_Club"
BALL = "Ball|GolfBall"

BUILT_IN: dict[str, MarkerMap] = {
    m.name: m
    for m in (
        # Vicon plug-in gait upper body (also the Human Body Model's LSHO/RSHO).
        MarkerMap(
            name="plug-in-gait",
            left_wrist=("LWRA", "LWRB"),
            right_wrist=("RWRA", "RWRB"),
            left_shoulder="LSHO",
            right_shoulder="RSHO",
            club=(CLUB_HEAD,),
            ball=BALL,
        ),
        # OptiTrack Motive's skeleton marker sets and Qualisys's animation/sports sets.
        MarkerMap(
            name="motive",
            left_wrist=("LWristIn", "LWristOut"),
            right_wrist=("RWristIn", "RWristOut"),
            left_shoulder="LShoulderTop",
            right_shoulder="RShoulderTop",
            club=(CLUB_HEAD,),
            ball=BALL,
        ),
        # OpenSim's full-body (Rajagopal 2015) marker set, as TRC files for OpenSim carry it.
        MarkerMap(
            name="opensim",
            left_wrist=("LFAradius", "LFAulna"),
            right_wrist=("RFAradius", "RFAulna"),
            left_shoulder="LACR",
            right_shoulder="RACR",
            club=(CLUB_HEAD,),
            ball=BALL,
        ),
    )
}


def _listing(labels: Sequence[str]) -> str:
    shown = ", ".join(labels[:LABELS_SHOWN])
    more = len(labels) - LABELS_SHOWN
    return shown + (f" and {more} more" if more > 0 else "")


@dataclass(frozen=True)
class Resolved:
    """A mapping applied to one file: the file's labels behind each slot (None: not mapped
    or not in the file; the hub None means the shoulders' midpoint)."""

    mapping: MarkerMap
    wrists: dict[str, tuple[str, ...] | None]
    shoulders: dict[str, str | None]
    club: tuple[str, ...]
    hub: tuple[str, ...] | None
    ball: str | None

    def to_json(self, handedness: Handedness) -> dict[str, object]:
        lead, trail = lead_side(handedness), lead_side(other(handedness))
        wrist = self.wrists[lead]
        return {
            "wrist": None if wrist is None else list(wrist),
            "club": list(self.club),
            "lead_shoulder": self.shoulders[lead],
            "trail_shoulder": self.shoulders[trail],
            "hub": None if self.hub is None else list(self.hub),
            "ball": self.ball,
        }


class _Finder:
    """Looks labels up in one file's labels."""

    def __init__(self, labels: Sequence[str]) -> None:
        self.index: dict[str, list[str]] = {}
        for label in labels:
            self.index.setdefault(_normal(label), []).append(label)

    def find(self, pattern: str | None) -> str | None:
        for alternative in (pattern or "").split("|") if pattern else ():
            hits = self.index.get(_normal(alternative), [])
            if len(hits) > 1:
                raise CaptureError(
                    f"labels {', '.join(hits)} all match {alternative!r}: give a mapping "
                    "with the exact label",
                    marker=alternative,
                )
            if hits:
                return hits[0]
        return None

    def find_all(self, patterns: Sequence[str] | None) -> tuple[tuple[str, ...] | None, list[str]]:
        """The labels of every pattern, or None and the patterns not found."""
        if patterns is None:
            return None, []
        found = [self.find(p) for p in patterns]
        missing = [p for p, f in zip(patterns, found) if f is None]
        return (None, missing) if missing else (tuple(str(f) for f in found), [])


def resolve(
    mapping: MarkerMap, labels: Sequence[str], handedness: Handedness | None
) -> tuple[Resolved | None, list[str]]:
    """The file labels behind each slot, or None and what the file lacks: the club, the hub
    (or both shoulders) and the lead wrist (either wrist when ``handedness`` is unknown)."""
    finder = _Finder(labels)
    missing: list[str] = []
    club, lacks = finder.find_all(mapping.club)
    missing += lacks
    shoulders = {side: finder.find(getattr(mapping, f"{side}_shoulder")) for side in SIDES}
    hub, lacks = finder.find_all(mapping.hub)
    missing += lacks
    if mapping.hub is None:
        for side in SIDES:
            if shoulders[side] is None:
                missing.append(getattr(mapping, f"{side}_shoulder") or f"{side} shoulder")
    wrists: dict[str, tuple[str, ...] | None] = {}
    wrist_lacks: dict[str, list[str]] = {}
    for side in SIDES:
        patterns = getattr(mapping, f"{side}_wrist")
        wrists[side], wrist_lacks[side] = finder.find_all(patterns)
        if patterns is None:
            wrist_lacks[side] = [f"{side} wrist"]
    if handedness is not None:
        missing += wrist_lacks[lead_side(handedness)]
    elif wrists["left"] is None and wrists["right"] is None:
        missing += wrist_lacks["left"] + wrist_lacks["right"]
    if missing or club is None:
        return None, missing
    return Resolved(mapping, wrists, shoulders, club, hub, finder.find(mapping.ball)), []


def choose(
    mapping: MarkerMap | None, labels: Sequence[str], handedness: Handedness | None
) -> Resolved:
    """Resolve ``mapping``, or without one the first built-in mapping that fits the file.

    A missing label is an error listing the labels the file has.
    """
    candidates = [mapping] if mapping is not None else list(BUILT_IN.values())
    lacks = []
    for m in candidates:
        resolved, missing = resolve(m, labels, handedness)
        if resolved is not None:
            return resolved
        lacks.append(f"{m.name} lacks {', '.join(missing)}")
    what = (
        lacks[0] if mapping is not None else "no built-in mapping fits (" + "; ".join(lacks) + ")"
    )
    raise CaptureError(f"{what}; the file has {_listing(labels)}", field="mapping")


def derive(
    resolved: Resolved,
    handedness: Handedness | None,
    labels: Sequence[str],
    points: np.ndarray,
) -> dict[str, np.ndarray]:
    """Lab trajectories (frames, 3) of the derived points: ``club`` (face centre), ``hub``,
    ``ball``, the shoulders as ``left_shoulder``/``right_shoulder`` and, with ``handedness``,
    ``wrist`` (the lead wrist), ``lead_shoulder`` and ``trail_shoulder``.  A derived point is
    missing (NaN) in a frame where any marker it is made of is."""
    column = {label: i for i, label in enumerate(labels)}

    def mean(names: Sequence[str]) -> np.ndarray:
        return np.asarray(np.mean([points[:, column[n]] for n in names], axis=0))

    out: dict[str, np.ndarray] = {}
    if len(resolved.club) == 1:
        out["club"] = mean(resolved.club)
    else:
        grip, head = (points[:, column[n]] for n in resolved.club)
        shaft = head - grip
        length = np.linalg.norm(shaft, axis=1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            out["club"] = head + resolved.mapping.face_offset_m * shaft / length
    for side in SIDES:
        label = resolved.shoulders[side]
        if label is not None:
            out[f"{side}_shoulder"] = points[:, column[label]]
    if resolved.ball is not None:
        out["ball"] = points[:, column[resolved.ball]]
    if resolved.hub is not None:
        out["hub"] = mean(resolved.hub)
    else:
        out["hub"] = 0.5 * (out["left_shoulder"] + out["right_shoulder"])
    if handedness is not None:
        lead, trail = lead_side(handedness), lead_side(other(handedness))
        wrist = resolved.wrists[lead]
        if wrist is None:
            raise CaptureError(
                f"a {handedness}-handed golfer leads with his {lead} wrist, which mapping "
                f"{resolved.mapping.name!r} does not find; the file has {_listing(labels)}",
                field=f"mapping.{lead}_wrist",
            )
        out["wrist"] = mean(wrist)
        for name, side in (("lead_shoulder", lead), ("trail_shoulder", trail)):
            if f"{side}_shoulder" in out:
                out[name] = out[f"{side}_shoulder"]
    return out
