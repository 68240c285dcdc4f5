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


def _upload(
    page, service, path: Path, label: str, fills: dict[str, str] | None = None, **selects: str
) -> int:
    """Upload a capture through the golfer page's form (selects and fields by id); the new
    swing's id."""
    page.set_viewport_size({"width": 1440, "height": 900})
    page.goto(f"{service.base}/dashboard/golfers/{service.golfer_id}")
    page.set_input_files("#file", str(path))
    for name, value in selects.items():
        page.select_option(f"#{name}", value)
    for name, value in (fills or {}).items():
        page.fill(f"#{name}", value)
    page.fill("#label", label)
    with page.expect_response(lambda r: r.request.method == "POST") as response:
        page.click("#upload button[type=submit]")
    assert response.value.status == 303, response.value.text()
    page.wait_for_url("**/dashboard/swings/*")
    return int(page.url.rsplit("/", 1)[1])


def test_a_capture_is_uploaded_shown_whole_and_retrimmed(logged_in, service, tmp_path, shots):
    page = logged_in
    swing_id = _upload(
        page,
        service,
        _capture_file(tmp_path),
        "lab capture",
        mapping="plug-in-gait",
        left_handed="false",
    )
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


def test_a_real_gears_capture_shows_what_was_dropped_and_filled(logged_in, service, shots):
    """The GEARS export of tests/data, uploaded with the mapping left to the file: its page
    lists the computed and jumping points dropped, the shoulder frames filled from the torso
    and the club found by its motion."""
    page = logged_in
    gears = Path(__file__).parent.parent / "data" / "gears_tour_average_iron.c3d"
    swing_id = _upload(page, service, gears, "GEARS iron")
    try:
        section = page.locator("#capture")
        assert "mapping gears" in section.inner_text()
        made = page.locator("#capture-import").inner_text()
        assert "Dropped Marker_0:0:0" in made and "Dropped Uname*36" in made
        assert "Filled RShoulderTop, 562 frames" in made and "frames 1–562" in made
        assert "Club found by its motion" in made and "Marker_3:3:1" in made
        shot = shots / "capture-gears-1440.png"
        section.screenshot(path=str(shot))
        assert shot.stat().st_size < 400_000
    finally:
        with service.api() as api:
            api.delete(f"/swings/{swing_id}").raise_for_status()


def test_a_real_capture_fitted_shows_the_speed_it_measured(logged_in, service, shots):
    """The GEARS iron export fitted by the worker (fit_capture): the swing page sets the fit's
    impact speed beside the one the capture measured, with the difference, and the fit's
    warning (the model leaves more than the points' noise)."""
    from tests.utils.browser import run_job

    page = logged_in
    gears = Path(__file__).parent.parent / "data" / "gears_tour_average_iron.c3d"
    swing_id = _upload(page, service, gears, "GEARS iron, fitted")
    try:
        with service.api() as api:
            fit = run_job(api, swing_id, {"kind": "fit"}, timeout=600)
        measured = fit["measured"]
        assert measured["measured_speed"] > 35.0
        page.goto(f"{service.base}/dashboard/swings/{swing_id}")
        assert page.locator("#impact-speed").inner_text() == f"{fit['impact_speed']:.2f} m/s"
        shown = page.locator("#measured-speed").inner_text()
        assert shown == f"{measured['measured_speed']:.2f} m/s"
        difference = page.locator("#measured-difference").inner_text()
        assert f"{measured['speed_difference_percent']:+.1f} %" in difference
        assert "ms from the capture's" in difference
        assert page.locator("#fit-warning").is_visible()
        # The top of the page, 1440 × 900: the figures, the warning, the positions chart.
        shot = shots / "swing-gears-1440.png"
        page.screenshot(path=str(shot))
        assert shot.stat().st_size < 400_000
    finally:
        with service.api() as api:
            api.delete(f"/swings/{swing_id}").raise_for_status()


def test_a_stated_speed_entered_with_a_capture_is_shown_beside_the_fit(logged_in, service, shots):
    """Rob Neal's hands-and-club swing uploaded with the club-head speed its sheet states at
    its impact sample, typed into the form as a coach types a launch monitor's: after the
    worker's fit the swing page sets the stated speed beside the fit's head speed at that
    instant, with the difference (the API's own figures, to the page's rounding)."""
    import json

    from tests.utils.browser import run_job

    data = Path(__file__).parent.parent / "data"
    meta = json.loads((data / "neal_TW_wiffle.json").read_text())
    page = logged_in
    stated = {
        "stated_speed": f"{meta['club_head_speed_mps']:.2f}",
        "stated_s": f"{meta['events_s']['I']:.6f}",
    }
    swing_id = _upload(page, service, data / "neal_TW_wiffle.trc", "Neal, driver", stated)
    try:
        with service.api() as api:
            fit = run_job(api, swing_id, {"kind": "fit"}, timeout=600)
        measured = fit["measured"]
        assert measured["stated_speed"] == round(meta["club_head_speed_mps"], 2)
        page.goto(f"{service.base}/dashboard/swings/{swing_id}")
        assert page.locator("#stated-speed").inner_text() == "51.19 m/s"
        said = page.locator("#stated-difference").inner_text()
        assert f"{measured['fitted_at_stated']:.2f} m/s" in said
        assert f"{measured['stated_difference_percent']:+.1f} %" in said
        assert page.locator("#measured-speed").is_visible()
        shot = shots / "swing-neal-1440.png"
        page.screenshot(path=str(shot))
        assert shot.stat().st_size < 400_000
    finally:
        with service.api() as api:
            api.delete(f"/swings/{swing_id}").raise_for_status()
