"""Recorded swings: wrist, club-head (and shoulder) positions in the swing plane.

A :class:`Recording` holds what a fit compares a model with: times ``t`` (s) from the start
of the downswing, nominally every 10 ms, and positions in swing-plane coordinates (m) with
origin n0 (Sharp's hub, at the base of the neck), ``y`` horizontal toward the target and
``z`` up the inclined plane.  It is read from CSV, from JSON (2-D, or 3-D lab markers, whose
plane is fitted here) and validated on construction so that nothing downstream meets a
recording no golfer could have produced.

A marker not seen in a sample is a gap: NaN in both of its coordinates (an empty pair of
cells in CSV, ``null`` in JSON).  Gaps are allowed within the rules of :mod:`sim.gaps`; a fit
drops them from its residuals.

Angle convention (shared by the whole project): a direction at angle θ is
``(sin θ, -cos θ)`` in (y, z); θ = 0 hangs straight down and θ grows in the downswing sense.
"""

from __future__ import annotations

import json
import math
import operator
import re
import reprlib
import sys
from collections import Counter
from dataclasses import dataclass, replace
from typing import Any, NoReturn

import numpy as np

from sim.gaps import gap_problem, missing

MAX_SAMPLES = 100_000
MIN_SAMPLES = 8
# A recording has at most seven columns; a header or object far wider is not a recording,
# and the cap keeps the work (and the error message) bounded whatever the upload holds.
MAX_COLUMNS = 256
COLUMNS = ("t", "wrist_y", "wrist_z", "club_y", "club_z")
SHOULDER_COLUMNS = ("shoulder_y", "shoulder_z")
#: The hub's track, an optional column pair beside the markers: where n0 was at each sample
#: when the golfer's hub moved (a capture's), the base motion a fit prescribes.
HUB_COLUMNS = ("hub_y", "hub_z")
#: What a capture measured at impact, and a club-head speed another instrument stated (a
#: launch monitor's, or the capture system's own report) with the instant it applies to:
#: optional scalars of the 2-D JSON form.
IMPACT_KEYS = ("y_ball", "impact_time", "impact_speed", "stated_speed", "stated_time")
#: Markers a recording may hold, each a (y, z) column pair.  A full swing has wrist and club
#: (and the shoulder when captured); the elementary swings of a session have no club: shoulder
#: and wrist (torso-arms) or the shoulder alone (torso).
MARKERS = ("shoulder", "wrist", "club")
#: What a reader requires unless told otherwise: a full swing.
FULL_SWING = ("wrist", "club")

# Time axis.  ``t`` counts from the start of the downswing (the top of the backswing), and a
# downswing lasts 0.1 s to 1.5 s to impact (a full swing about 0.25 s, a slow pitch or an arm
# swing without a club longer); so the first sample lies within one downswing of t = 0.
# Capture systems sample at 50 Hz (video) to 10 kHz (high-speed cameras): a sample spacing
# outside 0.1-20 ms is a unit or clock mistake.
DURATION = (0.1, 1.5)
SPACING = (1e-4, 0.02)

# Time base: a motion-capture clock drops or doubles frames; more than 10 % jitter in the
# spacing means samples are missing, and a fit would weight the swing unevenly.
SPACING_TOLERANCE = 0.10

# Segment lengths (m) a human arm and a golf club can have, with margin for marker
# placement (markers sit on the skin and shaft, a few cm off the joint centres):
# - wrist to club-face centre: the paper's golfers have |z5| = 1.06-1.10 m; a lob wedge's
#   face is about 0.8 m below the wrist, a 48 in long-drive driver about 1.2 m; 0.5 m admits
#   junior clubs.
CLUB_LENGTH = (0.5, 1.6)
# - n0 to wrist: arm length (shoulder joint to wrist, |z2| = 0.72-0.85 m in the paper) plus
#   or minus the shoulder joint's distance from n0 (about 0.2 m, half the shoulder breadth).
HUB_WRIST = (0.3, 1.3)
# - shoulder joint to wrist: the arm itself, children to the tallest adults.
ARM_LENGTH = (0.4, 1.1)
# - n0 to shoulder joint: half the biacromial breadth is 0.17-0.23 m in adults.
HUB_SHOULDER_MAX = 0.5
# - the hub's travel from n0: a golfer's shoulders shift 5-15 cm in a downswing.
HUB_TRAVEL_MAX = 0.5
# - a club head at impact: a long-drive record is under 70 m/s.
IMPACT_SPEED_MAX = 100.0
# A club is rigid and the lead arm nearly straight: shaft flex shortens the wrist-to-head
# chord by well under 1 cm.  A length whose spread (max - min) exceeds 25 % of its median is
# a swapped or mislabelled marker, not a swing.
RIGIDITY_TOLERANCE = 0.25

# 3-D markers: a capture volume is a few metres across and its origin on the floor nearby,
# so a coordinate beyond 100 m is a unit mistake (millimetres read as metres).  No marker is
# further from n0 than the arm and club together reach (HUB_WRIST + CLUB_LENGTH, rounded up).
# The markers sweep arcs of 0.15 m (the shoulder joint alone, in a torso swing) to 1.6 m
# radius, so their RMS spread across the line of best fit is at least about 15 mm: under 10 mm
# (three times a capture system's noise) they lie along a line and no plane is determined.
LAB_EXTENT = 100.0
REACH = 3.0
MIN_PLANE_SPREAD = 0.01

