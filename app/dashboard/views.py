"""Turning stored results into what the dashboard pages draw: charts and tables."""

from __future__ import annotations

import datetime as dt
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from markupsafe import Markup

from app.crud import SwingBundle
from app.dashboard.charts import (
    BLACK,
    BLUE,
    GREEN,
    ORANGE,
    PURPLE,
    VERMILLION,
    Mark,
    Series,
    empty_chart,
    heatmap_chart,
    line_chart,
    nice_ticks,
)
from app.schemas import SessionPoint
from sim.sequence import SequenceError, kinematic_sequence

STRENGTHS = (("tau_smx", "τ_smx shoulders"), ("tau_amx", "τ_amx arms"), ("tau_wmx", "τ_wmx wrists"))
#: The fit solid blue, the near-optimal swing dashed vermillion, on every chart.
FIT_COLOUR, OPT_COLOUR = BLUE, VERMILLION
#: Shoulders, arms, club: the same colour and marker wherever a segment is drawn.
SEGMENT_STYLE = {"shoulders": (BLUE, "round"), "arms": (ORANGE, "square"), "club": (GREEN, "ring")}
#: Up to this many sessions a trend labels every point with its value (beyond, hover shows it)
#: and ticks every session's date.
LABELLED_SESSIONS = 3
DATED_SESSIONS = 8
# A parameter whose standard deviation exceeds this fraction of its value is flagged, even if
# the fit did not list it as poorly identified.
LOOSE_FRACTION = 0.25


def _session_axis(
    dates: Sequence[dt.date],
) -> tuple[list[float], list[tuple[float, str]], tuple[float, float]]:
    """x of each session (days since the first; same-day sessions a hair apart, in order), the
    date ticks and the span drawn (padded so that no point sits on the plot's edge)."""
    first = dates[0]
    days = [(d - first).days + i * 1e-3 for i, d in enumerate(dates)]
    span = days[-1] - days[0]
    pad = max(0.5, 0.08 * span)
    fmt = "%d %b %Y" if len(set(dates)) == 1 or dates[0].year != dates[-1].year else "%d %b"
    if len(set(dates)) <= DATED_SESSIONS:
        seen: dict[dt.date, float] = {}
        for d, x in zip(dates, days):
            seen.setdefault(d, x)
        ticks = [(x, f"{d:{fmt}}") for d, x in seen.items()]
    else:
        ticks = [
            (v, f"{first + dt.timedelta(days=v):{fmt}}")
            for v in nice_ticks(days[0], days[-1], 5)
            if days[0] - pad <= v <= days[-1] + pad
        ]
    return days, ticks, (days[0] - pad, days[-1] + pad)


def golfer_trend_charts(sessions: list[SessionPoint]) -> list[Markup]:
    """The strength and speed trends over a golfer's sessions.  One session is a set of
    labelled points over its date, not an empty axis."""
    if not sessions:
        return []
    days, ticks, domain = _session_axis([s.date for s in sessions])
    label = len(sessions) <= LABELLED_SESSIONS
    x_label = "session date"
    strengths = [
        Series(
            name,
            days,
            [_num(s.strengths.get(key)) for s in sessions],
            colour=colour,
            dots=True,
            shape=shape,
            labels=label,
        )
        for (key, name), (colour, shape) in zip(
            STRENGTHS, ((BLUE, "round"), (ORANGE, "square"), (GREEN, "ring"))
        )
    ]
    speeds = [
        Series(
            "fitted impact speed",
            days,
            [_num(s.impact_speed) for s in sessions],
            colour=FIT_COLOUR,
            dots=True,
            labels=label,
        ),
        Series(
            "near-optimal speed",
            days,
            [_num(s.optimized_speed) for s in sessions],
            colour=OPT_COLOUR,
            dashed=True,
            dots=True,
            shape="square",
            labels=label,
        ),
    ]
    return [
        line_chart(
            strengths,
            title="Fitted strengths",
            x_label=x_label,
            y_label="torque (N m)",
            chart_id="trend-strengths",
            y_unit="N m",
            x_ticks=ticks,
            x_domain=domain,
            y_zero=True,
        ),
        line_chart(
            speeds,
            title="Impact speed",
            x_label=x_label,
            y_label="club-head speed at impact (m/s)",
            chart_id="trend-speed",
            y_unit="m/s",
            x_ticks=ticks,
            x_domain=domain,
        ),
    ]


def _num(v: Any) -> float:
    return float(v) if isinstance(v, (int, float)) and math.isfinite(v) else math.nan


