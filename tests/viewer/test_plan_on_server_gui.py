"""ARBench's "Plan on server" in FreeCAD's real GUI (Xvfb) against live `arbench serve`s on 127.0.0.1."""
from __future__ import annotations

from pathlib import Path

import httpx
import pytest

from tests.viewer.live_serve import arbench_serve
from tests.workbench_gui.runner import build_compressor, run_gui_macro

pytestmark = pytest.mark.freecad
MACRO = Path(__file__).with_name("plan_on_server_session.FCMacro")


@pytest.fixture(scope="module")
def session(freecad, freecadcmd, xvfb_run, repo_root, tmp_path_factory, freecad_gui):
    work = tmp_path_factory.mktemp("plan_on_server")
    model = build_compressor(freecadcmd, work, repo_root)
    import os

    # a second planner whose part-size limit (ARBENCH_MAX_PART_EXTENT) the compressor's parts exceed
    with arbench_serve(work / "planner") as url, \
            arbench_serve(work / "strict", ARBENCH_MAX_PART_EXTENT="0.05") as strict_url:
        os.environ["ARBENCH_PLANNER_URL"], os.environ["ARBENCH_PLANNER_URL_STRICT"] = url, strict_url
        try:
            report = run_gui_macro(xvfb_run, work, macro=MACRO, model=model, freecad_exe=freecad_gui)
        finally:
            os.environ.pop("ARBENCH_PLANNER_URL"), os.environ.pop("ARBENCH_PLANNER_URL_STRICT")
        report["urls"] = (url, strict_url)
        yield report  # the planners keep serving while the tests read the report


def test_the_session_ran(session):
    assert session["errors"] == {}, "\n".join(session["errors"].values())


def test_the_panel_shows_precedence_sequence_skills_why_and_fuzzy_parameters(session):
    planned = session["steps"]["planned"]
    assert planned["dialog_open"]
    text = planned["view_text"]
    assert "Precedence graph" in text and "Sequence" in text
    for task in ("insert_littlerotor", "insert_bigrotor", "place_lid"):
        assert task in text
    assert text.index("insert_littlerotor") < text.rindex("place_lid")
    assert "before place_lid" in text  # the lid goes on after the rotors
    assert "grasp_and_insert" in text and " N" in text and "N m" in text
    assert planned["problems_visible"] is False


def test_execute_starts_an_execution_and_opens_its_viewer(session):
    planned = session["steps"]["planned"]
    assert planned["execute_enabled"]
    assert len(planned["opened"]) == 1 and planned["opened"][0].startswith("http://127.0.0.1:")
    assert "execution" in planned["after_execute_status"]
    # the URL the panel opened is the one the API gives for that execution
    eid = planned["after_execute_status"].split()[1]
    doc = httpx.get(f"{session['urls'][0]}/v1/executions/{eid}", timeout=30).json()
    assert planned["opened"] == [doc["viewer_url"]] and doc["viewer_url"].endswith(f"/viewer/executions/{eid}")


def test_a_problem_is_listed_and_the_part_it_names_is_selected(session):
    refused = session["steps"]["refused"]
    assert refused["problems_visible"] is True
    assert any("millimetres" in line or "m across" in line for line in refused["problems"]), refused["problems"]
    assert refused["selection"], "the named part was not selected"
    named = [line for line in refused["problems"] if "[part " in line]
    assert named and all(any(f"part {label}" in line or label in line for line in named)
                         for label in refused["selection"])