# The swing plane contains the target line to within the stance's few tens of degrees; a
# plane whose horizontal is further than 45 deg from lab x means the lab axes are mislabelled.
MAX_PLANE_YAW_COS = math.cos(math.radians(45.0))


class RecordingError(ValueError):
    """A recording that cannot be read or could not come from a golfer.

    ``row`` is the 1-based data row (sample) number or None, ``field`` the column or key
    name (for segment checks the marker at fault: ``wrist``, ``club``, ``shoulder``) or None;
    ``problem`` is the message alone.  ``str()`` reads "row 7, column club_z: <problem>".
    """

    def __init__(self, problem: str, row: int | None = None, field: str | None = None):
        # Plain Python types whatever the caller passes (a numpy index, say): the error ends
        # up in JSON payloads and logs.
        self.row = None if row is None else operator.index(row)
        self.field = None if field is None else str(field)
        self.problem = str(problem)
        where = [f"row {self.row}"] * (row is not None)
        where += [f"column {self.field}"] * (field is not None)
        super().__init__(": ".join([", ".join(where), self.problem]) if where else self.problem)


def _read_only(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64)
    a.setflags(write=False)
    return a


def _check_finite(a: np.ndarray, names: tuple[str, ...] | str, gaps: bool = False) -> None:
    """Raise naming the first non-finite value; ``names`` per column or one for the array.

    With ``gaps`` a row that is NaN throughout is a gap, not an error."""
    bad = ~np.isfinite(a)
    if gaps and a.ndim == 2:
        bad &= ~np.isnan(a).all(axis=1, keepdims=True)
    if bad.any():
        index = np.argwhere(bad)[0]
        name = names if isinstance(names, str) else names[index[1]]
        value = float(a[tuple(index)])
        raise RecordingError(f"{value!r} is not finite", row=int(index[0]) + 1, field=name)


def _is_number_type(k: type) -> bool:
    return issubclass(k, (int, float, np.integer, np.floating)) and not issubclass(
        k, (bool, np.bool_)
    )


def _is_number(v: Any) -> bool:
    return _is_number_type(type(v))


def _as_points(
    values: Any,
    name: str,
    width: int,
    n: int | None = None,
    columns: tuple[str, ...] | None = None,
    gaps: bool = False,
) -> np.ndarray:
    """Convert JSON/array data to an (n, width) float array, or (n,) when width is 0.

    ``n`` is the length required (that of ``t``); ``columns`` name the columns in errors;
    ``gaps`` admits rows that are NaN throughout (gaps).
    """
    if isinstance(values, np.ndarray):
        a = values
        if a.size and a.dtype.kind not in "iuf":
            raise RecordingError(f"values of type {a.dtype} are not numbers", field=name)
    else:
        a = _numbers(values, name)
    shape = (len(a),) if width == 0 else (len(a), width)
    if a.ndim != len(shape) or a.shape[1:] != shape[1:]:
        what = "a list of numbers" if width == 0 else f"a list of [{', '.join('xyz'[:width])}]"
        raise RecordingError(f"must be {what}, got shape {a.shape}", field=name)
    if len(a) > MAX_SAMPLES:
        raise RecordingError(f"{len(a)} samples, more than the {MAX_SAMPLES} allowed", field=name)
    if n is not None and len(a) != n:
        raise RecordingError(
            f"{len(a)} samples where t has {n}", row=min(len(a), n) + 1, field=name
        )
    a = a.astype(np.float64)
    _check_finite(a if width else a[:, None], columns or name, gaps)
    return a


def _numbers(values: Any, name: str) -> np.ndarray:
    """JSON data (nested lists) as an array of numbers, each value checked.

    Strings and booleans are not measurements even where numpy would coerce them (it reads
    [1.0, "x"] as strings and [True, 0.5] as floats), so the values are looked at before numpy
    converts them: read as strings, ``["x" * 5000, "", "", ...]`` would make every cell as wide
    as the widest, gigabytes from a megabyte.  The types are collected first because a Python
    loop over 10^5 rows is slow.
    """
    if isinstance(values, list | tuple) and len(values) > MAX_SAMPLES:
        raise RecordingError(
            f"{len(values)} samples, more than the {MAX_SAMPLES} allowed", field=name
        )
    try:
        cells = np.asarray(values, dtype=object)
    except ValueError as exc:  # ragged nested lists
        raise RecordingError(f"rows of unequal shape ({exc})", field=name) from None
    if cells.ndim == 0:
        raise RecordingError(f"must be a list, got {reprlib.repr(values)}", field=name)
    if not cells.size:
        return np.zeros(cells.shape)
    rows = cells.reshape(len(cells), -1)
    if not all(map(_is_number_type, set(map(type, rows.ravel())))):
        i = next(i for i, row in enumerate(rows) if not all(map(_is_number, row)))
        v = next(v for v in rows[i] if not _is_number(v))
        raise RecordingError(f"{reprlib.repr(v)} is not a number", row=i + 1, field=name)
    try:
        return cells.astype(np.float64)
    except OverflowError:  # an integer of more than 308 digits
        i = next(i for i, row in enumerate(rows) if any(abs(v) > sys.float_info.max for v in row))
        raise RecordingError("an integer overflows a 64-bit float", row=i + 1, field=name) from None


def plane_angle(v: np.ndarray) -> np.ndarray:
    """Angle θ of (y, z) vectors (the last axis) in the convention direction = (sin θ, -cos θ)."""
    theta: np.ndarray = np.arctan2(v[..., 0], -v[..., 1])
    return theta


