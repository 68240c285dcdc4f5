"""Charts drawn on the server as HTML and SVG: no JavaScript library, nothing from a CDN.

A chart is a ``<figure class="chart">``: a title and the unit above, the plot, the x axis and
its label below, then the legend — outside the plot, so it never covers data.  The plot scales
to the width it is given (full width on a wide screen, one per row on a phone) while its text
keeps its size:

- lines live in an inner SVG whose viewBox is stretched to the plot (``preserveAspectRatio=
  "none"``) and are drawn with ``vector-effect: non-scaling-stroke``; a point marker is a
  zero-length stroke with a round or square cap, so it stays a dot of fixed size;
- tick labels and point labels sit in SVGs without a viewBox, placed in percentages of the
  plot, so they do not scale.

Nothing is styled inline (the dashboard's Content-Security-Policy allows only its own
stylesheet and scripts): colours are SVG presentation attributes, layout is
``/dashboard/static/style.css``.  Every series carries ``data-series`` and its points as JSON
in ``data-points``; ``/dashboard/static/charts.js`` reads them to show the value under the
pointer (hover or tap) and, on a heat map, to report the clicked parameters.

Palette (:data:`PALETTE`): Okabe and Ito's colour-universal-design set (2008), chosen to stay
distinct under the three common colour-vision deficiencies (protanopia, deuteranopia,
tritanopia) and in greyscale print, minus its yellow, which is too light on white.  Colour is
never the only cue: the fit is solid and the near-optimal swing dashed; measured points differ
in shape.  The heat map uses viridis, perceptually uniform and readable by the same viewers.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from markupsafe import Markup, escape

#: Okabe–Ito: blue, vermillion, bluish green, reddish purple, orange, sky blue, black.
PALETTE = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000")
BLUE, VERMILLION, GREEN, PURPLE, ORANGE, SKY, BLACK = PALETTE
#: viridis at 11 even stops (matplotlib's table, CC0), interpolated linearly in sRGB.
VIRIDIS = (
    "#440154",
    "#482475",
    "#414487",
    "#355f8d",
    "#2a788e",
    "#21918c",
    "#22a884",
    "#44bf70",
    "#7ad151",
    "#bddf26",
    "#fde725",
)
#: The line-chart plot's own coordinates (the inner SVG's viewBox) per axis.
VIEW = 1000.0
#: Colour bins of a heat map: the cells of one bin are one path.
HEAT_BINS = 48


@dataclass(frozen=True)
class Series:
    """One named series on shared axes.  ``markers``: points, no line (measured data);
    ``dots``: a line with a dot at each point; ``shape``: 'round', 'square' or 'ring';
    ``labels``: write each point's value beside it."""

    name: str
    x: Sequence[float | None]
    y: Sequence[float | None]
    colour: str = ""
    dashed: bool = False
    markers: bool = False
    dots: bool = False
    shape: str = "round"
    labels: bool = False


@dataclass(frozen=True)
class Mark:
    """A labelled point drawn over the series (a peak, an optimum)."""

    x: float
    y: float
    label: str
    colour: str = BLACK
    shape: str = "ring"


@dataclass(frozen=True)
class Band:
    """A shaded stretch of the x axis under the series (a chosen window of time)."""

    lo: float
    hi: float
    name: str
    colour: str = SKY
    opacity: float = 0.18


@dataclass(frozen=True)
class Scale:
    """Data interval [lo, hi] of one axis, linear or log10, mapped to a fraction 0…1."""

    lo: float
    hi: float
    log: bool = False

    def frac(self, v: float) -> float:
        if self.log:
            return (math.log10(v) - math.log10(self.lo)) / (
                math.log10(self.hi) - math.log10(self.lo)
            )
        return (v - self.lo) / (self.hi - self.lo)


# --- ticks ---------------------------------------------------------------------------------------


def _step(span: float, target: int) -> float:
    raw = span / max(target, 1)
    mag = 10.0 ** math.floor(math.log10(raw))
    return next(m * mag for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * mag >= raw * (1 - 1e-12))


