"""The viewer in headless Chromium on a real execution of the compressor, served beside the API.

One execution runs through the service (POST /v1/plans/{id}/executions) while the browser watches it live
through its viewer_url; the tests below run in order on it: picture, the first insertion, state changes,
pause and resume from the page's buttons, a second client, and finally playback of the finished run."""
from __future__ import annotations

import time

import httpx
import numpy as np
import pytest

from assembly_service.app.local_server import local_service
from assembly_service.cli.plan import zip_package
from assembly_service.settings import Settings
from tests.viewer.browser import (active_state, browser, canvas_pixels, open_viewer, orange_fraction, save_page,
                                  scrub_to, sim_time, wait_for)

pytestmark = pytest.mark.browser
STILL_S = 2.0   # wall time over which a paused robot must not move


@pytest.fixture(scope="module")
def live(chromium, repo_root, tmp_path_factory):
    data = tmp_path_factory.mktemp("live-viewer")
    settings = Settings.from_env({}, data_dir=data, viewer_port=0)
    with local_service(settings, viewer=True) as (url, app), browser(chromium) as b:
        api = httpx.Client(base_url=url, timeout=120)
        assembly = api.post("/v1/assemblies", content=zip_package(repo_root / "cad_samples" / "compressor" / "package"),
                            headers={"content-type": "application/zip"}).json()
        plan = api.post(assembly["links"]["plans"], json={}).json()
        execution = api.post(f"/v1/plans/{plan['id']}/executions", json={"seed": 0, "speed": 1}).json()
        external: list[str] = []
        page = open_viewer(b, execution["viewer_url"], external)
        yield {"url": url, "app": app, "api": api, "execution": execution, "page": page, "browser": b,
               "hub": app.state.viewer, "external": external}
        api.close()


def test_the_execution_resource_gives_the_viewer_url_that_opens_it(live):
    api, eid = live["api"], live["execution"]["id"]
    doc = api.get(f"/v1/executions/{eid}").json()
    assert doc["viewer_url"].endswith(f"/viewer/executions/{eid}")
    redirect = api.get(doc["viewer_url"], follow_redirects=False)
    assert redirect.status_code == 303 and redirect.headers["location"] == live["hub"].url
    assert live["hub"].viewer.selected.id == eid
    assert live["page"].url == live["hub"].url


def test_the_canvas_shows_the_cell(live):
    page = live["page"]
    wait_for(lambda: live["hub"].viewer.state.q is not None, what="the first sample")
    pixels = canvas_pixels(page)
    assert pixels.std() > 20, "a blank canvas"
    assert orange_fraction(pixels) > 0.002, "no robot links in the picture"


def test_a_live_insertion_screenshot(live):
    page, hub, api, eid = live["page"], live["hub"], live["api"], live["execution"]["id"]
    # paused through the API the moment the viewer's own state enters the insertion (polling the page is
    # seconds slow under software WebGL), then the page must catch up to that moment
    wait_for(lambda: hub.viewer.state.state == "insert" and hub.viewer.state.setpoint is not None, timeout=180,
             what="an insertion under force control")
    entered = hub.viewer.state.t
    wait_for(lambda: hub.viewer.state.t >= entered + 2.0 or hub.viewer.state.state != "insert", timeout=60,
             what="two seconds into the insertion")
    assert api.post(f"/v1/executions/{eid}/pause").status_code == 200
    wait_for(lambda: "status paused" in page.inner_text("body") and active_state(page) == "insert",
             what="the page to show the paused insertion")
    assert abs(hub.viewer.state.setpoint[2]) > 10, "no insertion force along the task z"  # the fuzzy ~31 N
    time.sleep(1.0)
    save_page(page, "live_insertion.png")
    assert api.post(f"/v1/executions/{eid}/resume").status_code == 200
    wait_for(lambda: "status running" in page.inner_text("body"), what="running again")


def test_the_active_state_label_follows_the_run(live):
    page = live["page"]
    seen = []
    deadline = time.monotonic() + 120
    while len(set(seen)) < 3 and time.monotonic() < deadline:
        state = active_state(page)
        if state and state != "-" and (not seen or seen[-1] != state):
            seen.append(state)
        time.sleep(0.3)
    assert len(set(seen)) >= 3, seen
    machine = live["hub"].viewer.state.plan.task("insert_littlerotor").states
    assert all(s in machine for s in seen if live["hub"].viewer.state.task == "insert_littlerotor"), (seen, machine)


def test_pause_stops_the_robot_and_resume_restarts_it(live):
    page, hub = live["page"], live["hub"]
    page.get_by_role("button", name="pause", exact=True).click()
    wait_for(lambda: "status paused" in page.inner_text("body"), what="the page to say paused")
    q0, t0 = list(hub.viewer.state.q), sim_time(page)
    time.sleep(STILL_S)
    assert hub.viewer.state.q == q0 and sim_time(page) == t0, "the robot moved while paused"

    # a second client, joining now, sees the same paused moment
    other = open_viewer(live["browser"], hub.url)
    wait_for(lambda: sim_time(other) == t0, what="the second client to show the same time")
    assert active_state(other) == active_state(page)
    assert "status paused" in other.inner_text("body")

    page.get_by_role("button", name="resume", exact=True).click()
    wait_for(lambda: (sim_time(page) or 0) > t0, what="the run to go on after resume")
    wait_for(lambda: not np.allclose(hub.viewer.state.q, q0), what="the joints to move after resume")
    # both clients follow the same run
    wait_for(lambda: (sim_time(other) or 0) > t0, what="the second client to follow")
    other.close()


def test_the_finished_run_plays_back_from_its_records(live):
    page, hub, api, eid = live["page"], live["hub"], live["api"], live["execution"]["id"]
    hub.viewer.speed(0.0)  # the rest as fast as possible
    wait_for(lambda: api.get(f"/v1/executions/{eid}").json()["status"] not in ("queued", "running", "paused"),
             timeout=400, what="the execution to finish")
    wait_for(lambda: hub.viewer.timeline is not None, what="playback")
    end_q = list(hub.viewer.state.q)
    end_pixels = canvas_pixels(page)
    scrub_to(page, 0.28)  # about the first rotor's insertion
    wait_for(lambda: (sim_time(page) or 1e9) < 0.5 * hub.viewer.timeline.end, what="the scrubbed time")
    wait_for(lambda: not np.allclose(hub.viewer.timeline.at(sim_time(page)).q, end_q, atol=1e-3),
             what="an earlier pose")
    assert np.abs(canvas_pixels(page) - end_pixels).mean() > 0.5, "the picture did not change"
    save_page(page, "playback.png")
    assert live["external"] == [], f"the viewer reached outside: {live['external'][:3]}"