@dataclass(frozen=True, eq=False)
class Recording:
    """A swing recorded in the swing plane (SI units).

    ``t`` (n,) s from the start of the downswing; ``wrist``, ``club`` (n, 2) positions (y, z)
    in m of the wrist joint and the club-face centre relative to n0; ``shoulder`` (n, 2) the
    lead shoulder joint; ``phi`` the plane's inclination to the vertical (rad) and
    ``plane_residual_mm`` the RMS out-of-plane residual (mm), both set only by a 3-D fit.
    ``y_ball``, ``impact_time`` and ``impact_speed`` are what a capture measured at impact (the
    ball line, m; s on this clock; m/s); ``stated_speed`` is a club-head speed another
    instrument stated (a launch monitor's, m/s), at ``stated_time`` on this clock (s), or at
    impact when that is None.
    A marker not recorded is None: a full swing has wrist and club, an elementary swing
    shoulder and wrist, or the shoulder alone (a club needs the wrist it hangs from).
    A marker's rows may be NaN where it was not seen (gaps, within :mod:`sim.gaps`'s rules).
    Arrays are read-only float64.  Construction validates; errors are :class:`RecordingError`.
    """

    t: np.ndarray
    wrist: np.ndarray | None
    club: np.ndarray | None
    shoulder: np.ndarray | None = None
    phi: float | None = None
    plane_residual_mm: float | None = None
    hub: np.ndarray | None = None
    y_ball: float | None = None
    impact_time: float | None = None
    impact_speed: float | None = None
    stated_speed: float | None = None
    stated_time: float | None = None

    def __post_init__(self) -> None:
        t = _as_points(self.t, "t", 0)
        n = len(t)
        arrays = {name: getattr(self, name) for name in MARKERS if getattr(self, name) is not None}
        _check_markers(tuple(arrays))
        pts = {}
        for name, values in arrays.items():
            pts[name] = _as_points(values, name, 2, n, (f"{name}_y", f"{name}_z"), gaps=True)
        if n < MIN_SAMPLES:
            raise RecordingError(f"{n} samples, fewer than the {MIN_SAMPLES} needed", field="t")
        _check_start(t)
        with np.errstate(over="ignore", invalid="ignore"):  # a wild axis is refused just below
            _check_time(t)
        _check_rate_and_duration(t)
        gap = gap_problem(t, pts)
        if gap is not None:
            raise RecordingError(gap.problem, row=gap.first + 1, field=gap.marker)
        _check_segments(pts)
        hub = (
            None
            if self.hub is None
            else _check_hub(_as_points(self.hub, "hub", 2, n, HUB_COLUMNS, True))
        )
        bounds = (
            ("phi", 0.0, math.pi / 2),
            ("plane_residual_mm", 0.0, math.inf),
            ("y_ball", -REACH, REACH),
            ("impact_time", float(t[-1]), float(t[0]) + DURATION[1]),
            ("impact_speed", 0.0, IMPACT_SPEED_MAX),
            ("stated_speed", 0.0, IMPACT_SPEED_MAX),
            ("stated_time", float(t[0]), float(t[0]) + DURATION[1]),
        )
        for name, lo, hi in bounds:
            value = getattr(self, name)
            if value is not None and not (
                _is_number(value) and math.isfinite(value) and lo <= value <= hi
            ):
                raise RecordingError(f"{value!r} is outside [{lo:.6g}, {hi:.6g}]", field=name)
            if value is not None:
                object.__setattr__(self, name, float(value))
        if self.stated_time is not None and self.stated_speed is None:
            raise RecordingError("a stated instant needs the speed stated", field="stated_time")
        object.__setattr__(self, "t", _read_only(t))
        for name, a in pts.items():
            object.__setattr__(self, name, _read_only(a))
        if hub is not None:
            object.__setattr__(self, "hub", _read_only(hub))

    # -- properties -----------------------------------------------------------------------

    @property
    def n(self) -> int:
        """Number of samples."""
        return len(self.t)

    @property
    def markers(self) -> tuple[str, ...]:
        """The markers recorded, in :data:`MARKERS` order."""
        return tuple(name for name in MARKERS if getattr(self, name) is not None)

    def full_swing(self, what: str) -> tuple[np.ndarray, np.ndarray]:
        """The wrist and club markers, or a :class:`RecordingError` saying ``what`` needs them."""
        self.require(FULL_SWING, what)
        assert self.wrist is not None and self.club is not None  # for the type checker
        return self.wrist, self.club

    def require(self, markers: tuple[str, ...], what: str) -> None:
        """Raise, naming the first missing marker, unless all of ``markers`` are recorded."""
        for name in markers:
            if getattr(self, name) is None:
                raise RecordingError(f"{what} needs the {name} marker", field=name)

    @property
    def dt(self) -> float:
        """Median sample spacing (s)."""
        return float(np.median(np.diff(self.t)))

    @property
    def dropped(self) -> np.ndarray:
        """(n,) True at samples where some marker was not seen (gaps)."""
        gap = np.zeros(self.n, dtype=bool)
        for name in self.markers:
            gap |= missing(getattr(self, name))
        return gap

    def with_noise(self, sigma_m: float, seed: int = 0) -> Recording:
        """A copy with independent Gaussian noise of ``sigma_m`` (m) on every coordinate."""
        rng = np.random.default_rng(seed)

        def noisy(a: np.ndarray | None) -> np.ndarray | None:
            return None if a is None else a + rng.normal(0.0, sigma_m, a.shape)

        return replace(
            self, wrist=noisy(self.wrist), club=noisy(self.club), shoulder=noisy(self.shoulder)
        )

    def arm_club_angles(self) -> tuple[np.ndarray, np.ndarray]:
        """Absolute arm and club angles (rad), unwrapped, for the arm-club models.

        Arm angle: direction n0 -> wrist; club angle: direction wrist -> club-face centre; both
        in the convention direction = (sin θ, -cos θ), θ = 0 hanging down, positive in the
        downswing sense.  Branches: the first arm angle lies in (-3π/2, π/2], which keeps a
        top-of-backswing arm (-2.79 rad in Table 1, or past vertical as far as pointing
        horizontally at the target) negative and a recording starting past the bottom
        positive; the first wrist cock (club - arm) lies in (-π, π], so Table 1's cocked club
        comes back as -2.792 - 2.242 = -5.034 rad.  Both are then unwrapped in time.
        Gaps (NaN) stay gaps; the branches are those of the first sample seeing both markers.
        """
        wrist, club_marker = self.full_swing("arm and club angles")
        arm = _unwrap_seen(plane_angle(wrist))
        club = _unwrap_seen(plane_angle(club_marker - wrist))
        first = int(np.flatnonzero(np.isfinite(club))[0])
        arm -= 2.0 * np.pi * np.ceil((arm[first] - np.pi / 2) / (2.0 * np.pi))
        club -= 2.0 * np.pi * np.ceil((club[first] - arm[first] - np.pi) / (2.0 * np.pi))
        return arm, club

    # -- CSV ------------------------------------------------------------------------------

    @classmethod
    def from_csv(cls, text: str, markers: tuple[str, ...] = FULL_SWING) -> Recording:
        """Read ``t,wrist_y,wrist_z,club_y,club_z[,shoulder_y,shoulder_z]`` (any order).

        ``markers`` are the marker pairs required (a full swing's wrist and club unless told
        otherwise); other pairs of :data:`MARKERS` are read when present.  Values are ASCII
        decimal numbers (``-0.25``, ``1e-3``); other digits (Arabic-Indic, full-width) and
        Python's ``1_000`` are refused, not read as numbers.
        """
        lines = text.lstrip("\ufeff").splitlines()
        while lines and not lines[-1].strip():
            lines.pop()
        if not lines:
            raise RecordingError("empty CSV: no header")
        if len(lines) - 1 > MAX_SAMPLES:
            raise RecordingError(f"{len(lines) - 1} rows, more than the {MAX_SAMPLES} allowed")
        header = [h.strip() for h in lines[0].split(",", MAX_COLUMNS)]
        if len(header) > MAX_COLUMNS:
            raise RecordingError(f"more than the {MAX_COLUMNS} columns allowed in the header")
        columns = _check_header(header, markers)
        rows = lines[1:]
        cell = f"(?:{_NUMBER}|[ \\t]*+)"  # an empty cell is a gap
        pattern = re.compile(f"{cell}(?:,{cell}){{{len(header) - 1}}}", _NUMBER_FLAGS)
        for r, line in enumerate(rows, start=1):
            if pattern.fullmatch(line) is None:
                _raise_bad_row(line, r, header)
        # Every cell is a number between blanks (the pattern says so), or blanks alone.  Python
        # converts them one by one: numpy's string arrays are as wide as the widest cell for
        # every cell, so one cell of 3 000 blanks in a 1 MB file would take gigabytes.
        cells = ",".join(rows).replace(" ", "").replace("\t", "").split(",") if rows else []
        shape = (len(rows), len(header))
        empty = np.fromiter(map(operator.not_, cells), bool, len(cells)).reshape(shape)
        values = np.fromiter(
            (float(c) if c else math.nan for c in cells), np.float64, len(cells)
        ).reshape(shape)
        col = {name: values[:, header.index(name)] for name in columns}
        _check_finite(np.where(empty, 0.0, values), tuple(header))
        _check_empty_cells(empty, header)
        shoulder, wrist, club = _pairs(col)
        return cls(t=col["t"], wrist=wrist, club=club, shoulder=shoulder, hub=_hub_pair(col))

    def to_csv(self) -> str:
        """CSV with shortest round-trip (repr) floats: reading it back is exact."""
        columns = self._columns()
        rows = zip(*columns.values())
        body = "".join(",".join(_cell(v) for v in row) + "\n" for row in rows)
        return ",".join(columns) + "\n" + body

    # -- JSON -----------------------------------------------------------------------------

    @classmethod
    def from_json(
        cls, obj: dict[str, Any] | str, markers: tuple[str, ...] = FULL_SWING
    ) -> Recording:
        """Read the 2-D form (CSV column names as keys, ``phi``/``plane_residual_mm``
        optional) or the 3-D form ``{"t", "markers": {"wrist", "club", "shoulder"?},
        "hub"?}`` in lab metres (x toward the target, z up), whose plane is fitted.
        ``markers`` are required as in :meth:`from_csv`."""
        if isinstance(obj, str):
            try:
                obj = json.loads(obj)
            # ValueError: also an integer of more digits than Python converts; RecursionError:
            # arrays nested deeper than the parser goes.
            except (ValueError, RecursionError) as exc:
                raise RecordingError(f"invalid JSON: {exc}") from None
        if not isinstance(obj, dict):
            raise RecordingError(f"expected a JSON object, got {type(obj).__name__}")
        if "markers" in obj:
            return cls._from_json_3d(obj, markers)
        scalars = ("phi", "plane_residual_mm", *IMPACT_KEYS)
        columns = _check_header([k for k in obj if k not in scalars], markers)
        t = _as_points(obj["t"], "t", 0)
        col = {name: _column_with_gaps(obj[name], name, len(t)) for name in columns[1:]}
        for name in scalars:
            value = obj.get(name)
            if value is not None and not _is_number(value):
                raise RecordingError(f"{value!r} is not a number", field=name)
        shoulder, wrist, club = _pairs(col)
        return cls(
            t=t,
            shoulder=shoulder,
            wrist=wrist,
            club=club,
            phi=obj.get("phi"),
            plane_residual_mm=obj.get("plane_residual_mm"),
            hub=_hub_pair(col),
            **{name: obj.get(name) for name in IMPACT_KEYS},
        )

    @classmethod
    def _from_json_3d(cls, obj: dict[str, Any], required: tuple[str, ...]) -> Recording:
        unknown = sorted(set(obj) - {"t", "markers", "hub"})
        if unknown:
            raise RecordingError(f"unknown keys {_names(unknown)}", field=_fields(unknown))
        if "t" not in obj:
            raise RecordingError("missing key", field="t")
        markers = obj["markers"]
        if not isinstance(markers, dict):
            raise RecordingError("must be an object of marker lists", field="markers")
        unknown = sorted(set(markers) - set(MARKERS))
        if unknown:
            raise RecordingError(f"unknown markers {_names(unknown)}", field=_fields(unknown))
        for name in required:
            if name not in markers:
                raise RecordingError("missing marker", field=name)
        return cls.from_markers_3d(
            obj["t"],
            markers.get("wrist"),
            markers.get("club"),
            markers.get("shoulder"),
            obj.get("hub"),
        )

    def to_json(self) -> dict[str, Any]:
        """The 2-D form: column names -> lists of floats (``null`` in gaps), plus ``phi``,
        ``plane_residual_mm`` and the :data:`IMPACT_KEYS` when set."""
        out: dict[str, Any] = {
            name: [None if math.isnan(x) else x for x in v.tolist()]
            for name, v in self._columns().items()
        }
        for name in ("phi", "plane_residual_mm", *IMPACT_KEYS):
            if getattr(self, name) is not None:
                out[name] = getattr(self, name)
        return out

    def _columns(self) -> dict[str, np.ndarray]:
        columns = {"t": self.t}
        for name in ("wrist", "club", "shoulder", "hub"):
            points = getattr(self, name)
            if points is not None:
                columns |= {f"{name}_y": points[:, 0], f"{name}_z": points[:, 1]}
        return columns

    # -- 3-D markers ----------------------------------------------------------------------

    @classmethod
    def from_markers_3d(
        cls,
        t: Any,
        wrist: Any,
        club: Any,
        shoulder: Any = None,
        hub: Any = None,
    ) -> Recording:
        """Fit the swing plane to 3-D lab markers (m; x toward the target, z up) and project.

        With a club, the plane is the club face's functional swing plane
        (:func:`functional_plane`: its path relative to the hub over the late downswing);
        without one (an elementary swing), the least-squares (SVD) plane through all markers.
        ``phi`` is its inclination to the vertical (0 vertical, π/2 horizontal) and
        ``plane_residual_mm`` what the projection leaves out.  In-plane axes: ``y``
        horizontal, signed toward lab +x; ``z`` perpendicular to it, pointing up.  Origin n0:
        ``hub`` (one point, or one per sample: a hub that moves, whose track the recording
        keeps for the fit's base motion) projected onto the plane, its mean if it moves; or,
        without a hub, the centre of the circle the shoulder markers trace (the shoulder joint
        turns about n0), by the algebraic (Kåsa) least-squares circle fit, which is accurate
        for the ~90 deg arc of a downswing.
        """
        t = _as_points(t, "t", 0)
        given = {"wrist": wrist, "club": club, "shoulder": shoulder}
        pts = {
            name: _as_points(values, name, 3, len(t))
            for name, values in given.items()
            if values is not None
        }
        _check_markers(tuple(name for name in MARKERS if name in pts))
        if len(t) < MIN_SAMPLES:
            raise RecordingError(
                f"{len(t)} samples, fewer than the {MIN_SAMPLES} needed", field="t"
            )
        track = None
        if hub is not None:
            rows = np.asarray(hub, dtype=object)
            track = _as_points(hub, "hub", 3, len(t)) if rows.ndim == 2 else None
        lab = dict(pts)
        if hub is not None:
            lab["hub"] = track if track is not None else _as_points([hub], "hub", 3)
        for name, p in lab.items():
            _check_lab_extent(p, name)
        if "club" in pts:
            plane = functional_plane(t, pts["club"], pts["wrist"], track)
        else:
            plane = swing_plane(np.concatenate(list(pts.values())))
        projected = {name: plane.project(p) for name, p in pts.items()}

        if hub is not None:
            origin = plane.project(lab["hub"].mean(axis=0))
        elif "shoulder" in projected:
            origin = _circle_centre(projected["shoulder"])
        else:
            raise RecordingError("needed to place n0 when there is no shoulder marker", field="hub")
        n0 = plane.lift(origin)
        for name, p in pts.items():
            reach = np.linalg.norm(p - n0, axis=1)
            far = np.flatnonzero(reach > REACH)
            if far.size:
                raise RecordingError(
                    f"{reach[far[0]]:.4g} m from n0, beyond the {REACH:g} m that arm and club reach",
                    row=far[0] + 1,
                    field=name,
                )
        return cls(
            t=t,
            **{name: projected[name] - origin if name in projected else None for name in MARKERS},
            phi=plane.phi,
            plane_residual_mm=plane.residual_mm,
            hub=None if track is None else plane.project(track) - origin,
        )