def _history_series(
    history: Mapping[str, Any] | None,
    key: str,
    name: str,
    colour: str,
    dashed: bool,
) -> list[Series]:
    if not history or key not in history:
        return []
    return [Series(name, list(history["t"]), list(history[key]), colour=colour, dashed=dashed)]


def swing_charts(bundle: SwingBundle) -> dict[str, Markup]:
    fit_h = (bundle.fit or {}).get("history")
    opt_h = (bundle.optimize or {}).get("history")
    charts: dict[str, Markup] = {}
    rec = bundle.recording
    pos: list[Series] = []
    fitted = (bundle.fit or {}).get("fitted")
    if fitted:
        pos += [
            Series("fitted wrist", list(fitted["wrist_y"]), list(fitted["wrist_z"]), colour=GREEN),
            Series("fitted club head", list(fitted["head_y"]), list(fitted["head_z"]), colour=BLUE),
        ]
    # Measured points last, so the fitted lines do not hide them.  An elementary swing of a
    # session has no club (a torso swing no wrist either): its shoulder is drawn instead.
    for marker, name, colour, shape in (
        ("wrist", "recorded wrist", BLACK, "round"),
        ("club", "recorded club head", ORANGE, "square"),
        ("shoulder", "recorded shoulder", PURPLE, "ring"),
    ):
        if marker in rec and (marker != "shoulder" or "club" not in rec):
            points = rec[marker]
            pos.append(
                Series(
                    name,
                    points[:, 0].tolist(),
                    points[:, 1].tolist(),
                    colour=colour,
                    markers=True,
                    shape=shape,
                )
            )
    charts["positions"] = line_chart(
        pos,
        title="Measured and fitted positions in the swing plane",
        x_label="y toward target (m)",
        y_label="z up the plane (m)",
        x_unit="m",
        y_unit="m",
        equal_aspect=True,
        chart_id="positions",
    )
    for key, name in (
        ("tau_s", "Shoulder torque"),
        ("tau_a", "Arm torque"),
        ("tau_w", "Wrist torque"),
    ):
        series = _history_series(fit_h, key, "fit", FIT_COLOUR, False)
        series += _history_series(opt_h, key, "near-optimal", OPT_COLOUR, True)
        charts[key] = line_chart(
            series,
            title=name,
            x_label="time from the start of the downswing (s)",
            y_label="torque (N m)",
            x_unit="s",
            y_unit="N m",
            chart_id=f"torque-{key}",
        )
    speed = _history_series(fit_h, "head_speed", "club head, fit", FIT_COLOUR, False)
    speed += _history_series(fit_h, "wrist_speed", "wrist, fit", GREEN, False)
    speed += _history_series(opt_h, "head_speed", "club head, near-optimal", OPT_COLOUR, True)
    speed += _history_series(opt_h, "wrist_speed", "wrist, near-optimal", PURPLE, True)
    charts["speed"] = line_chart(
        speed,
        title="Club-head and wrist speed",
        x_label="time from the start of the downswing (s)",
        y_label="speed (m/s)",
        x_unit="s",
        y_unit="m/s",
        chart_id="speed",
    )
    charts.update(sequence_charts(fit_h, opt_h))
    return charts


def sequence_charts(
    fit_history: Mapping[str, Any] | None, optimal_history: Mapping[str, Any] | None
) -> dict[str, Markup]:
    """The kinematic sequence of the fit and of the near-optimal swing from their histories
    (``sequence_fit``, ``sequence_opt``); see :func:`sequence_pair`."""
    found: dict[str, Mapping[str, Any] | str] = {}
    for key, history in (("sequence_fit", fit_history), ("sequence_opt", optimal_history)):
        if history:
            try:
                found[key] = kinematic_sequence(history).to_dict()
            except SequenceError as exc:
                found[key] = str(exc)
    return sequence_pair(found)