def nice_ticks(lo: float, hi: float, target: int = 5) -> list[float]:
    """Round ticks (1, 2, 2.5 or 5 × 10^k apart) whose first is ≤ ``lo`` and last ≥ ``hi``:
    an axis drawn from the first to the last tick always holds the data.  An empty interval
    (one value) gets ticks around it."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return []
    if hi < lo:
        lo, hi = hi, lo
    if hi - lo <= 1e-9 * max(abs(lo), abs(hi)) or hi - lo < 1e-200:
        # One value (to rounding): ticks around it.
        half = 0.5 * abs(lo) if abs(lo) > 1e-200 else 0.5
        lo, hi = lo - half, hi + half
    step = _step(hi - lo, target)
    # Snap to the step allowing for rounding (157.99999999 is 158), then step outward if the
    # rounded end tick missed the data after all.
    k0 = math.floor(lo / step + 1e-9)
    k1 = math.ceil(hi / step - 1e-9)
    while _clean(k0 * step, step) > lo:
        k0 -= 1
    while _clean(k1 * step, step) < hi:
        k1 += 1
    return [_clean(k * step, step) for k in range(k0, k1 + 1)]


def log_ticks(lo: float, hi: float) -> list[float]:
    """Round ticks on a log axis within [lo, hi]: 1, 2, 5 × 10^k, with more or fewer
    mantissas so that there are about 3 to 8; a span too short for those gets round linear
    values."""
    if not (lo > 0 and hi > lo):
        return []

    def decades(mantissas: tuple[float, ...]) -> list[float]:
        return [
            m * 10.0**k
            for k in range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1)
            for m in mantissas
            if lo <= m * 10.0**k <= hi
        ]

    for mantissas in ((1.0, 2.0, 5.0), (1.0, 1.5, 2.0, 3.0, 5.0, 7.0)):
        ticks = decades(mantissas)
        if 3 <= len(ticks) <= 8:
            return ticks
    if len(decades((1.0, 2.0, 5.0))) > 8:
        return decades((1.0,))
    return [v for v in nice_ticks(lo, hi, 4) if lo <= v <= hi]


def _clean(v: float, step: float) -> float:
    """``v`` rounded to the step's decimals, so 0.30000000000000004 prints as 0.3."""
    return round(v, max(0, -math.floor(math.log10(step)) + 2))


def tick_label(v: float, step: float | None = None) -> str:
    """A tick value with as many decimals as its step needs (SI values as they are)."""
    if v == 0:
        return "0"
    if step is None or step <= 0:
        return f"{v:.4g}"
    decimals = max(0, -math.floor(math.log10(step) + 1e-9))
    if step / 10.0 ** math.floor(math.log10(step) + 1e-9) == 2.5:
        decimals += 1
    return f"{v:.{decimals}f}"


# --- markup helpers ------------------------------------------------------------------------------


def _pct(f: float) -> str:
    return f"{100.0 * f:.3f}%"


def _attr(value: Any) -> str:
    return str(escape(value))


def _points_json(pts: Sequence[tuple[float, float]]) -> str:
    return json.dumps([[_sig(x), _sig(y)] for x, y in pts], separators=(",", ":"))


def _sig(v: float) -> float:
    """Five significant digits: what a tooltip shows, and a tenth of the page's JSON."""
    return float(f"{v:.5g}")


def _finite_pairs(s: Series) -> list[tuple[float, float]]:
    return [
        (float(x), float(y))
        for x, y in zip(s.x, s.y)
        if x is not None and y is not None and math.isfinite(x) and math.isfinite(y)
    ]


def _dot_path(pts: Sequence[tuple[float, float]]) -> str:
    return "".join(f"M{x:.1f},{y:.1f}h0" for x, y in pts)


def _marker(pts: Sequence[tuple[float, float]], colour: str, shape: str, size: float = 7.0) -> str:
    """Zero-length strokes: dots that keep their size however the plot is stretched."""
    cap = "square" if shape == "square" else "round"
    d = _dot_path(pts)
    out = (
        f'<path class="marker" d="{d}" stroke="{colour}" stroke-width="{size:g}" '
        f'stroke-linecap="{cap}" fill="none" vector-effect="non-scaling-stroke"/>'
    )
    if shape == "ring":
        out += (
            f'<path class="marker-hole" d="{d}" stroke="#ffffff" stroke-width="{size - 3:g}" '
            f'stroke-linecap="round" fill="none" vector-effect="non-scaling-stroke"/>'
        )
    return out