@dataclass(frozen=True, eq=False)
class SwingPlane:
    """The least-squares (SVD) plane of 3-D markers in lab m (x toward the target, z up).

    ``centre`` the markers' centroid, ``normal`` the unit normal; in-plane axes ``y_axis``
    (horizontal, signed toward lab +x) and ``z_axis`` (perpendicular to it, pointing up);
    ``phi`` the inclination to the vertical (0 vertical, π/2 horizontal), ``residual_mm`` the
    RMS distance of the markers from the plane (mm).
    """

    centre: np.ndarray
    normal: np.ndarray
    y_axis: np.ndarray
    z_axis: np.ndarray
    phi: float
    residual_mm: float

    def project(self, p: np.ndarray) -> np.ndarray:
        """In-plane (y, z) of lab points (..., 3), relative to the centre (NaN stays NaN)."""
        return np.asarray((p - self.centre) @ np.column_stack([self.y_axis, self.z_axis]))

    def lift(self, yz: np.ndarray) -> np.ndarray:
        """Lab points (..., 3) of in-plane (y, z) relative to the centre: the inverse of
        :meth:`project` on the plane."""
        return np.asarray(self.centre + yz[..., :1] * self.y_axis + yz[..., 1:] * self.z_axis)


#: The functional swing plane (Kwon et al. 2012) is fitted to the club face's path over this
#: last fraction of the downswing's time: there the club moves in one plane to a few mm (1.4 and
#: 3.4 mm RMS on the real GEARS captures), where over the whole downswing it leaves it by 6-18
#: mm and the hands by 10-14 mm (docs/capture.md, "Real swings").
LATE_DOWNSWING = 0.4


