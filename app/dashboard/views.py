"""Turning stored results into what the dashboard pages draw: charts and tables."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from markupsafe import Markup

from app.dashboard.charts import Series, line_chart
from app.dashboard.data import SwingBundle
from app.schemas import SessionPoint

STRENGTHS = (("tau_smx", "τ_smx shoulders"), ("tau_amx", "τ_amx arms"), ("tau_wmx", "τ_wmx wrists"))
FIT_COLOUR, OPT_COLOUR = "#1e50e6", "#e0781e"
# A parameter whose standard deviation exceeds this fraction of its value is flagged, even if
# the fit did not list it as poorly identified.
LOOSE_FRACTION = 0.25


def golfer_trend_charts(sessions: list[SessionPoint]) -> list[Markup]:
    if not sessions:
        return []
    first = sessions[0].date
    days = [
        (s.date - first).days + i * 1e-3 for i, s in enumerate(sessions)
    ]  # same-day sessions stay in order
    x_label = f"days since {first:%d %b %Y}"
    strengths = [
        Series(label, days, [_num(s.strengths.get(key)) for s in sessions], colour=c, dots=True)
        for (key, label), c in zip(STRENGTHS, ("#e0781e", "#1e50e6", "#14aa3c"))
    ]
    speeds = [
        Series(
            "fitted impact speed",
            days,
            [_num(s.impact_speed) for s in sessions],
            colour=FIT_COLOUR,
            dots=True,
        ),
        Series(
            "near-optimal speed",
            days,
            [_num(s.optimized_speed) for s in sessions],
            colour=OPT_COLOUR,
            dashed=True,
            dots=True,
        ),
    ]
    return [
        line_chart(
            strengths,
            title="Fitted strengths",
            x_label=x_label,
            y_label="torque (N m)",
            chart_id="trend-strengths",
        ),
        line_chart(
            speeds, title="Impact speed", x_label=x_label, y_label="m/s", chart_id="trend-speed"
        ),
    ]


def _num(v: Any) -> float:
    return float(v) if isinstance(v, (int, float)) and math.isfinite(v) else math.nan


def _history_series(
    history: dict[str, list[float]] | None, key: str, name: str, colour: str, dashed: bool
) -> list[Series]:
    if not history or key not in history:
        return []
    return [Series(name, history["t"], history[key], colour=colour, dashed=dashed)]


def swing_charts(bundle: SwingBundle) -> dict[str, Markup]:
    fit_h = (bundle.fit or {}).get("history")
    opt_h = (bundle.optimize or {}).get("history")
    charts: dict[str, Markup] = {}
    rec = bundle.recording
    pos: list[Series] = []
    fitted = (bundle.fit or {}).get("fitted")
    if fitted:
        pos += [
            Series("fitted wrist", fitted["wrist_y"], fitted["wrist_z"], colour="#555555"),
            Series("fitted club head", fitted["head_y"], fitted["head_z"], colour=FIT_COLOUR),
        ]
    # Measured points last, so the fitted lines do not hide them.
    pos += [
        Series(
            "recorded wrist",
            rec["wrist"][:, 0].tolist(),
            rec["wrist"][:, 1].tolist(),
            colour="#111111",
            markers=True,
        ),
        Series(
            "recorded club head",
            rec["club"][:, 0].tolist(),
            rec["club"][:, 1].tolist(),
            colour="#d01414",
            markers=True,
        ),
    ]
    charts["positions"] = line_chart(
        pos,
        title="Measured and fitted positions in the swing plane",
        x_label="y toward target (m)",
        y_label="z up the plane (m)",
        width=560,
        height=420,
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
            series, title=name, x_label="t (s)", y_label="N m", chart_id=f"torque-{key}"
        )
    speed = _history_series(fit_h, "head_speed", "club head, fit", FIT_COLOUR, False)
    speed += _history_series(fit_h, "wrist_speed", "wrist, fit", "#14aa3c", False)
    speed += _history_series(opt_h, "head_speed", "club head, near-optimal", OPT_COLOUR, True)
    speed += _history_series(opt_h, "wrist_speed", "wrist, near-optimal", "#c814c8", True)
    charts["speed"] = line_chart(
        speed, title="Club-head and wrist speed", x_label="t (s)", y_label="m/s", chart_id="speed"
    )
    return charts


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
