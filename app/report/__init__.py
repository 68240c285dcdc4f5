"""The golfer's report: one printable page per swing (or session), as HTML and as PDF.

The renderers take a plain :class:`~app.report.data.ReportData` and read no database: the
routes that serve the report gather its data and hand it over.  ``render_pdf`` loads
matplotlib on first use only, so importing this package stays light.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from app.report.data import BodyRow, ReportData, body_rows
from app.report.html import render_html

if TYPE_CHECKING:
    from app.report.pdf import render_pdf

__all__ = ["BodyRow", "ReportData", "body_rows", "render_html", "render_pdf"]


def __getattr__(name: str) -> Any:
    if name == "render_pdf":
        from app.report.pdf import render_pdf

        return render_pdf
    raise AttributeError(f"module 'app.report' has no attribute {name!r}")