def functional_plane(
    t: np.ndarray, club: np.ndarray, wrist: np.ndarray, hub: np.ndarray | None = None
) -> SwingPlane:
    """The club face's functional swing plane: the SVD plane of its path relative to the hub
    over the last :data:`LATE_DOWNSWING` of the times ``t``, through the mean hub.

    ``club``, ``wrist`` (n, 3) lab points (m, NaN where not seen), ``hub`` (n, 3) the hub's
    path or None for a fixed one.  ``residual_mm`` is what projecting onto the plane leaves
    out: the RMS of wrist's and face's distances from it over all of t, relative to the hub,
    each about its own mean (a path parallel to the plane projects true to size).
    """
    base = np.zeros(3) if hub is None else hub
    late = t >= t[0] + (1.0 - LATE_DOWNSWING) * (t[-1] - t[0])
    face = (club - base)[late]
    face = face[np.isfinite(face).all(axis=1)]
    if len(face) < 3:
        raise RecordingError(
            "the club face is seen in too few samples of the late downswing", field="club"
        )
    plane = swing_plane(face)
    off = [(p - base) @ plane.normal for p in (club, wrist)]
    off = [d[np.isfinite(d)] - np.nanmean(d) for d in off]
    residual = 1000.0 * float(np.sqrt(np.mean(np.concatenate(off) ** 2)))
    mean_hub = np.zeros(3) if hub is None else np.nanmean(hub, axis=0)
    return replace(plane, centre=plane.centre + mean_hub, residual_mm=residual)


