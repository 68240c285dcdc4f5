"""The viser viewer in headless Chromium: connects, draws the chain, scrubs, plays, keeps out strangers."""

from __future__ import annotations

import time

import numpy as np
import imageio.v3 as iio

from app.viewer_scene import SEGMENTS
from app.viewer_view import PALETTES
from tests.browser.conftest import colour_pixels, wait_for

RENDER = (540, 720)


def open_view(page, viewer, swing_id: int = 7):
    before = {v.client.client_id for v in viewer.views()}
    page.goto(viewer.url_for(swing_id))
    view = wait_for(lambda: next((v for v in viewer.views() if v.client.client_id not in before), None),
                    what="the viewer to build this tab's scene")
    assert view.client.client_id in viewer.server.get_clients()  # its JavaScript ran and reported
    return view


def test_viewer_connects_and_draws_the_chain(page, viewer, artifacts):
    view = open_view(page, viewer)
    view.time.value = 0.12  # mid-downswing: every segment is clear of the others
    time.sleep(1.0)
    both = view.client.get_render(*RENDER, transport_format="png")
    assert both.shape[:2] == RENDER and both[..., :3].std() > 5, "the render is blank"
    page.screenshot(path=str(artifacts / "viewer-overlay.png"))
    iio.imwrite(artifacts / "viewer-render-overlay.png", both)
    near_arms = colour_pixels(both, PALETTES["near-optimal"][1])
    assert near_arms > 30, "near-optimal arms not drawn"

    # The near-optimal swing overlays the fitted one (same shoulders early on): hide it to see
    # every fitted segment, and its own colours leave the frame.
    view.toggles[1].value = False
    time.sleep(0.8)
    fitted = view.client.get_render(*RENDER, transport_format="png")
    counts = {name: colour_pixels(fitted, rgb) for name, rgb in zip(SEGMENTS, PALETTES["fitted"])}
    for name, n in counts.items():
        assert n > 30, f"fitted {name} not visible: {counts}"
    red = (fitted[..., 0] > 140) & (fitted[..., 1] < 90) & (fitted[..., 2] < 90)  # the shaded head sphere
    assert red.sum() > 10, "club head not visible"
    assert colour_pixels(fitted, PALETTES["near-optimal"][1]) < 0.2 * near_arms
    view.toggles[1].value = True


def test_scrubbing_in_the_page_moves_the_club(page, viewer, artifacts):
    view = open_view(page, viewer)
    time.sleep(0.8)
    head0 = view.head_position()
    before = view.client.get_render(*RENDER, transport_format="png")
    # Type a time into the slider's number box, as a coach would.
    box = page.locator("input.mantine-NumberInput-input").first  # the time slider's number box
    box.fill("0.22")
    box.press("Enter")
    wait_for(lambda: abs(view.time.value - 0.22) < 1e-6, what="the slider value to reach Python")
    time.sleep(0.8)
    head1 = view.head_position()
    assert np.linalg.norm(head1 - head0) > 0.5, "the club head did not move"
    motion = view.scene.motions[0]
    np.testing.assert_allclose(head1, motion.points[motion.index_at(0.22), 4], atol=1e-6)
    after = view.client.get_render(*RENDER, transport_format="png")
    assert np.abs(after.astype(int) - before.astype(int)).sum() > 1000
    page.screenshot(path=str(artifacts / "viewer-scrubbed.png"))


def test_play_animates_and_side_by_side(page, viewer, artifacts):
    view = open_view(page, viewer)
    view.speed.value = "0.25x"
    page.get_by_role("button", name="Play").click()
    wait_for(lambda: view.playing, what="Play to reach Python")
    t0 = view.time.value
    a = view.client.get_render(*RENDER, transport_format="png")
    time.sleep(0.4)
    b = view.client.get_render(*RENDER, transport_format="png")
    assert view.time.value != t0
    assert np.abs(a.astype(int) - b.astype(int)).sum() > 1000, "two frames of a playing swing are identical"
    page.get_by_role("button", name="Pause").click()
    wait_for(lambda: not view.playing, what="Pause to reach Python")
    paused = view.time.value
    time.sleep(0.3)
    assert view.time.value == paused

    view.layout.value = "side by side"
    time.sleep(0.8)
    assert view.nodes[1].frame.position[0] > 1.0
    page.screenshot(path=str(artifacts / "viewer-side-by-side.png"))


def test_a_link_without_a_valid_token_shows_nothing(page, viewer):
    n = len(viewer.views())
    port = viewer.port
    page.goto(f"http://127.0.0.1:{port}/?websocket=ws://127.0.0.1:{port}/swing/not-a-token")
    page.get_by_text("This viewer link is not valid").wait_for(timeout=20_000)
    assert len(viewer.views()) == n
    # The bare page (no token at all) is refused the same way.
    page.goto(f"http://127.0.0.1:{port}/")
    page.get_by_text("This viewer link is not valid").wait_for(timeout=20_000)
    assert len(viewer.views()) == n