def _swatch(
    colour: str,
    dashed: bool = False,
    shape: str | None = None,
    line: bool = True,
    outline: str = "",
) -> str:
    """The legend's sample of a series: its line (solid or dashed), its marker, or both;
    ``outline``: a rim round the marker (a white mark on a white legend)."""
    parts = ['<svg class="swatch" viewBox="0 0 28 12" aria-hidden="true">']
    if line:
        dash = ' stroke-dasharray="6 3"' if dashed else ""
        parts.append(
            f'<line x1="1" y1="6" x2="27" y2="6" stroke="{colour}" stroke-width="2.2"{dash}/>'
        )
    if shape is not None:
        cap = "square" if shape == "square" else "round"
        if outline:
            parts.append(
                f'<path d="M14,6h0" stroke="{outline}" stroke-width="10" stroke-linecap="{cap}"/>'
            )
        parts.append(
            f'<path d="M14,6h0" stroke="{colour}" stroke-width="8" stroke-linecap="{cap}"/>'
        )
        if shape == "ring":
            parts.append(
                '<path d="M14,6h0" stroke="#ffffff" stroke-width="5" stroke-linecap="round"/>'
            )
    parts.append("</svg>")
    return "".join(parts)


def _legend_item(name: str, swatch: str, series: str | None = None) -> str:
    data = f' data-series="{_attr(series)}"' if series is not None else ""
    return f'<li class="legend-item"{data}>{swatch}<span>{escape(name)}</span></li>'


def _figure(
    chart_id: str,
    title: str,
    y_label: str,
    x_label: str,
    plot_attrs: Mapping[str, str],
    plot_body: str,
    y_ticks: Sequence[tuple[float, str]],
    x_ticks: Sequence[tuple[float, str]],
    legend: Sequence[str],
    classes: str = "",
    caption: str = "",
    view_box: str | None = None,
    after_legend: str = "",
) -> Markup:
    attrs = "".join(f' {k}="{_attr(v)}"' for k, v in plot_attrs.items())
    vb = f' viewBox="{view_box}"' if view_box else ""
    y_axis = "".join(
        f'<text class="tick" x="100%" dx="-7" y="{_pct(1 - f)}" dy="0.32em" '
        f'text-anchor="end">{escape(label)}</text>'
        for f, label in y_ticks
    )
    # The end ticks' labels align with the plot's edges, so none hangs outside the figure.
    x_axis = "".join(
        f'<text class="tick{" alt" if i % 2 else ""}" x="{_pct(f)}" y="15" '
        f'text-anchor="{"start" if f < 0.02 else "end" if f > 0.98 else "middle"}">'
        f"{escape(label)}</text>"
        for i, (f, label) in enumerate(x_ticks)
    )
    grid = "".join(
        f'<line class="grid" x1="0" x2="100%" y1="{_pct(1 - f)}" y2="{_pct(1 - f)}"/>'
        for f, _ in y_ticks
    ) + "".join(
        f'<line class="grid" x1="{_pct(f)}" x2="{_pct(f)}" y1="0" y2="100%"/>' for f, _ in x_ticks
    )
    cap = f'<p class="chart-caption">{escape(caption)}</p>' if caption else ""
    html = (
        f'<figure class="chart {classes}" id="chart-{_attr(chart_id)}" aria-label="{_attr(title)}">'
        f'<figcaption class="chart-title">{escape(title)}</figcaption>'
        f'<div class="chart-unit">{escape(y_label)}</div>'
        '<div class="chart-frame">'
        f'<div class="chart-yaxis"><svg aria-hidden="true">{y_axis}</svg></div>'
        f'<svg class="chart-plot" id="{_attr(chart_id)}"{vb}{attrs} role="img" '
        f'aria-label="{_attr(title)}" tabindex="0">'
        f'<rect class="plot-bg" width="100%" height="100%"/>{grid}{plot_body}'
        '<rect class="plot-frame" width="100%" height="100%"/></svg>'
        f'<svg class="chart-xaxis" aria-hidden="true">{x_axis}</svg>'
        "</div>"
        f'<div class="chart-xlabel">{escape(x_label)}</div>'
        f'<ul class="chart-legend">{"".join(legend)}</ul>{after_legend}{cap}'
        "</figure>"
    )
    return Markup(html)