def swing_plane(every: np.ndarray) -> SwingPlane:
    """The SVD plane of lab points (n, 3), m; raises if its horizontal is not toward lab x."""
    centre = every.mean(axis=0)
    _, spread, axes = np.linalg.svd(every - centre, full_matrices=False)
    across = float(spread[1]) / math.sqrt(len(every))  # RMS distance from the best line
    if across < MIN_PLANE_SPREAD:
        raise RecordingError(
            f"the markers lie along a line (RMS {1000.0 * across:.3g} mm across it): "
            "they determine no swing plane",
            field="markers",
        )
    normal = axes[2]
    residual_mm = 1000.0 * float(np.sqrt(np.mean(((every - centre) @ normal) ** 2)))
    phi = float(np.arctan2(abs(normal[2]), np.hypot(normal[0], normal[1])))

    y_axis = np.array([-normal[1], normal[0], 0.0])  # vertical x normal: horizontal, in plane
    if np.linalg.norm(y_axis) < 1e-9:
        raise RecordingError("the markers lie in a horizontal plane", field="markers")
    y_axis /= np.linalg.norm(y_axis)
    if abs(y_axis[0]) < MAX_PLANE_YAW_COS:
        raise RecordingError(
            "the plane's horizontal is more than 45 deg from lab x (toward the target)",
            field="markers",
        )
    y_axis *= np.sign(y_axis[0])
    z_axis = np.cross(normal, y_axis)
    z_axis *= 1.0 if z_axis[2] >= 0.0 else -1.0
    return SwingPlane(centre, normal, y_axis, z_axis, phi, residual_mm)


def _unwrap_seen(a: np.ndarray) -> np.ndarray:
    """np.unwrap over the finite entries, NaN left in place."""
    out = np.full_like(a, np.nan)
    seen = np.isfinite(a)
    out[seen] = np.unwrap(a[seen])
    return out


def _cell(v: float) -> str:
    """A CSV cell: shortest round-trip float, empty in a gap."""
    return "" if math.isnan(v) else repr(float(v))


