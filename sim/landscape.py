"""The speed landscape: impact speed over two timing parameters, one batch of swings.

A coach reads the golfer's timing margin off it: a broad plateau forgives a mistimed swing, a
narrow ridge does not.  The grid is ``shape`` = (n_y, n_x) swings (default τ_a1 × t_w, 64 × 64
= 4 096) run in one :func:`sim.simulate.simulate_batch`, every other parameter held at the
swing the landscape is cut through (the near-optimal one when given, so that the cut passes
through it; else the fit).  Rates (τ_a1) are gridded in log10, as the near-optimal search
searches them.

Shoulder constraint (shoulder-arm-club): the near-optimal search holds the shoulder angle at
impact to the fitted swing's, θ_s(impact) = θ_s* (:mod:`sim.optimize`).  The landscape carries
the offset θ_s(impact) − θ_s* at every node, the line where it is zero (the swings the search
may choose from) and the band |θ_s(impact) − θ_s*| ≤ SHOULDER_BAND.

The marked optimum is the best speed on the constraint line (or on the grid, for a model
without shoulders), the speed interpolated along the grid edge each line vertex sits on — the
same bracketing the search's first stage uses.  Its **resolution** δv is the spread of the
grid speeds over the cell holding that point: a search on a finer grid or a continuous one may
find any speed the cell's corners span, so the landscape cannot tell speeds closer than δv
apart there (tests/test_landscape.py checks the stored near-optimal speed against it).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import contourpy
import numpy as np

from sim.jsonable import finite_float
from sim.models import Model, ParameterError, get_model
from sim.optimize import BOUNDS, LOG
from sim.simulate import simulate_batch
from sim.whatif import LABELS

SHAPE = (64, 64)
AXES = ("t_w", "tau_a1")
#: Half-width of the shown shoulder band, rad (about 3°: what a coach sees on video).
SHOULDER_BAND = 0.05
#: Default spans: this far beyond the fitted and near-optimal values (times s, slopes N m/s),
#: or this factor either side of them for rates on a log axis.
PAD = {"t_w": 0.05, "t_s": 0.05, "t_a": 0.05, "tau_s2": 500.0, "tau_a2": 500.0, "tau_a0": 50.0}
LOG_PAD = 3.0
#: Contour lines: about this many, at round speeds.
CONTOURS = 12
#: The timing margin: the span of the constraint line (or grid) within this fraction of the
#: marked optimum.
MARGIN = 0.99


@dataclass(frozen=True)
class Axis:
    """One gridded parameter: its node values (SI) and whether they are log-spaced."""

    name: str
    unit: str
    values: np.ndarray
    log: bool

    @property
    def coords(self) -> np.ndarray:
        """Node coordinates in the grid's own (linear or log10) scale."""
        return np.log10(self.values) if self.log else self.values

    def to_coord(self, v: float) -> float:
        return math.log10(v) if self.log else v

    def from_coord(self, c: np.ndarray) -> np.ndarray:
        return 10.0**c if self.log else c

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "unit": self.unit,
            "log": self.log,
            "values": [float(v) for v in self.values],
        }


@dataclass(frozen=True)
class Mark:
    """A marked swing: its (x, y) on the landscape and its impact speed (m/s)."""

    label: str
    x: float
    y: float
    speed: float | None
    in_slice: bool = True
    resolution: float | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "label": self.label,
            "x": self.x,
            "y": self.y,
            "speed": self.speed,
            "in_slice": self.in_slice,
        }
        if self.resolution is not None:
            out["resolution"] = self.resolution
        return out


Path = list[tuple[float, float]]


@dataclass(frozen=True)
class Contour:
    """The lines where the speed equals ``level`` (m/s); ``kind`` "level" (a round speed) or
    "margin" (MARGIN of the marked optimum)."""

    level: float
    paths: list[Path]
    kind: str = "level"

    def to_dict(self) -> dict[str, Any]:
        return {
            "level": self.level,
            "kind": self.kind,
            "paths": [[list(p) for p in path] for path in self.paths],
        }


