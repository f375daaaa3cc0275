"""The ARBench workbench in FreeCAD's real GUI, under Xvfb, installed by `arbench install-workbench`.

One FreeCAD session (gui_session.FCMacro) drives the workbench like a user and reports what it saw;
each test checks one part of that report.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.workbench_gui.runner import build_compressor, run_gui_macro

pytestmark = pytest.mark.freecad

SELECTION_COMMANDS = ["ARBench_PartFrame", "ARBench_FeatureFrame", "ARBench_GraspFrame", "ARBench_EditFrame",
                      "ARBench_InsertTask", "ARBench_PlaceTask", "ARBench_ScrewTask", "ARBench_TaskOrder",
                      "ARBench_Symmetry", "ARBench_Rebind"]
DOCUMENT_COMMANDS = ["ARBench_SuggestTasks", "ARBench_Validate", "ARBench_Export", "ARBench_PlanOnServer"]
ALL_COMMANDS = SELECTION_COMMANDS + DOCUMENT_COMMANDS
TASKS = ["ARBench_InsertTask", "ARBench_PlaceTask", "ARBench_ScrewTask"]


@pytest.fixture(scope="module")
def gui(freecad, xvfb_run, tmp_path_factory, freecad_gui) -> dict:
    work = tmp_path_factory.mktemp("gui")
    return run_gui_macro(xvfb_run, work, copy=True, screenshot=work / "shot.png", freecad_exe=freecad_gui)


@pytest.fixture(scope="module")
def showcase(freecad, freecadcmd, xvfb_run, repo_root, tmp_path_factory, freecad_gui) -> dict:
    """The compressor sample, annotated headless by its build script, opened in the GUI."""
    work = tmp_path_factory.mktemp("showcase")
    model = build_compressor(freecadcmd, work, repo_root)
    return run_gui_macro(xvfb_run, work, screenshot=work / "workbench.png", model=model, freecad_exe=freecad_gui)


def steps(gui: dict, name: str):
    assert name not in gui["errors"], gui["errors"][name]
    assert name in gui["steps"], "step {} did not run; errors: {}".format(name, gui["errors"])
    return gui["steps"][name]


def expect(states: dict, active: list[str]) -> None:
    """Exactly the commands in `active` are active."""
    assert sorted(n for n, on in states.items() if on) == sorted(active), states


def test_session_ran_without_errors(gui):
    assert gui["errors"] == {}, "\n".join("{}:\n{}".format(k, v) for k, v in gui["errors"].items())


def test_no_python_errors_in_freecads_output(gui):
    # view provider and command faults are only printed by FreeCAD, never raised into the macro
    assert "Traceback" not in gui["freecad_output"], gui["freecad_output"]


def test_workbench_is_loaded_from_the_installed_mod_folder(gui):
    wb = steps(gui, "workbench")
    installed = Path(gui["installed_at"])
    assert installed.name == "ARBench" and installed.parent.name == "Mod"
    assert Path(wb["user_app_data"], "Mod", "ARBench") == installed
    assert [Path(p) for p in wb["package_path"]] == [installed]  # the copy, not the checkout
    assert "ARBenchWorkbench" in wb["workbenches"]
    assert wb["active"] == "ARBenchWorkbench"


def test_every_command_is_registered_in_toolbar_and_menu_with_icon_and_tooltip(gui):
    wb = steps(gui, "workbench")
    assert sorted(wb["commands"]) == sorted(ALL_COMMANDS)
    assert "ARBench" in wb["menus"]
    in_toolbars = sum(len(actions) for actions in wb["toolbars"].values())
    assert in_toolbars == len(ALL_COMMANDS), wb["toolbars"]
    for name, res in wb["resources"].items():
        assert res["pixmap"] and Path(res["pixmap"]).is_file(), (name, res)
        assert res["pixmap"].endswith(".svg") and Path(res["pixmap"]).read_text().lstrip().startswith("<svg")
        assert res["toolTip"] and res["menuText"], (name, res)


def test_nothing_is_active_without_a_document(gui):
    expect(steps(gui, "no_document"), [])


def test_only_document_commands_are_active_without_a_selection(gui):
    expect(steps(gui, "document_without_selection"), DOCUMENT_COMMANDS)


def test_selection_commands_are_active_exactly_when_the_selection_fits(gui):
    sel = steps(gui, "selections")
    one_part = ["ARBench_PartFrame", "ARBench_Symmetry"]
    element = one_part + ["ARBench_FeatureFrame", "ARBench_GraspFrame"]
    expect(sel["one_face"], element + DOCUMENT_COMMANDS)
    expect(sel["one_edge"], element + DOCUMENT_COMMANDS)
    expect(sel["whole_part"], one_part + DOCUMENT_COMMANDS)
    expect(sel["two_faces_two_parts"], TASKS + DOCUMENT_COMMANDS)
    expect(sel["two_faces_one_part"], one_part + DOCUMENT_COMMANDS)
    expect(sel["face_and_edge"], DOCUMENT_COMMANDS)


def test_feature_frame_on_a_selected_face_through_the_gui(gui):
    ff = steps(gui, "feature_frame_through_gui")
    assert len(ff["created"]) == 1
    frame = ff["frame"]
    assert frame["kind"] == "feature_frame"
    assert frame["is_frame_vp"] and frame["view_provider"] == "ViewProviderFrame"
    assert frame["icon"].endswith("FeatureFrame.svg")
    assert frame["base"] == pytest.approx([30.0, 30.0, 45.0], abs=1e-6)  # centre of the peg's top face
    assert frame["z"] == pytest.approx([0.0, 0.0, 1.0], abs=1e-9)  # outward normal
    assert frame["drawn_translation"] == pytest.approx(frame["base"], abs=1e-4)
    assert frame["line_sets"] == 3 and frame["cones"] == 3  # x, y, z with arrow heads
    assert frame["in_scene"] == 3 and frame["visible"]  # and they are in the 3D view's scene graph


def test_annotation_commands_wait_while_the_offset_panel_is_open(gui):
    ff = steps(gui, "feature_frame_through_gui")
    # a face is selected, but the panel is open: only the commands that change nothing stay active
    expect(ff["states_while_panel_open"], ["ARBench_Validate", "ARBench_Export"])


def test_frame_offset_panel_edits_the_offset(gui):
    ff = steps(gui, "feature_frame_through_gui")
    assert ff["dialog_open"] and ff["panel_found"] and ff["panel_fields"] == 7
    assert ff["ok_button_found"] and not ff["dialog_open_after_ok"]
    assert ff["undo_names"] == ["Frame offset", "Feature frame"]  # each its own undo step
    plain = steps(gui, "feature_frame_ok_without_change_is_one_undo_step")
    assert plain["ok_button_found"] and plain["undo_names"] == ["Feature frame", "Frame offset"]  # no extra step
    rb = steps(gui, "rebind_frame_through_gui")
    assert rb["active"] and rb["primitive"] == "plane" and rb["undo_names"] == ["Rebind frame"]
    assert ff["offset"]["base"] == pytest.approx([0.0, 0.0, 5.0], abs=1e-6)
    assert ff["offset"]["ypr"] == pytest.approx([90.0, 0.0, 0.0], abs=1e-6)
    after = ff["after_offset"]
    assert after["base"] == pytest.approx([30.0, 30.0, 50.0], abs=1e-6)  # 5 mm along the frame's z
    assert after["drawn_translation"] == pytest.approx([30.0, 30.0, 50.0], abs=1e-4)
    assert after["drawn_scale"] == pytest.approx([33.0, 33.0, 33.0])
    expect(ff["states_with_frame_selected"], ["ARBench_EditFrame"] + DOCUMENT_COMMANDS)


def test_insert_task_through_the_gui_draws_task_and_frames(gui):
    it = steps(gui, "insert_task_through_gui")
    assert len(it["tasks"]) == 1, it
    task = it["tasks"][0]
    assert task["is_task_vp"] and task["icon"].endswith("InsertTask.svg")
    assert task["moving_frame"] and task["fixed_frame"] and task["task_frame"]
    assert set(task["frame_view_providers"].values()) == {"ViewProviderFrame"}
    assert task["clearance"] == pytest.approx(0.05, abs=1e-9)  # the small peg's bore
    # the arrow points the way the peg goes in, ending where its moving frame sits, drawn over the parts
    start, end = np.array(task["drawn_from"]), np.array(task["drawn_to"])
    assert end == pytest.approx(task["moving_frame_base"], abs=1e-6)
    along = (end - start) / np.linalg.norm(end - start)
    assert along == pytest.approx(task["assembly_direction"], abs=1e-9)
    assert task["on_top"] >= 1


def test_part_and_grasp_frames_through_the_gui(gui):
    part = steps(gui, "part_frame_through_gui")
    assert [(m["kind"], m["view_provider"]) for m in part["made"]] == [("part_frame", "ViewProviderFrame")]
    assert part["made"][0]["icon"].endswith("PartFrame.svg") and part["part"] == "Plate"
    expect(part["states_with_part_frame_selected"], DOCUMENT_COMMANDS)  # a part frame has no offset to edit
    grasp = steps(gui, "grasp_frame_through_gui")
    assert [(m["kind"], m["view_provider"]) for m in grasp["made"]] == [("grasp_frame", "ViewProviderFrame")]
    assert grasp["made"][0]["icon"].endswith("GraspFrame.svg")
    assert grasp["drawn"]["line_sets"] == 4 and grasp["drawn"]["cones"] == 4  # the triad and the approach


def test_symmetry_through_its_dialog(gui):
    sym = steps(gui, "symmetry_through_gui")
    assert sym["dialog"] == "ARBench_SymmetryDialog"
    assert sym["symmetry"] == {"kind": "n_fold", "order": 4, "part": "Peg", "frame": "Peg_Face2"}
    assert sym["frame_choices"][0] == "(the part frame)" and "Peg_Face2" in sym["frame_choices"]
    assert [m["view_provider"] for m in sym["made"]] == ["ViewProviderSymmetry"]


def test_export_through_the_file_dialog_writes_the_zip(gui):
    exp = steps(gui, "export_through_gui")
    assert exp["kind_dialog"] == "ARBench_ExportKindDialog" and exp["file_dialog"] == "QFileDialog"
    assert "error" not in exp, exp["error"]
    assert exp["zip_exists"]
    assert "assembly.json" in exp["members"] and any(m.startswith("meshes/") for m in exp["members"])
    assert {"Plate", "Peg", "SmallPeg"} <= set(exp["parts"])
    assert len(exp["tasks"]) >= 2


def test_export_into_a_folder_through_the_gui(gui):
    exp = steps(gui, "export_to_folder_through_gui")
    assert "assembly.json" in exp["files"]
    assert any(f.startswith("meshes/") and f.endswith(".stl") for f in exp["files"]), exp["files"]


def test_a_refused_task_is_shown_to_the_user(gui):
    refused = steps(gui, "refused_task_is_shown")
    box = refused["message_box"]
    assert box, "no message box appeared"
    assert "coaxial" in box["text"].lower(), box
    assert "Insert task" in box["title"]
    assert refused["created"] == []  # the transaction was aborted


def test_screw_task_asks_for_the_pitch(gui):
    screw = steps(gui, "screw_task_asks_pitch")
    assert screw["dialog"] == "ARBench_PitchDialog"
    # Either the core made the task with the pitch typed in, or it said why not, to the user.
    if screw["created_tasks"]:
        assert screw["pitches"] == [pytest.approx(1.5)]
    else:
        assert screw.get("error"), screw


def test_validate_lists_every_problem(gui):
    val = steps(gui, "validate_lists_problems")
    assert val["dialog"] == "ARBench_ProblemsDialog"
    assert len(val["rows"]) == len(val["core_problems"])
    for row, problem in zip(val["rows"], val["core_problems"]):
        assert row[2] in problem
    assert any(row[0] == "error" and row[1] == val["stale_frame"] for row in val["rows"]), val["rows"]


def test_suggest_tasks_lists_coaxial_pairs_and_creates_the_ticked_ones(gui):
    sug = steps(gui, "suggest_tasks_offers_pairs")
    assert sug["dialog"] == "ARBench_SuggestionsDialog"
    assert len(sug["items"]) == 2, sug["items"]  # the stray peg is coaxial with nothing
    big = [i for i in sug["items"] if "'Peg'" in i]
    small = [i for i in sug["items"] if "'SmallPeg'" in i]
    assert len(big) == 1 and "0.100 mm" in big[0]
    assert len(small) == 1 and "0.050 mm" in small[0]
    assert sug["created_tasks"] == [["insert_Peg", "insert", "Peg", "Plate"]]  # only the ticked one


def test_a_frame_that_loses_its_face_is_drawn_stale(gui):
    stale = steps(gui, "stale_frame_is_drawn_differently")
    fresh, lost = stale["fresh"], stale["stale"]
    assert not fresh["stale"] and lost["stale"]
    assert lost["pattern"] != fresh["pattern"]
    assert lost["label"] == fresh["label"] + " (stale)"
    assert lost["base"] == pytest.approx([85.0, 45.0, 50.0], abs=1e-6)  # keeps its last placement
    assert stale["hidden_label"] == "" and stale["shown_again"] == lost["label"]  # the ShowLabel view property


def test_a_frame_label_shows_while_the_frame_or_its_part_is_highlighted(gui):
    shown = steps(gui, "stale_frame_is_drawn_differently")["labels_on"]
    name = steps(gui, "stale_frame_is_drawn_differently")["stale"]["label"]
    assert shown["frame_selected"] == name and shown["part_selected"] == name, shown
    assert shown.get("part_preselected", name) == name, shown  # hover (where FreeCAD can preselect from Python)
    assert shown["other_part_selected"] == "" and shown["nothing_highlighted"] == "", shown


def test_view_providers_come_back_when_the_document_is_reopened(gui):
    reopened = steps(gui, "save_and_reopen")
    assert reopened, "no ARBench objects after reopening"
    assert set(reopened.values()) <= {"ViewProviderFrame", "ViewProviderTask", "ViewProviderSymmetry"}
    assert "ViewProviderTask" in reopened.values()


def test_screenshot_is_a_real_image(gui):
    shot = steps(gui, "screenshot")
    assert shot["saved"]
    data = Path(shot["path"]).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert shot["size"] == [1280, 800] or shot["size"][0] >= 800
    assert shot["view_colours"] > 50  # the 3D view was rendered (a blank or flat view has a handful)


def test_a_model_annotated_headless_is_drawn_when_opened(showcase):
    assert showcase["errors"] == {}, showcase["errors"]
    opened = steps(showcase, "open_model")
    assert opened["hidden"] == []  # parts and frames shown as the sample is opened
    assert opened["modified"] is False  # drawing the annotations is no change of the user's
    kinds = opened["annotations"]
    for task in ("insert_littlerotor", "insert_bigrotor", "place_lid"):
        assert kinds.get(task) == "ViewProviderTask", kinds
    assert set(kinds.values()) == {"ViewProviderFrame", "ViewProviderTask", "ViewProviderSymmetry"}, kinds
    for name, seen in opened["drawn"].items():
        if kinds[name] == "ViewProviderFrame":
            axes = 4 if seen["kind"] == "grasp_frame" else 3  # a grasp also draws its approach
            assert (seen["line_sets"], seen["mode_child"]) == (axes, 0), (name, seen)
        elif kinds[name] == "ViewProviderTask":
            assert seen["line_sets"] == 1 and seen["mode_child"] == 0, (name, seen)
    shot = steps(showcase, "showcase_screenshot")
    assert shot["saved"] and shot["view_colours"] > 50
    assert "Traceback" not in showcase["freecad_output"], showcase["freecad_output"]


def test_place_task_through_the_gui(gui):
    place = steps(gui, "place_task_through_gui")
    assert place["task_types"] == ["place"], place
    assert place["icons"][0].endswith("PlaceTask.svg")


def test_a_frame_slides_along_a_straight_edge_in_the_panel(gui):
    edge = steps(gui, "frame_along_a_straight_edge")
    assert edge["primitive"] == "line" and edge["fields"] == 8
    assert edge["at_half"] == pytest.approx([2.0, 35.0, 23.0], abs=1e-6)  # the cap's 6 mm vertical edge
    assert edge["edge_parameter"] == pytest.approx(0.25)
    assert edge["at_quarter"][:2] == pytest.approx([2.0, 35.0], abs=1e-6)
    assert edge["at_quarter"][2] in (pytest.approx(21.5, abs=1e-6), pytest.approx(24.5, abs=1e-6))


def test_task_order_through_the_gui(gui):
    order = steps(gui, "task_order_through_gui")
    expect(order["states"], ["ARBench_TaskOrder"] + DOCUMENT_COMMANDS)
    assert order["after_of_second"] == ["insert_Peg"] and order["after_of_first"] == []


def test_cancelling_the_offset_panel_restores_the_frame(gui):
    edit = steps(gui, "edit_frame_and_cancel")
    assert edit["during"] != pytest.approx(edit["before"]["base"])  # the preview moved it
    assert edit["after"]["offset"] == pytest.approx(edit["before"]["offset"], abs=1e-9)
    assert edit["after"]["base"] == pytest.approx(edit["before"]["base"], abs=1e-9)
    assert edit["after"]["axis"] == pytest.approx(edit["before"]["axis"])
    assert not edit["dialog_open"]


def test_a_command_is_one_undo_step(gui):
    undo = steps(gui, "undo_and_redo_a_command")
    assert len(undo["made"]) == 1 and undo["gone_after_undo"] and undo["back_after_redo"]
    assert undo["view_provider_after_redo"] == "ViewProviderFrame"


@pytest.fixture(scope="module")
def step_showcase(freecad, freecadcmd, xvfb_run, repo_root, tmp_path_factory, freecad_gui) -> dict:
    """The bolted plates written as AP214 STEP (B-splines, split cylinders), imported and suggested in the GUI."""
    import os
    import subprocess

    from tests.workbench import cad_models

    work = tmp_path_factory.mktemp("step_showcase")
    env = dict(os.environ, HOME=str(work / "build_home"), ARBENCH_REPO=str(repo_root), ARBENCH_STEP_SCHEME="AP214IS",
               ARBENCH_STEP_OUT=str(work))
    subprocess.run([freecadcmd, "-c", "exec(open({!r}).read())".format(cad_models.__file__)], env=env,
                   capture_output=True, text=True, timeout=300)
    model = work / "bolted_nurbs.step"
    assert model.is_file()
    return run_gui_macro(xvfb_run, work, screenshot=work / "bolted.png", model=model, freecad_exe=freecad_gui)


def test_a_step_assembly_imported_and_suggested_in_the_gui(step_showcase):
    from tests.workbench import cad_models

    assert step_showcase["errors"] == {}, step_showcase["errors"]
    opened = steps(step_showcase, "open_model")
    assert opened["parts"] == sorted(cad_models.EXPECTED_PARTS) and opened["fixed"] == "BRACKET"
    assert opened["tasks"] == sorted("insert_" + p for p in ("BOLT", "BOLT_2", "NUT", "NUT_2", "WASHER_3", "WASHER_4"))
    assert opened["drawn_tasks"] == 6
    shot = steps(step_showcase, "showcase_screenshot")
    assert shot["saved"] and shot["view_colours"] > 50
    assert "Traceback" not in step_showcase["freecad_output"], step_showcase["freecad_output"]