def empty_chart(chart_id: str, title: str, message: str = "no data") -> Markup:
    return Markup(
        f'<figure class="chart empty" id="chart-{_attr(chart_id)}">'
        f'<figcaption class="chart-title">{escape(title)}</figcaption>'
        f'<p class="chart-empty">{escape(message)}</p></figure>'
    )


# --- line charts ---------------------------------------------------------------------------------


@dataclass
class _Label:
    """Text over the plot at fractions (fx, fy) of its width and height (fy from the top)."""

    fx: float
    fy: float
    text: str
    cls: str
    colour: str = ""

    def markup(self) -> str:
        anchor = "end" if self.fx > 0.75 else "start"
        dx = -9 if anchor == "end" else 9
        fill = f' fill="{self.colour}"' if self.colour else ""
        return (
            f'<text class="{self.cls}" x="{_pct(self.fx)}" y="{_pct(self.fy)}" dx="{dx}" '
            f'dy="0.32em" text-anchor="{anchor}"{fill}>{escape(self.text)}</text>'
        )


def _spread(labels: list[_Label], gap: float = 0.05) -> None:
    """Push labels at one x apart vertically (``gap``: fraction of the plot height), so the
    labelled points of several series at one session stay readable."""
    labels.sort(key=lambda lb: (round(lb.fx, 4), lb.fy))
    for prev, cur in itertools.pairwise(labels):
        if abs(cur.fx - prev.fx) < 1e-4 and cur.fy - prev.fy < gap:
            cur.fy = prev.fy + gap


