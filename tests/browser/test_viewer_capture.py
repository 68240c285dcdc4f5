"""The viewer plays the whole capture behind a C3D swing, from address to finish, in headless
Chromium: G. M. Hunt's fitted swing as a 240 Hz lab records it (sim.capture.synthetic),
imported by sim.capture and drawn as the service's loader draws it (app.viewer.load)."""

from __future__ import annotations

import numpy as np
import pytest

from app.viewer.view import PALETTES
from tests.browser.test_viewer import open_view, render_until
from tests.utils.browser import colour_pixels
from tests.utils.wait import wait_for

SWING = 8


@pytest.fixture(scope="module")
def captured(viewer):
    """The capture's scene under swing 8 of coach 1, and the capture's truth."""
    from app.viewer.scene import build_scene, motion_from_capture
    from sim.capture import import_capture
    from sim.capture.synthetic import synthetic_capture
    from sim.presets import preset

    model, params = preset("gmh")
    markers, truth = synthetic_capture(model, params, rate=240.0, drop_fraction=0.02, seed=1)
    capture = import_capture(markers.to_c3d())
    rec = capture.recording
    motion = motion_from_capture(
        "captured", capture.t - capture.segmentation.t_top, capture.in_plane(), rec.phi
    )
    samples = {"t": rec.t, "wrist": rec.wrist, "club": rec.club}
    viewer.scenes[1, SWING] = build_scene("a lab capture", rec.phi, samples, None, None, motion)
    return capture, truth


def test_the_whole_capture_plays_from_address_to_finish(page, viewer, captured, artifacts):
    capture, truth = captured
    view = open_view(page, viewer, swing_id=SWING)
    motion = view.scene.motions[0]
    assert [m.label for m in view.scene.motions] == ["captured"]
    # The slider runs from the first frame (before the top) to the last.
    assert view.time.min == pytest.approx(round(-capture.segmentation.t_top, 3))
    assert view.time.max == pytest.approx(round(float(motion.t[-1]), 3))
    drawn = render_until(
        view,
        lambda img: colour_pixels(img, PALETTES["captured"][1]) > 30,
        "the captured arms to be drawn",
    )

    def head_away_from(point, distance: float, what: str) -> np.ndarray:
        return wait_for(
            lambda: (
                (h := view.head_position()) is not None
                and np.linalg.norm(h - point) > distance
                and [h]
            ),
            what=what,
        )[0]

    top = view.head_position()  # the view opens at t = 0, the top
    view.time.value = view.time.min
    address = head_away_from(top, 1.0, "the club head to go back to address")
    t_impact = truth.t_impact - capture.segmentation.t_top
    view.time.value = t_impact
    at_impact = head_away_from(address, 1e-3, "the club head to reach impact")
    np.testing.assert_allclose(at_impact, motion.points[motion.index_at(t_impact), 4], atol=1e-6)
    # At address the club rests at the ball; the frame shown at impact is the last before it,
    # at most one frame (4.2 ms at 240 Hz, about 0.23 m at 53 m/s) short of the ball.
    assert np.linalg.norm(at_impact - address) < 0.25
    render_until(
        view,
        lambda img: np.abs(img.astype(int) - drawn.astype(int)).sum() > 1000,
        "the frame to show the club at impact",
    )
    page.screenshot(path=str(artifacts / "viewer-capture.png"))