def _check_empty_cells(empty: np.ndarray, header: list[str]) -> None:
    """Empty cells mark gaps: both coordinates of a marker, never a time."""
    for c, name in enumerate(header):
        partner = {"_y": "_z", "_z": "_y"}.get(name[-2:])
        rows = np.flatnonzero(empty[:, c])
        if not rows.size:
            continue
        if partner is None:
            raise RecordingError("empty cell", row=int(rows[0]) + 1, field=name)
        other = empty[:, header.index(name[:-2] + partner)]
        half = rows[~other[rows]]
        if half.size:
            raise RecordingError(
                f"empty cell beside a value in {name[:-2] + partner} (a gap empties both)",
                row=int(half[0]) + 1,
                field=name,
            )


def _column_with_gaps(values: Any, name: str, n: int) -> np.ndarray:
    """A JSON coordinate column: numbers, ``null`` in gaps (NaN stays an error)."""
    if not isinstance(values, list):
        return _as_points(values, name, 0, n)
    a = _as_points([0.0 if v is None else v for v in values], name, 0, n)
    a[[v is None for v in values]] = math.nan
    return a


def _hub_pair(col: dict[str, np.ndarray]) -> np.ndarray | None:
    """The hub track from its columns, or None."""
    return np.column_stack([col["hub_y"], col["hub_z"]]) if "hub_y" in col else None


def _check_hub(hub: np.ndarray) -> np.ndarray:
    """A hub track: seen somewhere, and within HUB_TRAVEL_MAX of n0 wherever seen."""
    reach = np.hypot(hub[:, 0], hub[:, 1])
    if np.isnan(reach).all():
        raise RecordingError("the hub is never seen", field="hub")
    far = np.flatnonzero(reach > HUB_TRAVEL_MAX)
    if far.size:
        raise RecordingError(
            f"the hub {reach[far[0]]:.4g} m from n0: a golfer's hub travels at most "
            f"{HUB_TRAVEL_MAX:g} m in a downswing",
            row=int(far[0]) + 1,
            field="hub",
        )
    return hub


def _pairs(col: dict[str, np.ndarray]) -> tuple[np.ndarray | None, ...]:
    """(n, 2) arrays of the MARKERS, in that order, from their _y and _z columns (None if absent)."""
    return tuple(
        np.column_stack([col[f"{name}_y"], col[f"{name}_z"]]) if f"{name}_y" in col else None
        for name in MARKERS
    )


# A CSV value: an ASCII decimal number, or nan/inf (refused later, naming the cell, as not
# finite).  re.ASCII keeps \d to 0-9.  Possessive (++, *+): a long run of digits or blanks
# that fails to match fails in one pass, not in one try per way of splitting the run.
_NUMBER = r"[ \t]*+[+-]?(?:(?:\d++(?:\.\d*+)?|\.\d++)(?:[eE][+-]?\d++)?|nan|inf|infinity)[ \t]*+"
_NUMBER_FLAGS = re.ASCII | re.IGNORECASE


def _cut(value: str, limit: int = 40) -> str:
    """A cell or name cut to ``limit`` characters: errors never echo a whole upload."""
    return value if len(value) <= limit else value[:limit] + "..."


def _shown(value: str) -> str:
    return repr(_cut(value))


def _names(names: list[str], limit: int = 5) -> str:
    shown = ", ".join(_shown(n) for n in names[:limit])
    return f"[{shown}]" + (f" and {len(names) - limit} more" if len(names) > limit else "")


def _fields(names: list[str], limit: int = 5) -> str:
    """The ``field`` of an error about several names: the first few, each cut."""
    return ", ".join(_cut(n) for n in names[:limit])


def _raise_bad_row(line: str, row: int, header: list[str]) -> NoReturn:
    """Raise naming the row and column of the first cell that is not a number."""
    cells = line.split(",", len(header))
    if len(cells) != len(header):
        missing = header[len(cells)] if len(cells) < len(header) else None
        fields = f"{len(cells)}" if len(cells) < len(header) else "more"
        raise RecordingError(
            f"{fields} fields where the header has {len(header)}", row=row, field=missing
        )
    number = re.compile(_NUMBER, _NUMBER_FLAGS)
    c, cell = next(
        (c, cell) for c, cell in enumerate(cells) if cell.strip() and not number.fullmatch(cell)
    )
    hint = "" if cell.isascii() else " (numbers are written with the ASCII digits 0-9)"
    raise RecordingError(f"{_shown(cell.strip())} is not a number{hint}", row=row, field=header[c])


def _circle_centre(p: np.ndarray) -> np.ndarray:
    """Kåsa fit: |p|^2 = 2 c.p + k is linear in the centre c and k."""
    a = np.column_stack([2.0 * p, np.ones(len(p))])
    b = (p**2).sum(axis=1)
    (cy, cz, _), *_, sv = np.linalg.lstsq(a, b, rcond=None)
    # Collinear or stationary shoulder markers leave the centre undetermined.
    if sv[-1] < 1e-6 * sv[0]:
        raise RecordingError("shoulder markers do not trace an arc; give the hub", field="hub")
    return np.array([cy, cz])


