"""A whole-swing capture in the dashboard, in headless Chromium: uploaded through the form (C3D,
told apart by content, with a mapping chosen), shown whole on the swing's page with its
segmentation and dropped frames, and re-trimmed and reset from the page."""

from __future__ import annotations

from pathlib import Path

from sqlmodel import Session

from app.db import get_engine
from app.models import Swing


def _capture_file(tmp_path: Path) -> Path:
    """G. M. Hunt's fitted swing as a 240 Hz plug-in-gait lab records it, 2 % of the frames
    with a marker dropped (sim.capture.synthetic)."""
    from sim.capture.synthetic import write_capture
    from sim.presets import preset

    model, params = preset("gmh")
    path = tmp_path / "lab export.c3d"
    write_capture(path, model, params, rate=240.0, drop_fraction=0.02, seed=1)
    return path


def _n_samples(service, swing_id: int) -> int:
    with Session(get_engine(service.settings)) as s:
        swing = s.get(Swing, swing_id)
        assert swing is not None
        return swing.n_samples


def test_a_capture_is_uploaded_shown_whole_and_retrimmed(logged_in, service, tmp_path, shots):
    page = logged_in
    page.set_viewport_size({"width": 1440, "height": 900})
    page.goto(f"{service.base}/dashboard/golfers/{service.golfer_id}")
    page.set_input_files("#file", str(_capture_file(tmp_path)))
    page.select_option("#mapping", "plug-in-gait")
    page.select_option("#left_handed", "false")
    page.fill("#label", "lab capture")
    with page.expect_response(lambda r: r.request.method == "POST") as response:
        page.click("#upload button[type=submit]")
    assert response.value.status == 303, response.value.text()
    page.wait_for_url("**/dashboard/swings/*")
    swing_id = int(page.url.rsplit("/", 1)[1])
    try:
        section = page.locator("#capture")
        assert "C3D, 530 frames at 240 Hz" in section.inner_text()
        chart = page.locator("#chart-capture-speed")
        assert chart.locator("rect.band").count() == 2
        labels = chart.locator(".mark-label").all_text_contents()
        assert [x.split()[0] for x in labels] == ["top", "impact"]
        dropped = chart.locator("g.series[data-series='frame with a marker not seen']")
        assert dropped.count() == 1
        assert page.locator("#impact-reason").inner_text().startswith("the club face crosses")
        assert "angular velocity" in page.locator("#top-reason").inner_text()
        shot = shots / "capture-1440.png"
        section.screenshot(path=str(shot))
        assert shot.stat().st_size < 300_000

        automatic = _n_samples(service, swing_id)
        top = float(page.input_value("#top_s"))
        page.fill("#top_s", f"{top + 0.02:.4f}")
        with page.expect_response(lambda r: r.request.method == "POST") as response:
            page.click("#set-segmentation")
        assert response.value.status == 303, response.value.text()
        page.wait_for_selector("#reset-segmentation")
        assert page.locator("#top-reason").inner_text() == "given"
        assert _n_samples(service, swing_id) < automatic
        # A time the capture cannot take: the page says why, and nothing changes.
        page.fill("#impact_s", "99")
        with page.expect_response(lambda r: r.request.method == "POST") as response:
            page.click("#set-segmentation")
        assert response.value.status == 422
        assert "outside the capture" in page.locator(".error").inner_text()
        with page.expect_response(lambda r: r.request.method == "POST") as response:
            page.click("#reset-segmentation")
        assert response.value.status == 303
        page.wait_for_selector("#top-reason")
        assert page.locator("#reset-segmentation").count() == 0
        assert _n_samples(service, swing_id) == automatic
    finally:
        with service.api() as api:  # leave the shared golfer as the other tests expect him
            api.delete(f"/swings/{swing_id}").raise_for_status()
