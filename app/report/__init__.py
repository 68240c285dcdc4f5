"""The golfer's report: one printable page per swing (or session), as HTML and as PDF.

The renderers take a plain :class:`~app.report.data.ReportData` and read no database: the
routes that serve the report gather its data and hand it over.
"""

from app.report.data import BodyRow, ReportData, body_rows
from app.report.html import render_html
from app.report.pdf import render_pdf

__all__ = ["BodyRow", "ReportData", "body_rows", "render_html", "render_pdf"]