def _check_header(names: list[str], required: tuple[str, ...]) -> tuple[str, ...]:
    """The recognised columns present (``t`` first); raise on missing, unknown, duplicate or
    half pairs, or a required marker's pair missing."""
    if len(names) > MAX_COLUMNS:
        raise RecordingError(f"{len(names)} columns, more than the {MAX_COLUMNS} allowed")
    duplicates = sorted(n for n, k in Counter(names).items() if k > 1)
    if duplicates:
        raise RecordingError(f"duplicate columns {_names(duplicates)}", field=_fields(duplicates))
    pairs = {m: (f"{m}_y", f"{m}_z") for m in MARKERS}
    known = {"t", *HUB_COLUMNS} | {n for p in pairs.values() for n in p}
    unknown = [n for n in names if n not in known]
    if unknown:
        raise RecordingError(f"unknown columns {_names(unknown)}", field=_fields(unknown))
    if "t" not in names:
        raise RecordingError("missing column", field="t")
    columns = ["t"]
    for marker in ("wrist", "club", "shoulder"):
        half = [n for n in pairs[marker] if n not in names]
        if marker in required and half:
            raise RecordingError("missing column", field=half[0])
        if len(half) == 1:
            raise RecordingError(f"{marker} columns come as a pair", field=half[0])
        if not half:
            columns += pairs[marker]
    half = [n for n in HUB_COLUMNS if n not in names]
    if len(half) == 1:
        raise RecordingError("hub columns come as a pair", field=half[0])
    if not half:
        columns += HUB_COLUMNS
    return tuple(columns)


def _check_markers(present: tuple[str, ...]) -> None:
    """A recording holds a full swing (wrist, club), an elementary one (shoulder and wrist, or
    the shoulder alone): a club marker means nothing without the wrist it hangs from."""
    if "club" in present and "wrist" not in present:
        raise RecordingError("a club marker needs the wrist marker", field="wrist")
    if not present:
        raise RecordingError("no marker recorded (need shoulder, wrist or club)", field="wrist")


def _check_time(t: np.ndarray) -> None:
    step = np.diff(t)
    bad = np.flatnonzero(step <= 0.0)
    if bad.size:
        i = bad[0] + 1
        raise RecordingError(
            f"time {float(t[i])!r} s does not increase on {float(t[i - 1])!r} s",
            row=i + 1,
            field="t",
        )
    median = np.median(step)
    bad = np.flatnonzero(np.abs(step - median) > SPACING_TOLERANCE * median)
    if bad.size:
        i = bad[0] + 1
        raise RecordingError(
            f"spacing {step[i - 1]:.6g} s differs from the median {median:.6g} s by more than "
            f"{SPACING_TOLERANCE:.0%}",
            row=i + 1,
            field="t",
        )


def _check_start(t: np.ndarray) -> None:
    if not abs(t[0]) <= DURATION[1]:
        raise RecordingError(
            f"the first sample is at {float(t[0])!r} s: t counts from the start of the "
            f"downswing, so it lies within {DURATION[1]:g} s of t = 0",
            row=1,
            field="t",
        )


def _within(value: float, bounds: tuple[float, float]) -> bool:
    """``value`` in ``bounds`` to rounding: a 50 Hz clock's spacings are 0.02 s +- 1 ulp."""
    return bounds[0] * (1.0 - 1e-9) <= value <= bounds[1] * (1.0 + 1e-9)


def _check_rate_and_duration(t: np.ndarray) -> None:
    spacing = float(np.median(np.diff(t)))
    if not _within(spacing, SPACING):
        raise RecordingError(
            f"samples {spacing:.6g} s apart ({1.0 / spacing:.6g} Hz): motion capture samples "
            f"at {1.0 / SPACING[1]:g} Hz to {1.0 / SPACING[0]:g} Hz",
            field="t",
        )
    duration = float(t[-1] - t[0])
    if not _within(duration, DURATION):
        raise RecordingError(
            f"the recording lasts {duration:.6g} s: a downswing lasts "
            f"{DURATION[0]:g}-{DURATION[1]:g} s",
            field="t",
        )


def _check_lab_extent(p: np.ndarray, name: str) -> None:
    far = np.flatnonzero(np.abs(p).max(axis=1) > LAB_EXTENT)
    if far.size:
        raise RecordingError(
            f"a coordinate {float(np.abs(p[far[0]]).max())!r} m from the lab origin, more than "
            f"{LAB_EXTENT:g} m (are the markers in millimetres?)",
            row=far[0] + 1,
            field=name,
        )


def _check_segments(pts: dict[str, np.ndarray]) -> None:
    """Every segment length within human bounds at every sample, and rigid segments rigid."""
    segments = []
    if "wrist" in pts:
        wrist = pts["wrist"]
        if "club" in pts:
            segments.append(
                ("club", "wrist-to-club-head distance", pts["club"] - wrist, CLUB_LENGTH, True)
            )
        segments.append(("wrist", "n0-to-wrist distance", wrist, HUB_WRIST, False))
    if "shoulder" in pts:
        shoulder = pts["shoulder"]
        if "wrist" in pts:
            segments.append(
                ("wrist", "shoulder-to-wrist distance", pts["wrist"] - shoulder, ARM_LENGTH, True)
            )
        segments.append(
            ("shoulder", "n0-to-shoulder distance", shoulder, (0.0, HUB_SHOULDER_MAX), False)
        )
    for name, what, v, (lo, hi), rigid in segments:
        length = np.hypot(v[:, 0], v[:, 1])
        bad = np.flatnonzero((length < lo) | (length > hi))
        if bad.size:
            raise RecordingError(
                f"{what} {length[bad[0]]:.4g} m is outside {lo:g}-{hi:g} m",
                row=int(bad[0]) + 1,
                field=name,
            )
        median = np.nanmedian(length)
        if rigid and np.nanmax(length) - np.nanmin(length) > RIGIDITY_TOLERANCE * median:
            i = int(np.nanargmax(np.abs(length - median)))
            raise RecordingError(
                f"{what} {length[i]:.4g} m against a median {median:.4g} m: the segment "
                f"varies by more than {RIGIDITY_TOLERANCE:.0%}, not a rigid body",
                row=i + 1,
                field=name,
            )