def line_chart(
    series: Sequence[Series],
    *,
    title: str,
    x_label: str,
    y_label: str,
    chart_id: str,
    x_unit: str = "",
    y_unit: str = "",
    equal_aspect: bool = False,
    x_ticks: Sequence[tuple[float, str]] | None = None,
    x_domain: tuple[float, float] | None = None,
    y_zero: bool = False,
    y_domain: tuple[float, float] | None = None,
    marks: Sequence[Mark] = (),
    caption: str = "",
    bands: Sequence[Band] = (),
) -> Markup:
    """A responsive line (or point) chart of ``series``; see the module docstring.

    ``x_ticks``: (value, label) pairs in place of nice ticks (dates, say), with ``x_domain``
    the span to draw; ``y_zero``: the y axis starts at 0 (magnitudes); ``y_domain``: a span
    the y axis covers besides the data (two charts on one scale); ``equal_aspect``: one
    metre is one metre on both axes (positions in the plane), the plot's height following its
    width.  ``marks``: labelled points over the series (peaks); ``bands``: shaded stretches
    of x under them (a window of time), each in the legend."""
    pts = [p for s in series for p in _finite_pairs(s)] + [(m.x, m.y) for m in marks]
    if not pts:
        return empty_chart(chart_id, title)
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    y_lo, y_hi = min(ys), max(ys)
    if y_zero:
        y_lo, y_hi = min(y_lo, 0.0), max(y_hi, 0.0)
    if y_domain is not None:
        y_lo, y_hi = min(y_lo, y_domain[0]), max(y_hi, y_domain[1])
    if equal_aspect:
        # Pad the short axis so that both have the same metres per unit of plot; the plot's
        # aspect ratio (its viewBox) is then the data's, and the page scales it uniformly.
        span = max(max(xs) - min(xs), y_hi - y_lo)
        cx, cy = 0.5 * (min(xs) + max(xs)), 0.5 * (y_lo + y_hi)
        xt_vals = nice_ticks(cx - span / 2, cx + span / 2, 6)
        yt = nice_ticks(cy - span / 2, cy + span / 2, 6)
        x0, x1 = xt_vals[0], xt_vals[-1]
        xt_labels = [tick_label(v, xt_vals[1] - xt_vals[0]) for v in xt_vals]
    elif x_ticks is not None:
        x0, x1 = x_domain if x_domain is not None else (min(xs), max(xs))
        if x1 <= x0:
            x0, x1 = x0 - 1.0, x1 + 1.0
        xt_vals = [v for v, _ in x_ticks]
        xt_labels = [label for _, label in x_ticks]
        yt = nice_ticks(y_lo, y_hi, 5)
    else:
        xt_vals = nice_ticks(min(xs), max(xs), 6)
        x0, x1 = xt_vals[0], xt_vals[-1]
        step = xt_vals[1] - xt_vals[0] if len(xt_vals) > 1 else None
        xt_labels = [tick_label(v, step) for v in xt_vals]
        yt = nice_ticks(y_lo, y_hi, 5)
    y0, y1 = yt[0], yt[-1]
    sx, sy = Scale(x0, x1), Scale(y0, y1)
    height = VIEW * (y1 - y0) / (x1 - x0) if equal_aspect else VIEW
    y_step = yt[1] - yt[0] if len(yt) > 1 else None
    y_ticks = [(sy.frac(v), tick_label(v, y_step)) for v in yt]
    x_tick_pairs = [(sx.frac(v), label) for v, label in zip(xt_vals, xt_labels)]

    def to_view(x: float, y: float) -> tuple[float, float]:
        return VIEW * sx.frac(x), height * (1.0 - sy.frac(y))

    drawn: list[str] = []
    legend: list[str] = []
    labels: list[_Label] = []
    for band in bands:
        a, b = (VIEW * min(max(sx.frac(v), 0.0), 1.0) for v in (band.lo, band.hi))
        drawn.append(
            f'<rect class="band" data-band="{_attr(band.name)}" x="{a:.1f}" y="0" '
            f'width="{max(b - a, 0.0):.1f}" height="{height:.1f}" fill="{band.colour}" '
            f'fill-opacity="{band.opacity:g}"/>'
        )
        swatch = (
            '<svg class="swatch" viewBox="0 0 28 12" aria-hidden="true"><rect x="1" y="1" '
            f'width="26" height="10" fill="{band.colour}" fill-opacity="{band.opacity:g}"/></svg>'
        )
        legend.append(_legend_item(band.name, swatch))
    for i, s in enumerate(series):
        colour = s.colour or PALETTE[i % len(PALETTE)]
        data = _finite_pairs(s)
        name = _attr(s.name)
        points = _attr(_points_json(data))
        view = [to_view(x, y) for x, y in data]
        if s.markers:
            drawn.append(
                f'<g class="series markers" data-series="{name}" data-points="{points}">'
                f"{_marker(view, colour, s.shape)}</g>"
            )
            legend.append(_legend_item(s.name, _swatch(colour, shape=s.shape, line=False), s.name))
        else:
            dotted = s.dots or len(view) == 1
            dash = ' stroke-dasharray="7 4"' if s.dashed else ""
            d = "M" + "L".join(f"{a:.1f},{b:.1f}" for a, b in view) if len(view) > 1 else ""
            drawn.append(
                f'<path class="series" data-series="{name}" data-points="{points}" d="{d}" '
                f'stroke="{colour}" fill="none" stroke-width="2" stroke-linejoin="round" '
                f'vector-effect="non-scaling-stroke"{dash}/>'
                + (_marker(view, colour, s.shape) if dotted else "")
            )
            swatch = _swatch(colour, s.dashed, s.shape if dotted else None)
            legend.append(_legend_item(s.name, swatch, s.name))
        if s.labels:
            labels += [
                _Label(sx.frac(x), 1.0 - sy.frac(y), _value(y, y_unit), "point-label", colour)
                for x, y in data
            ]
    for m in marks:
        drawn.append(_marker([to_view(m.x, m.y)], m.colour, m.shape, 9.0))
        labels.append(_Label(sx.frac(m.x), 1.0 - sy.frac(m.y), m.label, "mark-label"))
    _spread(labels)
    body = (
        f'<svg class="chart-lines" width="100%" height="100%" '
        f'viewBox="0 0 {VIEW:g} {height:.1f}" preserveAspectRatio="none">{"".join(drawn)}</svg>'
        + "".join(lb.markup() for lb in labels)
    )
    attrs = {
        "data-x0": f"{x0:.6g}",
        "data-x1": f"{x1:.6g}",
        "data-y0": f"{y0:.6g}",
        "data-y1": f"{y1:.6g}",
        "data-x-label": x_label.split(" (")[0],
        "data-x-unit": x_unit,
        "data-y-unit": y_unit,
        "data-hover": "xy" if equal_aspect or all(s.markers for s in series) else "x",
    }
    return _figure(
        chart_id,
        title,
        y_label,
        x_label,
        attrs,
        body,
        y_ticks,
        x_tick_pairs,
        legend,
        "line equal" if equal_aspect else "line",
        caption,
        f"0 0 {VIEW:g} {height:.1f}" if equal_aspect else None,
    )