def sequence_pair(sequences: Mapping[str, Mapping[str, Any] | str]) -> dict[str, Markup]:
    """Kinematic-sequence charts from :meth:`sim.sequence.KinematicSequence.to_dict` forms
    keyed ``sequence_fit`` / ``sequence_opt`` (a string: why there is none), on one speed
    scale, each segment's peak marked with its time and the order said in words."""
    peak = max(
        (
            s["peak_omega"]
            for q in sequences.values()
            if not isinstance(q, str)
            for s in q["segments"]
        ),
        default=0.0,
    )
    titles = {
        "sequence_fit": "Kinematic sequence, fit",
        "sequence_opt": "Kinematic sequence, near-optimal",
    }
    charts = {}
    for key, seq in sequences.items():
        chart_id = key.replace("_", "-")
        if isinstance(seq, str):
            charts[key] = empty_chart(chart_id, titles[key], seq)
            continue
        series = [
            Series(
                s["name"],
                list(seq["t"]),
                list(s["omega"]),
                colour=SEGMENT_STYLE[s["name"]][0],
                dashed=key == "sequence_opt",
            )
            for s in seq["segments"]
        ]
        marks = [
            Mark(
                s["peak_time"],
                s["peak_omega"],
                f"{s['peak_time']:.3f} s",
                SEGMENT_STYLE[s["name"]][0],
            )
            for s in seq["segments"]
        ]
        charts[key] = line_chart(
            series,
            title=titles[key],
            x_label="time from the start of the downswing (s)",
            y_label="angular speed (rad/s)",
            x_unit="s",
            y_unit="rad/s",
            chart_id=chart_id,
            y_zero=True,
            y_domain=(0.0, peak),
            marks=marks,
            caption=seq["summary"],
        )
    return charts


SYMBOLS = {
    "t_w": "t_w",
    "tau_a1": "τ_a1",
    "t_s": "t_s",
    "t_a": "t_a",
    "tau_s2": "τ_s2",
    "tau_a2": "τ_a2",
    "tau_a0": "τa0",
}


def _amount(v: float, axis: Mapping[str, Any]) -> str:
    """A parameter value with its unit: times to the millisecond, the rest to 4 digits."""
    unit = axis.get("unit", "")
    text = f"{v:.3f}" if unit == "s" else f"{v:.4g}"
    return f"{text} {unit}".strip()


def landscape_chart(landscape: Mapping[str, Any]) -> Markup:
    """The speed landscape (:meth:`sim.landscape.Landscape.to_dict`) as a heat map, with the
    timing margin in words."""
    names = {
        "t_w": "wrist release t_w (s)",
        "tau_a1": "arm-torque rate τ_a1 (N m/s, log scale)",
        "t_s": "shoulder slope start t_s (s)",
        "t_a": "arm slope start t_a (s)",
        "tau_s2": "late shoulder slope τ_s2 (N m/s)",
        "tau_a2": "late arm slope τ_a2 (N m/s)",
        "tau_a0": "starting arm torque τa0 (N m)",
    }
    x, y = landscape["x"], landscape["y"]
    margin = landscape.get("margin")
    caption = ""
    if margin:
        spans = [
            f"{SYMBOLS.get(axis['name'], axis['name'])} {_amount(lo, axis)}–{_amount(hi, axis)}"
            for axis, (lo, hi) in ((x, margin["x"]), (y, margin["y"]))
        ]
        where = "along the shoulder line" if landscape.get("shoulder_constraint") else "on the map"
        caption = (
            f"Within {100 * (1 - margin['fraction']):.0f} % of the best speed {where}: "
            f"{spans[0]}, {spans[1]}.  A wide window forgives a mistimed swing; a narrow one "
            "does not."
        )
    return heatmap_chart(
        landscape,
        x_label=names.get(x["name"], x["name"]),
        y_label=names.get(y["name"], y["name"]),
        x_symbol=SYMBOLS.get(x["name"], x["name"]),
        y_symbol=SYMBOLS.get(y["name"], y["name"]),
        caption=caption,
    )


@dataclass
class ParamRow:
    name: str
    value: float
    sigma: float | None
    relative: float | None  # sigma / |value|
    unit: str
    meaning: str
    poorly_identified: bool


def parameter_rows(fit: dict[str, Any] | None) -> list[ParamRow]:
    if not fit:
        return []
    from sim.models import MODELS  # the units and meanings of the fitted model's parameters

    model = MODELS.get(fit.get("model", ""))
    specs = model.parameters if model else {}
    sigmas = fit.get("uncertainties") or {}
    poor = set(fit.get("poorly_identified") or [])
    rows = []
    for name, value in (fit.get("parameters") or {}).items():
        if name not in sigmas:
            continue  # held fixed in the fit: body data, not identified from this swing
        sigma = sigmas.get(name)
        rel = abs(sigma / value) if sigma is not None and value else None
        spec = specs.get(name)
        flagged = name in poor or sigma is None or (rel is not None and rel > LOOSE_FRACTION)
        rows.append(
            ParamRow(
                name,
                float(value),
                sigma,
                rel,
                spec.unit if spec else "",
                spec.doc if spec else "",
                flagged,
            )
        )
    return rows
