"""The report's HTML in chromium: on screen at a phone's and a laptop's width, and printed
(print CSS) as one A4 page whose image is not blank."""

from __future__ import annotations

import numpy as np
import pypdfium2 as pdfium
import pytest

from app.report import render_html
from tests.browser.test_charts import CSP, WATCH_CSP
from tests.test_report import ink, pages, report


def serve_report(page, service, n_sessions: int) -> str:
    html = render_html(report(n_sessions))
    url = f"{service.base}/dashboard/__report-test-{n_sessions}"
    page.route(
        url,
        lambda route: route.fulfill(
            status=200,
            headers={"content-type": "text/html; charset=utf-8", "content-security-policy": CSP},
            body=html,
        ),
    )
    page.add_init_script(WATCH_CSP)
    return url


@pytest.mark.parametrize("n_sessions", [1, 5])
def test_report_prints_on_one_a4_page(page, service, artifacts, n_sessions):
    page.goto(serve_report(page, service, n_sessions))
    page.emulate_media(media="print")
    pdf = page.pdf(format="A4", print_background=True)
    doc = pdfium.PdfDocument(pdf)
    try:
        assert len(doc) == 1, f"the printed report runs to {len(doc)} pages"
        text = " ".join(doc[0].get_textpage().get_text_range().split())
    finally:
        doc.close()
    (img,) = pages(pdf)
    thirds = np.array_split(ink(img), 3, axis=0)
    assert all(t.mean() > 0.01 for t in thirds), [t.mean() for t in thirds]
    assert "What to work on" in text and "Release the wrists at" in text
    assert page.evaluate("window.__csp") == []
    import imageio.v3 as iio

    iio.imwrite(artifacts / f"report-print-{n_sessions}-sessions.png", img)


@pytest.mark.parametrize("width", [390, 1440])
def test_report_on_screen(page, service, artifacts, width):
    page.set_viewport_size({"width": width, "height": 900})
    page.goto(serve_report(page, service, 1))
    sheet = page.locator("main.sheet").bounding_box()
    assert sheet["width"] <= width
    # Every chart fits the sheet; nothing runs off the side of a phone.
    overflow = page.evaluate("document.documentElement.scrollWidth - window.innerWidth")
    assert overflow <= 0
    assert page.locator("figure.chart").count() == 4
    assert page.evaluate("window.__csp") == []
    page.screenshot(path=str(artifacts / f"report-screen-{width}.png"), full_page=True)