def _value(v: float, unit: str) -> str:
    text = f"{v:.1f}" if abs(v) >= 10 else f"{v:.3g}"
    return f"{text} {unit}".strip()


# --- heat maps -----------------------------------------------------------------------------------


def viridis(f: float) -> str:
    """The viridis colour at fraction ``f`` in [0, 1]."""
    f = min(max(f, 0.0), 1.0) * (len(VIRIDIS) - 1)
    i = min(int(f), len(VIRIDIS) - 2)
    t = f - i
    a, b = VIRIDIS[i], VIRIDIS[i + 1]
    rgb = [round(int(a[k : k + 2], 16) * (1 - t) + int(b[k : k + 2], 16) * t) for k in (1, 3, 5)]
    return "#" + "".join(f"{c:02x}" for c in rgb)


def heatmap_chart(
    landscape: Mapping[str, Any],
    *,
    chart_id: str = "landscape",
    title: str = "Impact speed over the timing",
    x_label: str | None = None,
    y_label: str | None = None,
    x_symbol: str = "",
    y_symbol: str = "",
    caption: str = "",
) -> Markup:
    """A heat map of ``landscape`` (:meth:`sim.landscape.Landscape.to_dict`): the speed in
    viridis, contour lines with their speeds, the shoulder-constraint line and band, and the
    fitted, near-optimal and best swings marked.  A click reports the clicked parameters
    (``chart-pick`` event, charts.js); ``x_symbol``, ``y_symbol``: the parameters as the
    tooltip names them (default their names)."""
    ax, ay = landscape["x"], landscape["y"]
    xs, ys = ax["values"], ay["values"]
    z = landscape["speed"]
    finite = [v for row in z for v in row if v is not None and math.isfinite(v)]
    if not finite:
        return empty_chart(chart_id, title, "no swing on this grid reaches the ball")
    sx = Scale(xs[0], xs[-1], bool(ax.get("log")))
    sy = Scale(ys[0], ys[-1], bool(ay.get("log")))
    vmin, vmax = min(finite), max(finite)
    nx, ny = len(xs), len(ys)

    def edges(values: Sequence[float], scale: Scale) -> list[float]:
        """Cell edges (fractions): halfway between nodes, the outer ones on the span's ends."""
        f = [scale.frac(v) for v in values]
        mids = [0.5 * (a + b) for a, b in itertools.pairwise(f)]
        return [0.0, *mids, 1.0]

    ex, ey = edges(xs, sx), edges(ys, sy)
    bins: dict[int, list[str]] = {}
    for j in range(ny):
        for i in range(nx):
            v = z[j][i]
            if v is None or not math.isfinite(v):
                continue
            k = min(int((v - vmin) / (vmax - vmin or 1.0) * HEAT_BINS), HEAT_BINS - 1)
            x0, x1 = VIEW * ex[i], VIEW * ex[i + 1]
            y0, y1 = VIEW * (1 - ey[j + 1]), VIEW * (1 - ey[j])
            bins.setdefault(k, []).append(f"M{x0:.1f},{y0:.1f}H{x1:.1f}V{y1:.1f}H{x0:.1f}Z")
    cells = "".join(
        f'<path class="cells" d="{"".join(d)}" fill="{viridis((k + 0.5) / HEAT_BINS)}" '
        f'stroke="{viridis((k + 0.5) / HEAT_BINS)}" stroke-width="0.6" '
        'vector-effect="non-scaling-stroke"/>'
        for k, d in sorted(bins.items())
    )

    def path_d(path: Sequence[Sequence[float]], close: bool = False) -> str:
        pts = [(VIEW * sx.frac(p[0]), VIEW * (1 - sy.frac(p[1]))) for p in path]
        return "M" + "L".join(f"{a:.1f},{b:.1f}" for a, b in pts) + ("Z" if close else "")

    lines: list[str] = []
    labels: list[str] = []
    placed: list[tuple[float, float]] = []
    for c in landscape.get("contours", []):
        margin = c.get("kind") == "margin"
        for path in c["paths"]:
            if len(path) < 2:
                continue
            cls = "contour margin" if margin else "contour"
            dash = ' stroke-dasharray="2 3"' if margin else ""
            lines.append(
                f'<path class="{cls}" data-level="{c["level"]:.4g}" d="{path_d(path)}" '
                f'fill="none" stroke="{"#ffffff" if margin else "#1d2330"}" '
                f'stroke-width="{1.6 if margin else 0.9}" stroke-opacity="0.8" '
                f'vector-effect="non-scaling-stroke"{dash}/>'
            )
            if not margin:
                # Label each level once, at its path's middle, clear of labels already placed.
                spot = _label_spot(path, sx, sy, placed)
                if spot is not None:
                    fx, fy = spot
                    placed.append(spot)
                    labels.append(
                        f'<text class="contour-label" x="{_pct(fx)}" y="{_pct(fy)}" '
                        f'dy="0.32em" text-anchor="middle">{c["level"]:g}</text>'
                    )
    legend = []
    constraint = landscape.get("shoulder_constraint")
    if constraint:
        for path in constraint.get("band_paths", []):
            lines.append(
                f'<path class="band" d="{path_d(path, close=True)}" fill="#ffffff" '
                'fill-opacity="0.28" stroke="#ffffff" stroke-width="1" '
                'vector-effect="non-scaling-stroke"/>'
            )
        for path in constraint.get("line", []):
            lines.append(
                f'<path class="constraint" d="{path_d(path)}" fill="none" stroke="#000000" '
                'stroke-width="2.4" vector-effect="non-scaling-stroke"/>'
            )
        band_deg = math.degrees(constraint.get("band", 0.0))
        legend.append(
            _legend_item(
                "shoulders end where the fit's do (the search's constraint)",
                _swatch(BLACK),
            )
        )
        legend.append(
            _legend_item(
                f"within ±{constraint.get('band', 0.0):.2f} rad ({band_deg:.0f}°) of it",
                '<svg class="swatch" viewBox="0 0 28 12" aria-hidden="true">'
                '<rect x="1" y="1" width="26" height="10" fill="#7d8696" stroke="#ffffff"/>'
                '<rect x="1" y="1" width="26" height="10" fill="#ffffff" fill-opacity="0.28"/>'
                "</svg>",
            )
        )
    if any(c.get("kind") == "margin" for c in landscape.get("contours", [])):
        legend.append(
            _legend_item(
                "within 1 % of the best speed",
                '<svg class="swatch" viewBox="0 0 28 12" aria-hidden="true">'
                '<rect width="28" height="12" fill="#355f8d"/>'
                '<line x1="1" y1="6" x2="27" y2="6" stroke="#ffffff" stroke-width="1.6" '
                'stroke-dasharray="2 3"/></svg>',
            )
        )
    marks = landscape.get("marks", {})
    # The best-on-the-map ring is drawn first and larger: the near-optimal swing usually sits
    # inside it.
    styles = {
        "optimum": ("#000000", "ring", "best on this map", 19),
        "fitted": ("#ffffff", "round", "fitted swing", 11),
        "near_optimal": (VERMILLION, "square", "near-optimal swing", 11),
    }
    for key, (colour, shape, name, size) in styles.items():
        m = marks.get(key)
        if not m:
            continue
        vx, vy = VIEW * sx.frac(m["x"]), VIEW * (1 - sy.frac(m["y"]))
        cap = "square" if shape == "square" else "round"
        outline = _marker([(vx, vy)], "#000000", cap, size + 4)
        lines.append(
            f'<g class="mark" data-mark="{key}">{outline}{_marker([(vx, vy)], colour, shape, size)}'
            "</g>"
        )
        speed = m.get("speed")
        text = f"{name}: {speed:.2f} m/s" if speed is not None else name
        if key == "optimum" and m.get("resolution") is not None:
            text += f" (± {m['resolution']:.2f})"
        legend.append(
            _legend_item(text, _swatch(colour, shape=shape, line=False, outline="#000000"))
        )
    x_vals = log_ticks(xs[0], xs[-1]) if sx.log else _inner_ticks(xs[0], xs[-1])
    y_vals = log_ticks(ys[0], ys[-1]) if sy.log else _inner_ticks(ys[0], ys[-1])
    x_ticks = [(sx.frac(v), _tick_text(v, x_vals)) for v in x_vals]
    y_ticks = [(sy.frac(v), _tick_text(v, y_vals)) for v in y_vals]
    body = (
        f'<svg class="chart-lines" width="100%" height="100%" viewBox="0 0 {VIEW:g} {VIEW:g}" '
        f'preserveAspectRatio="none">{cells}{"".join(lines)}</svg>{"".join(labels)}'
    )
    grid_json = json.dumps(
        [[None if v is None else round(v, 2) for v in row] for row in z], separators=(",", ":")
    )
    attrs = {
        "data-x0": f"{xs[0]:.6g}",
        "data-x1": f"{xs[-1]:.6g}",
        "data-y0": f"{ys[0]:.6g}",
        "data-y1": f"{ys[-1]:.6g}",
        "data-x-log": "1" if sx.log else "",
        "data-y-log": "1" if sy.log else "",
        "data-x-name": ax["name"],
        "data-y-name": ay["name"],
        "data-x-label": x_symbol or ax["name"],
        "data-y-label": y_symbol or ay["name"],
        "data-x-unit": ax.get("unit", ""),
        "data-y-unit": ay.get("unit", ""),
        "data-x-nodes": json.dumps([_sig(v) for v in xs], separators=(",", ":")),
        "data-y-nodes": json.dumps([_sig(v) for v in ys], separators=(",", ":")),
        "data-grid": grid_json,
        "data-hover": "grid",
    }
    colourbar = _colourbar(vmin, vmax)
    return _figure(
        chart_id,
        title,
        y_label or f"{ay['name']} ({ay.get('unit', '')})",
        x_label or f"{ax['name']} ({ax.get('unit', '')})",
        attrs,
        body,
        y_ticks,
        x_ticks,
        legend,
        "heatmap",
        caption,
        after_legend=colourbar,
    )