@dataclass(frozen=True)
class Landscape:
    """Impact speed ``speed[j, i]`` (m/s, NaN: no impact) at (x.values[i], y.values[j])."""

    model: str
    x: Axis
    y: Axis
    speed: np.ndarray
    shoulder_offset: np.ndarray | None
    shoulder_bound: float | None
    held: dict[str, float]
    contours: list[Contour]
    constraint: list[Path]
    band: list[Path]
    marks: dict[str, Mark]
    margin: dict[str, Any] | None
    n_simulations: int
    wall_time_s: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: grids as nested lists (rows along y), NaN as None, speeds to 0.1 mm/s."""

        def grid(a: np.ndarray) -> list[list[float | None]]:
            return [[round(float(v), 4) if math.isfinite(v) else None for v in row] for row in a]

        out: dict[str, Any] = {
            "model": self.model,
            "x": self.x.to_dict(),
            "y": self.y.to_dict(),
            "speed": grid(self.speed),
            "held": self.held,
            "contours": [c.to_dict() for c in self.contours],
            "marks": {k: m.to_dict() for k, m in self.marks.items()},
            "margin": self.margin,
            "n_simulations": self.n_simulations,
            "wall_time_s": self.wall_time_s,
        }
        if self.shoulder_offset is not None:
            out["shoulder_constraint"] = {
                "bound": self.shoulder_bound,
                "band": SHOULDER_BAND,
                "offset": [
                    [round(float(v), 6) if math.isfinite(v) else None for v in row]
                    for row in self.shoulder_offset
                ],
                "line": [[list(p) for p in path] for path in self.constraint],
                "band_paths": [[list(p) for p in path] for path in self.band],
            }
        return out


def default_span(name: str, values: list[float]) -> tuple[float, float]:
    """A span for ``name`` around ``values`` (the fitted and near-optimal ones): PAD beyond them
    (LOG_PAD either side on a log axis), within the search bounds but always including them."""
    lo_b, hi_b = BOUNDS[name]
    if math.isnan(hi_b):
        hi_b = math.inf
    lo_v, hi_v = min(values), max(values)
    if name in LOG:
        lo, hi = lo_v / LOG_PAD, hi_v * LOG_PAD
    else:
        pad = max(PAD[name], 0.25 * (hi_v - lo_v))
        lo, hi = lo_v - pad, hi_v + pad
    return min(max(lo, lo_b), lo_v), max(min(hi, hi_b), hi_v)


def speed_landscape(
    model: str | Model,
    fitted: Mapping[str, float],
    optimal: Mapping[str, float] | None = None,
    axes: tuple[str, str] = AXES,
    shape: tuple[int, int] = SHAPE,
    spans: Mapping[str, tuple[float, float]] | None = None,
    shoulder_bound: float | None = None,
) -> Landscape:
    """The impact speed of ``model`` over ``axes`` = (x, y) (docstring above).

    ``fitted`` and ``optimal``: full parameter sets of the fitted and near-optimal swings;
    ``spans``: (low, high) per axis (default :func:`default_span`); ``shoulder_bound``: θ_s*
    (rad; default the fitted swing's own shoulder angle at impact, as the search holds)."""
    t0 = time.monotonic()
    m = get_model(model) if isinstance(model, str) else model
    x_name, y_name = axes
    for name in axes:
        if name not in LABELS or name not in m.parameters:
            raise ParameterError(
                f"{name!r} is not a timing parameter of model {m.name!r} "
                f"(choose from {', '.join(n for n in LABELS if n in m.parameters)})"
            )
    if x_name == y_name:
        raise ParameterError("the landscape needs two different parameters")
    ny, nx = shape
    if nx < 2 or ny < 2:
        raise ParameterError(f"the landscape grid needs at least 2 × 2 nodes, got {ny} × {nx}")
    fit_p = {k: float(v[0]) for k, v in m.table(fitted, 1).items()}
    opt_p = None if optimal is None else {k: float(v[0]) for k, v in m.table(optimal, 1).items()}
    held = dict(opt_p if opt_p is not None else fit_p)
    spans = dict(spans or {})
    grid_axes = []
    for name, n in ((x_name, nx), (y_name, ny)):
        values = [fit_p[name]] + ([opt_p[name]] if opt_p is not None else [])
        lo, hi = spans.get(name) or default_span(name, values)
        log = name in LOG
        if log and lo <= 0:
            raise ParameterError(f"{name!r} is gridded in log10: its span must be positive")
        if not hi > lo:
            raise ParameterError(f"the span of {name!r} is empty: [{lo:g}, {hi:g}]")
        nodes = np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)
        grid_axes.append(Axis(name, LABELS[name][0], nodes, log))
    ax, ay = grid_axes
    gx, gy = np.meshgrid(ax.values, ay.values)  # (ny, nx)
    table = {k: np.full(gx.size + 2, v) for k, v in held.items()}
    table[x_name][: gx.size] = gx.ravel()
    table[y_name][: gx.size] = gy.ravel()
    # The last two rows are the fitted and the near-optimal swing, for the marks.
    for k in table:
        table[k][-2] = fit_p[k]
        table[k][-1] = (opt_p or fit_p)[k]
    batch = simulate_batch(m, table)
    v_all = np.where(batch.ok, batch.impact_speed, np.nan)
    speed = v_all[:-2].reshape(ny, nx)
    shoulders = "shoulders" in m.bodies
    offset = None
    bound = None
    if shoulders:
        bound = float(batch.impact_angles()[-2, 0]) if shoulder_bound is None else shoulder_bound
        theta = np.where(batch.ok, batch.impact_angles()[:, 0], np.nan)
        offset = (theta[:-2] - bound).reshape(ny, nx)

    marks = {
        "fitted": Mark(
            "fitted",
            fit_p[x_name],
            fit_p[y_name],
            finite_float(v_all[-2]),
            all(fit_p[k] == held[k] for k in held if k not in axes),
        )
    }
    if opt_p is not None:
        marks["near_optimal"] = Mark(
            "near-optimal", opt_p[x_name], opt_p[y_name], finite_float(v_all[-1])
        )
    gen = contourpy.contour_generator(ax.coords, ay.coords, np.ma.masked_invalid(speed))
    contours = [
        Contour(level, _paths(gen.lines(level), ax, ay)) for level in _levels(speed, CONTOURS)
    ]
    constraint: list[Path] = []
    band: list[Path] = []
    if offset is not None:
        cgen = contourpy.contour_generator(ax.coords, ay.coords, np.ma.masked_invalid(offset))
        lines = cgen.lines(0.0)
        constraint = _paths(lines, ax, ay)
        filled = cgen.filled(-SHOULDER_BAND, SHOULDER_BAND)
        band = _paths(filled[0], ax, ay)
        best = _best_on_lines(lines, speed, ax, ay)
    else:
        best = _best_on_grid(speed, ax, ay)
    margin = None
    if best is not None:
        (cx, cy), v_best, resolution = best
        marks["optimum"] = Mark(
            "best on the landscape",
            float(ax.from_coord(np.array(cx))),
            float(ay.from_coord(np.array(cy))),
            v_best,
            True,
            resolution,
        )
        margin = _margin(speed, offset, lines if offset is not None else None, v_best, ax, ay)
        level = MARGIN * v_best
        contours.append(Contour(level, _paths(gen.lines(level), ax, ay), "margin"))
    return Landscape(
        model=m.name,
        x=ax,
        y=ay,
        speed=speed,
        shoulder_offset=offset,
        shoulder_bound=bound,
        held=held,
        contours=contours,
        constraint=constraint,
        band=band,
        marks=marks,
        margin=margin,
        n_simulations=int(batch.rows.shape[0]),
        wall_time_s=time.monotonic() - t0,
    )


