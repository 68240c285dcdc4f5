"""Inline SVG charts drawn on the server: no JavaScript library, nothing fetched from a CDN.

A chart is a list of :class:`Series` on shared axes.  Every series becomes one ``<path>`` (or a
group of ``<circle>`` markers) carrying ``data-series`` so tests and stylesheets can find it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from html import escape

from markupsafe import Markup

PALETTE = ("#1e50e6", "#e0781e", "#14aa3c", "#c814c8", "#d01414", "#555555")


@dataclass(frozen=True)
class Series:
    name: str
    x: Sequence[float]
    y: Sequence[float]
    colour: str = ""
    dashed: bool = False
    markers: bool = False  # points instead of a line (measured data)
    dots: bool = False  # a line with a dot at each point (one per session)


def nice_ticks(lo: float, hi: float, target: int = 5) -> list[float]:
    """Round tick values covering [lo, hi] (1, 2 or 5 times a power of ten apart)."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return []
    if hi <= lo:
        hi = lo + (abs(lo) or 1.0)
    raw = (hi - lo) / max(target, 1)
    mag = 10 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1, 2, 5, 10) if m * mag >= raw)
    first = math.ceil(lo / step - 1e-9) * step
    ticks = []
    v = first
    while v <= hi + step * 1e-9:
        ticks.append(round(v, 10))
        v += step
    return ticks


def _fmt(v: float) -> str:
    return f"{v:.4g}"


def line_chart(
    series: Sequence[Series],
    *,
    title: str,
    x_label: str,
    y_label: str,
    width: int = 560,
    height: int = 260,
    equal_aspect: bool = False,
    chart_id: str = "",
) -> Markup:
    """An SVG line chart.  ``equal_aspect`` keeps one metre one metre (positions in the plane)."""
    finite = [
        (x, y)
        for s in series
        for x, y in zip(s.x, s.y)
        if x is not None and y is not None and math.isfinite(x) and math.isfinite(y)
    ]
    left, right, top, bottom = 58, 12, 26, 40
    pw, ph = width - left - right, height - top - bottom
    head = (
        f'<svg class="chart" id="{escape(chart_id)}" viewBox="0 0 {width} {height}" width="{width}" '
        f'height="{height}" role="img" aria-label="{escape(title)}" xmlns="http://www.w3.org/2000/svg">'
        f'<text class="title" x="{left}" y="16">{escape(title)}</text>'
    )
    if not finite:
        return Markup(
            head + f'<text class="empty" x="{left}" y="{top + ph / 2}">no data</text></svg>'
        )
    xs, ys = zip(*finite)
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    if x1 == x0:
        x1 = x0 + 1.0
    pad = 0.05 * ((y1 - y0) or abs(y0) or 1.0)
    y0, y1 = y0 - pad, y1 + pad
    if equal_aspect:
        # Widen whichever range is short so both axes have the same metres per pixel.
        scale = max((x1 - x0) / pw, (y1 - y0) / ph)
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        x0, x1 = cx - scale * pw / 2, cx + scale * pw / 2
        y0, y1 = cy - scale * ph / 2, cy + scale * ph / 2

    def px(x: float) -> float:
        return left + (x - x0) / (x1 - x0) * pw

    def py(y: float) -> float:
        return top + (y1 - y) / (y1 - y0) * ph

    parts = [head, f'<rect class="plot" x="{left}" y="{top}" width="{pw}" height="{ph}"/>']
    for t in nice_ticks(x0, x1):
        parts.append(
            f'<line class="grid" x1="{px(t):.1f}" x2="{px(t):.1f}" y1="{top}" y2="{top + ph}"/>'
            f'<text class="tick" x="{px(t):.1f}" y="{top + ph + 14}" text-anchor="middle">{_fmt(t)}</text>'
        )
    for t in nice_ticks(y0, y1):
        parts.append(
            f'<line class="grid" x1="{left}" x2="{left + pw}" y1="{py(t):.1f}" y2="{py(t):.1f}"/>'
            f'<text class="tick" x="{left - 5}" y="{py(t) + 4:.1f}" text-anchor="end">{_fmt(t)}</text>'
        )
    parts.append(
        f'<text class="axis" x="{left + pw / 2}" y="{height - 6}" text-anchor="middle">{escape(x_label)}</text>'
        f'<text class="axis" transform="translate(14 {top + ph / 2}) rotate(-90)" text-anchor="middle">'
        f"{escape(y_label)}</text>"
    )
    parts.append(
        f'<clipPath id="clip-{escape(chart_id)}"><rect x="{left}" y="{top}" width="{pw}" height="{ph}"/></clipPath>'
    )
    legend_x = left + 8
    for i, s in enumerate(series):
        colour = s.colour or PALETTE[i % len(PALETTE)]
        pts = [
            (px(x), py(y))
            for x, y in zip(s.x, s.y)
            if x is not None and y is not None and math.isfinite(x) and math.isfinite(y)
        ]
        name = escape(s.name)
        if s.markers:
            dots = "".join(f'<circle cx="{a:.1f}" cy="{b:.1f}" r="2.2"/>' for a, b in pts)
            parts.append(
                f'<g class="series markers" data-series="{name}" fill="{colour}">{dots}</g>'
            )
        elif pts:
            d = "M" + " L".join(f"{a:.1f},{b:.1f}" for a, b in pts)
            dash = ' stroke-dasharray="6 4"' if s.dashed else ""
            parts.append(
                f'<path class="series" data-series="{name}" clip-path="url(#clip-{escape(chart_id)})" d="{d}" '
                f'stroke="{colour}" fill="none" stroke-width="1.8"{dash}/>'
            )
            if s.dots:
                parts.append(
                    "".join(
                        f'<circle cx="{a:.1f}" cy="{b:.1f}" r="3" fill="{colour}"/>' for a, b in pts
                    )
                )
        ly = top + 14 + 14 * i
        parts.append(
            f'<rect class="legend" x="{legend_x + pw - 170}" y="{ly - 8}" width="10" height="10" fill="{colour}"/>'
            f'<text class="legend" x="{legend_x + pw - 155}" y="{ly + 1}">{name}</text>'
        )
    parts.append("</svg>")
    return Markup("".join(parts))
