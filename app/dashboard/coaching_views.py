"""The swing page's coaching half as charts and rows: what-if sliders and charts, cues, the
speed landscape (``templates/_coaching.html`` draws it)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from markupsafe import Markup
from sqlmodel import Session

from app import coaching, crud
from app.dashboard.charts import GREEN, ORANGE, Series, line_chart
from app.dashboard.views import FIT_COLOUR, OPT_COLOUR, landscape_chart

#: The what-if's torques: shoulder, arm and wrist in the segment colours of the other charts.
TORQUES = (("tau_s", "shoulder", FIT_COLOUR), ("tau_a", "arm", ORANGE), ("tau_w", "wrist", GREEN))


# -- charts --------------------------------------------------------------------------------
def whatif_charts(
    fit_history: Mapping[str, Any] | None, history: Mapping[str, Any] | None
) -> dict[str, Markup]:
    """The what-if's club-head speed and torques (solid) over the fit's (dashed)."""

    def series(
        h: Mapping[str, Any] | None, key: str, name: str, colour: str, dashed: bool
    ) -> list[Series]:
        if not h or key not in h:
            return []
        return [Series(name, list(h["t"]), list(h[key]), colour=colour, dashed=dashed)]

    speed = series(history, "head_speed", "club head, what-if", OPT_COLOUR, False)
    speed += series(fit_history, "head_speed", "club head, fit", FIT_COLOUR, True)
    torques = []
    for key, name, colour in TORQUES:
        torques += series(history, key, f"{name}, what-if", colour, False)
        torques += series(fit_history, key, f"{name}, fit", colour, True)
    x_label = "time from the start of the downswing (s)"
    return {
        "speed": line_chart(
            speed,
            title="What-if: club-head speed",
            x_label=x_label,
            y_label="speed (m/s)",
            x_unit="s",
            y_unit="m/s",
            chart_id="whatif-speed-chart",
            y_zero=True,
        ),
        "torque": line_chart(
            torques,
            title="What-if: torques",
            x_label=x_label,
            y_label="torque (N m)",
            x_unit="s",
            y_unit="N m",
            chart_id="whatif-torque-chart",
        ),
    }


def _slider_row(s: coaching.SliderPublic) -> dict[str, Any]:
    """A slider with its range input's positions: the value itself, or log10 of a rate."""

    def pos(v: float) -> float:
        return math.log10(v) if s.log else v

    return {
        **s.model_dump(),
        "position_lower": pos(s.lower),
        "position_upper": pos(s.upper),
        "position_fitted": pos(min(max(s.fitted, s.lower), s.upper)),
    }


def coaching_context(session: Session, bundle: crud.SwingBundle) -> dict[str, Any]:
    """What the swing page's coaching partial draws: sliders and the what-if at the fit,
    cues, the speed landscape (computed once, stored with the near-optimal result)."""
    out: dict[str, Any] = {"sliders": [], "cues": None, "landscape": None, "charts": {}}
    fit, opt = bundle.fit, bundle.optimize
    if not fit or "parameters" not in fit:
        return out
    sliders = coaching.sliders(fit["model"], fit["parameters"], opt["parameters"] if opt else None)
    # The timing the near-optimal search moved first: what the coach is most likely to try.
    sliders.sort(key=lambda s: s.near_optimal is None or s.near_optimal == s.fitted)
    out["sliders"] = [_slider_row(s) for s in sliders]
    out["charts"] = whatif_charts(fit.get("history"), fit.get("history"))
    out["cues"] = coaching.cues(bundle)
    found = coaching.landscape(session, bundle)
    if isinstance(found, dict):
        out["landscape"] = landscape_chart(found)
        out["landscape_marks"] = found.get("marks", {})
    elif isinstance(found, str):
        out["landscape_error"] = found
    return out