def _levels(z: np.ndarray, target: int) -> list[float]:
    """Round contour levels strictly inside the finite range of ``z`` (1, 2 or 5 × 10^k apart)."""
    finite = z[np.isfinite(z)]
    if finite.size == 0 or finite.max() <= finite.min():
        return []
    lo, hi = float(finite.min()), float(finite.max())
    raw = (hi - lo) / target
    mag = 10.0 ** math.floor(math.log10(raw))
    step = next(k * mag for k in (1.0, 2.0, 5.0, 10.0) if k * mag >= raw)
    first = math.floor(lo / step) * step + step
    return [round(first + i * step, 10) for i in range(int((hi - first) / step) + 1)]


def _paths(lines: Any, ax: Axis, ay: Axis) -> list[Path]:
    """contourpy vertex arrays (grid coordinates) as (x, y) lists in parameter units."""
    out = []
    for pts in lines:
        xs = ax.from_coord(pts[:, 0])
        ys = ay.from_coord(pts[:, 1])
        out.append([(float(a), float(b)) for a, b in zip(xs, ys)])
    return out


def _cell(c: float, nodes: np.ndarray) -> tuple[int, float]:
    """Index i of the cell [nodes[i], nodes[i+1]] holding ``c`` and the fraction across it."""
    i = int(np.clip(np.searchsorted(nodes, c, side="right") - 1, 0, len(nodes) - 2))
    return i, float((c - nodes[i]) / (nodes[i + 1] - nodes[i]))


