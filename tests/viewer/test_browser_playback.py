"""A finished run played back in headless Chromium: scrubbing moves the robot, every client follows."""
from __future__ import annotations

import numpy as np
import pytest

from skills.viewer import RunHandle, Viewer
from tests.viewer.browser import (active_state, browser, canvas_pixels, open_viewer, orange_fraction, save_page,
                                  scrub_to, sim_time, wait_for, SCREENSHOT_DIR)

pytestmark = pytest.mark.browser


@pytest.fixture
def finished_run_viewer(cell, plan, records):
    viewer = Viewer()
    viewer.add_run(RunHandle("run-1", "run 1 (recorded)", cell.world, plan, lambda: iter(records)))
    try:
        yield viewer
    finally:
        viewer.close()


def test_playback_moves_the_robot_when_the_scrubber_moves(chromium, finished_run_viewer):
    viewer = finished_run_viewer
    with browser(chromium) as b:
        external: list[str] = []
        page = open_viewer(b, viewer.url, external)
        wait_for(lambda: "status succeeded" in page.inner_text("body"), what="the recorded run to load")
        wait_for(lambda: viewer.timeline is not None, what="playback")
        end_pixels = canvas_pixels(page)
        # a rendered scene, not a blank canvas: varied pixels, and the robot's orange links among them
        assert end_pixels.std() > 20 and orange_fraction(end_pixels) > 0.002
        q_end = viewer.state.q if viewer.state else None

        scrub_to(page, 0.2)
        wait_for(lambda: (sim_time(page) or 99) < 0.5 * viewer.timeline.end, what="the page to show the scrubbed time")
        t_scrubbed = sim_time(page)
        early = viewer.timeline.at(t_scrubbed)
        assert early.state == "grasp" or early.state == "pregrasp", early.state
        wait_for(lambda: active_state(page) == early.state, what="the active state of the scrubbed time")
        early_pixels = canvas_pixels(page)
        # the robot moved: the joints differ, and so does the picture
        assert not np.allclose(early.q, viewer.timeline.at(viewer.timeline.end).q, atol=1e-3)
        assert np.abs(early_pixels - end_pixels).mean() > 0.5

        # a second client joins and sees the same moment
        other = open_viewer(b, viewer.url)
        wait_for(lambda: sim_time(other) == t_scrubbed, what="the second client to show the scrubbed time")
        assert active_state(other) == active_state(page)
        save_page(page, "playback.png")
        assert external == [], f"the viewer reached outside: {external[:3]}"
    assert q_end is not None and (SCREENSHOT_DIR / "playback.png").exists()