def _label_spot(
    path: Sequence[Sequence[float]], sx: Scale, sy: Scale, placed: Sequence[tuple[float, float]]
) -> tuple[float, float] | None:
    """Where to write a contour's level: the vertex nearest its middle that is clear of the
    plot's edges and of the labels already placed (fractions of the plot), if any."""
    order = sorted(range(len(path)), key=lambda k: abs(k - len(path) // 2))
    for k in order:
        fx, fy = sx.frac(path[k][0]), 1 - sy.frac(path[k][1])
        if not (0.05 < fx < 0.95 and 0.06 < fy < 0.94):
            continue
        if all(abs(fx - a) > 0.09 or abs(fy - b) > 0.07 for a, b in placed):
            return fx, fy
    return None


def _inner_ticks(lo: float, hi: float) -> list[float]:
    return [v for v in nice_ticks(lo, hi, 6) if lo - 1e-12 <= v <= hi + 1e-12]


def _tick_text(v: float, ticks: Sequence[float]) -> str:
    steps = [b - a for a, b in itertools.pairwise(ticks)]
    step = min(steps) if steps else None
    if v >= 1000 and float(v).is_integer():
        return f"{v:.0f}"
    return tick_label(v, step)


def _colourbar(vmin: float, vmax: float) -> str:
    """The heat map's key: the viridis ramp from the slowest to the fastest swing (m/s)."""
    n = 24
    rects = "".join(
        f'<rect x="{100 * k / n:.3f}%" y="0" width="{100 / n + 0.2:.3f}%" height="12" '
        f'fill="{viridis((k + 0.5) / n)}"/>'
        for k in range(n)
    )
    ticks = nice_ticks(vmin, vmax, 5)
    step = ticks[1] - ticks[0] if len(ticks) > 1 else None
    labels = "".join(
        f'<text class="tick" x="{_pct((t - vmin) / (vmax - vmin or 1.0))}" y="27" '
        f'text-anchor="middle">{tick_label(t, step)}</text>'
        for t in ticks
        if vmin <= t <= vmax
    )
    return (
        '<div class="colourbar"><span class="colourbar-label">impact speed (m/s)</span>'
        f'<svg aria-hidden="true">{rects}{labels}</svg></div>'
    )