def _bilinear(z: np.ndarray, ax: Axis, ay: Axis, cx: float, cy: float) -> tuple[float, float]:
    """z at grid coordinates (cx, cy), bilinear in the cell holding it, and the spread
    max − min of the cell's four corners (the landscape's resolution there)."""
    i, fx = _cell(cx, ax.coords)
    j, fy = _cell(cy, ay.coords)
    corners = z[j : j + 2, i : i + 2]
    v = (
        corners[0, 0] * (1 - fx) * (1 - fy)
        + corners[0, 1] * fx * (1 - fy)
        + corners[1, 0] * (1 - fx) * fy
        + corners[1, 1] * fx * fy
    )
    return float(v), float(np.nanmax(corners) - np.nanmin(corners))


def _best_on_lines(
    lines: Any, speed: np.ndarray, ax: Axis, ay: Axis
) -> tuple[tuple[float, float], float, float] | None:
    """The fastest vertex of the constraint lines: ((cx, cy), speed, resolution)."""
    best = None
    for pts in lines:
        for cx, cy in pts:
            v, spread = _bilinear(speed, ax, ay, float(cx), float(cy))
            if math.isfinite(v) and (best is None or v > best[1]):
                best = ((float(cx), float(cy)), v, spread)
    return best


def _best_on_grid(
    speed: np.ndarray, ax: Axis, ay: Axis
) -> tuple[tuple[float, float], float, float] | None:
    """The fastest node ((cx, cy), speed, resolution): the spread over its neighbours' cells."""
    if not np.isfinite(speed).any():
        return None
    j, i = np.unravel_index(int(np.nanargmax(speed)), speed.shape)
    block = speed[max(j - 1, 0) : j + 2, max(i - 1, 0) : i + 2]
    return (
        (float(ax.coords[i]), float(ay.coords[j])),
        float(speed[j, i]),
        float(np.nanmax(block) - np.nanmin(block)),
    )


def _margin(
    speed: np.ndarray,
    offset: np.ndarray | None,
    lines: Any,
    v_best: float,
    ax: Axis,
    ay: Axis,
) -> dict[str, Any]:
    """The x and y spans (parameter units) of the swings within MARGIN of the marked optimum:
    along the constraint line holding the optimum, or over the grid without a constraint."""
    floor = MARGIN * v_best
    if offset is None or lines is None:
        j, i = np.nonzero(np.nan_to_num(speed, nan=-np.inf) >= floor)
        xs, ys = ax.values[i], ay.values[j]
    else:
        best_run: list[tuple[float, float]] = []
        for pts in lines:
            v = np.array([_bilinear(speed, ax, ay, float(a), float(b))[0] for a, b in pts])
            if not np.isfinite(v).any() or np.nanmax(v) < v_best - 1e-9:
                continue
            k = int(np.nanargmax(v))
            lo = k
            while lo > 0 and v[lo - 1] >= floor:
                lo -= 1
            hi = k
            while hi < len(v) - 1 and v[hi + 1] >= floor:
                hi += 1
            best_run = [(float(a), float(b)) for a, b in pts[lo : hi + 1]]
        xs = ax.from_coord(np.array([p[0] for p in best_run]))
        ys = ay.from_coord(np.array([p[1] for p in best_run]))
    return {
        "fraction": MARGIN,
        "x": [float(np.min(xs)), float(np.max(xs))],
        "y": [float(np.min(ys)), float(np.max(ys))],
    }
