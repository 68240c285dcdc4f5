"""The report as printable HTML: a Jinja template, the dashboard's charts, print CSS."""

from __future__ import annotations

from pathlib import Path

from jinja2 import Environment, FileSystemLoader, select_autoescape

from app.dashboard import views
from app.report.data import ReportData

TEMPLATES = Path(__file__).parent / "templates"
_env = Environment(
    loader=FileSystemLoader(TEMPLATES), autoescape=select_autoescape(["html"]), trim_blocks=True
)
#: Where the page finds its stylesheets and script: the dashboard serves them (a
#: Content-Security-Policy of its own origin allows nothing inline).
STATIC = "/dashboard/static"


def render_html(data: ReportData, static: str = STATIC) -> str:
    """The report as one HTML page (A4 when printed)."""
    sequences = {
        key: seq
        for key, seq in (("sequence_fit", data.sequence_fit), ("sequence_opt", data.sequence_opt))
        if seq
    }
    return _env.get_template("report.html").render(
        r=data,
        static=static,
        sequence=views.sequence_pair(sequences),
        trend=views.golfer_trend_charts(list(data.trend)),
    )
