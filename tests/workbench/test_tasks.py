"""Task parameters of both samples equal their design values; bad selections are refused with their reasons."""
from __future__ import annotations

import math

import pytest

from tests.workbench.conftest import add_part, load_generator, local_name, open_sample

COMPRESSOR_INSERTS = {  # task: (peg d, hole d, clearance, insertion length, peg chamfer) in mm
    "insert_littlerotor": (61.00, 61.10, 0.10, 192.0, 1.0),
    "insert_bigrotor": (75.50, 75.58, 0.08, 192.0, 1.0),
}
PEG_BOARD_INSERTS = {
    "insert_peg_6": (6.00, 6.02, 0.02, 15.0, 0.5),
    "insert_peg_10": (10.00, 10.05, 0.05, 15.0, 0.5),
    "insert_peg_16": (16.00, 16.10, 0.10, 15.0, 0.5),
    "insert_peg_20": (20.00, 20.50, 0.50, 15.0, 0.5),
}


def _recomputed(fc, task) -> dict:
    """The task's parameters computed afresh from the CAD (not the values saved in the file)."""
    from arbench_workbench.core import tasks

    mf, ff = task.MovingFrame, task.FixedFrame
    return tasks.compute(task.TaskType, mf.Part, mf.SubElement, ff.Part, ff.SubElement,
                         pitch=task.Pitch if task.Pitch > 0 else None)


@pytest.mark.parametrize("sample, expected", [("compressor", COMPRESSOR_INSERTS), ("peg_board", PEG_BOARD_INSERTS)])
def test_insert_parameters_equal_the_design_values(fc, sample, expected):
    doc = open_sample(fc, sample)
    try:
        for name, (d, D, c, length, chamfer) in expected.items():
            task = doc.getObject(name)
            values = _recomputed(fc, task)
            assert values["PegDiameter"] == pytest.approx(d, abs=1e-9)
            assert values["HoleDiameter"] == pytest.approx(D, abs=1e-9)
            assert values["Clearance"] == pytest.approx(c, abs=1e-9)
            assert values["InsertionLength"] == pytest.approx(length, abs=1e-9)
            assert values["PegChamfer"] == pytest.approx(chamfer, abs=1e-9)
            assert values["HoleChamfer"] == 0.0
            assert tuple(values["AssemblyDirection"]) == pytest.approx((0, 0, -1))
            assert task.Clearance == pytest.approx(c, abs=1e-9)  # what the file holds agrees
    finally:
        fc.App.closeDocument(doc.Name)


def test_compressor_place_lid(fc):
    doc = open_sample(fc, "compressor")
    try:
        values = _recomputed(fc, doc.getObject("place_lid"))
        seat = 300 * 200 - math.pi * (30.55 ** 2 + 37.79 ** 2)  # the housing top minus its bores
        assert values["ContactArea"] == pytest.approx(seat, rel=1e-9)
        assert tuple(values["SeatNormal"]) == pytest.approx((0, 0, 1))
        assert values["LateralClearance"] == pytest.approx(2.0, abs=1e-9)  # lid holes 22/26 over stubs 20/24
        assert tuple(values["AssemblyDirection"]) == pytest.approx((0, 0, -1))
        task = doc.getObject("place_lid")
        assert [t.Name for t in task.After] == ["insert_littlerotor", "insert_bigrotor"]
        for name in ("insert_littlerotor", "insert_bigrotor", "place_lid"):
            t = doc.getObject(name)
            assert t.TaskFrame.Name == name + "_task"
            assert t.TaskFrame.Placement.Rotation.multVec(fc.V(0, 0, 1)).z == pytest.approx(-1.0)
        assert doc.getObject("insert_littlerotor").GraspFrame.Name == "small_rotor_grasp"
        assert doc.getObject("place_lid").GraspFrame.Name == "lid_grasp"
    finally:
        fc.App.closeDocument(doc.Name)


def test_peg_board_screw(fc):
    doc = open_sample(fc, "peg_board")
    try:
        values = _recomputed(fc, doc.getObject("screw_m8_in"))
        assert values["NominalDiameter"] == pytest.approx(8.0)
        assert values["Pitch"] == pytest.approx(1.25)
        assert values["EngagementLength"] == pytest.approx(16.0)
    finally:
        fc.App.closeDocument(doc.Name)


@pytest.fixture
def board(fc, doc):
    """A plate with a r=5.05 blind hole (10 deep, from z=20), a r=5 peg in it, and a r=5.2 peg."""
    V, Part = fc.V, fc.Part
    plate = add_part(fc, doc, "plate", Part.makeBox(100, 60, 20, V(-50, -30, 0))
                     .cut(Part.makeCylinder(5.05, 11, V(0, 0, 10))).cut(Part.makeCylinder(5.0, 11, V(30, 0, 10))))
    peg = add_part(fc, doc, "peg", Part.makeCylinder(5.0, 30), fc.App.Placement(V(0, 0, 10), fc.App.Rotation()))
    fat = add_part(fc, doc, "fat", Part.makeCylinder(5.2, 30), fc.App.Placement(V(0, 0, 10), fc.App.Rotation()))
    lid = add_part(fc, doc, "lid", Part.makeBox(20, 20, 5, V(-45, -10, 0)), fc.App.Placement(V(0, 0, 20), fc.App.Rotation()))
    return doc, plate, peg, fat, lid


def _cyl(fc, obj, r, x=0.0):
    return local_name(fc, obj, "Face", lambda f: isinstance(f.Surface, fc.Part.Cylinder)
                      and abs(f.Surface.Radius - r) < 1e-9 and abs(f.Surface.Center.x - x) < 1e-9)


def _plane(fc, obj, z, min_area=0.0):
    return local_name(fc, obj, "Face", lambda f: isinstance(f.Surface, fc.Part.Plane)
                      and abs(f.CenterOfMass.z - z) < 1e-9 and f.Area > min_area)


def test_bad_selections_are_refused_with_their_reasons(fc, board):
    doc, plate, peg, fat, lid = board
    core = fc.core
    hole, peg_face = _cyl(fc, plate, 5.05), _cyl(fc, peg, 5.0)
    before = len(doc.Objects)
    cases = [
        (("insert", peg, peg_face, peg, peg_face), "belong to the same part 'peg'"),
        (("insert", fat, _cyl(fc, fat, 5.2), plate, hole), r"larger than the hole 'plate'.Face\d+ \(diameter 10.1000 mm\)"),
        (("insert", peg, peg_face, fat, _cyl(fc, fat, 5.2)), "is a peg, not a cylindrical hole face"),
        (("insert", peg, _plane(fc, peg, 30), plate, hole), "is a plane; an Insert task needs a cylindrical peg face"),
        (("place", lid, _plane(fc, lid, 0), plate, hole), "is a cylinder; a Place task needs a planar seat face"),
        (("screw", peg, peg_face, plate, _cyl(fc, plate, 5.0, 30.0)), "not coaxial: they are 30.0000 mm apart"),
        (("bolt", peg, peg_face, plate, hole), "task type must be one of insert, place, screw"),
    ]
    for args, message in cases:
        with pytest.raises(core.AnnotationError, match=message):
            core.make_task(*args)
    with pytest.raises(core.AnnotationError, match="pitch of task 'screw' must be positive"):
        core.make_task("screw", peg, peg_face, plate, hole, pitch=-1.0)
    other_grasp = core.make_grasp_frame(fat, _plane(fc, fat, 30))
    before += 1
    with pytest.raises(core.AnnotationError, match="is not a grasp frame of the moving part 'peg'"):
        core.make_task("insert", peg, peg_face, plate, hole, grasp=other_grasp)
    assert len(doc.Objects) == before  # a refused task leaves nothing behind
    lid.Placement = fc.App.Placement(fc.V(0, 0, 23), fc.App.Rotation())
    with pytest.raises(core.AnnotationError, match="not in contact in the assembled pose: they are 3.0000 mm apart"):
        core.make_task("place", lid, _plane(fc, lid, 0), plate, _plane(fc, plate, 20, min_area=1000))
    peg.Placement = fc.App.Placement(fc.V(0, 0, 10), fc.App.Rotation(fc.V(1, 0, 0), 2.0))
    with pytest.raises(core.AnnotationError, match="not coaxial: they are 2.000 deg apart"):
        core.make_task("insert", peg, peg_face, plate, hole)
    peg.Placement = fc.App.Placement(fc.V(0, 0, 40), fc.App.Rotation())
    with pytest.raises(core.AnnotationError, match="do not overlap along their axis"):
        core.make_task("insert", peg, peg_face, plate, hole)


def test_screw_into_a_clearance_hole_is_refused(fc, doc):
    V, Part = fc.V, fc.Part
    plate = add_part(fc, doc, "plate", Part.makeBox(40, 40, 10, V(-20, -20, 0)).cut(Part.makeCylinder(4.5, 10)))
    screw = add_part(fc, doc, "screw", Part.makeCylinder(4.0, 20), fc.App.Placement(V(0, 0, 2), fc.App.Rotation()))
    with pytest.raises(fc.core.AnnotationError, match="is a clearance hole for the shank"):
        fc.core.make_task("screw", screw, "Face1", plate, _cyl(fc, plate, 4.5))


def test_make_task_creates_frames_and_recomputes_on_change(fc, board):
    doc, plate, peg, fat, lid = board
    core = fc.core
    grasp = core.make_grasp_frame(peg, _plane(fc, peg, 30), name="peg_grasp")
    task = core.make_task("insert", peg, _cyl(fc, peg, 5.0), plate, _cyl(fc, plate, 5.05), name="insert_peg")
    assert core.is_arbench_object(task, "task") and task.TaskType == "insert"
    assert task.GraspFrame == grasp and task.TaskFrame.Name == "insert_peg_task"
    assert core.is_arbench_object(task.MovingFrame, "feature_frame") and task.MovingFrame.Part == peg
    assert core.is_arbench_object(task.TaskFrame, "task_frame")
    assert task.Clearance == pytest.approx(0.1) and task.InsertionLength == pytest.approx(10.0)
    before = {o.Name for o in doc.Objects}
    with pytest.raises(core.AnnotationError, match="task 'insert_peg' already joins"):  # the planner would refuse it
        core.make_task("insert", peg, _cyl(fc, peg, 5.0), plate, _cyl(fc, plate, 5.05), name="insert_again")
    assert {o.Name for o in doc.Objects} == before
    peg.Placement = fc.App.Placement(fc.V(0, 0, 15), fc.App.Rotation())  # lift it 5 mm: less overlap
    doc.recompute()
    assert task.InsertionLength == pytest.approx(5.0) and task.Problem == ""
    assert "ReadOnly" in task.getEditorMode("Clearance")


def test_suggest_insert_tasks_finds_the_rotor_bores(fc, doc):
    gen = load_generator("compressor")
    gen.build(doc)
    found = fc.core.suggest_insert_tasks(doc)
    pairs = {(s.moving_part.Name, s.fixed_part.Name): s for s in found}
    assert set(pairs) == {("small_rotor", "housing"), ("big_rotor", "housing")}
    assert pairs["small_rotor", "housing"].clearance == pytest.approx(0.10, abs=1e-9)
    assert pairs["big_rotor", "housing"].clearance == pytest.approx(0.08, abs=1e-9)
    assert pairs["big_rotor", "housing"].insertion_length == pytest.approx(192.0)
    assert all(s.ticked for s in found)  # each rotor has one fit: unambiguous
    loose = fc.core.suggest_fits(doc, max_clearance=5.0)  # the stubs in the lid's holes: contacts, not tasks
    assert {(s.moving_part.Name, s.fixed_part.Name, round(s.clearance, 6), s.role) for s in loose} == {
        ("small_rotor", "housing", 0.1, "task"), ("big_rotor", "housing", 0.08, "task"),
        ("small_rotor", "lid", 2.0, "liaison"), ("big_rotor", "lid", 2.0, "liaison")}
    s = pairs["small_rotor", "housing"]
    task = fc.core.make_task("insert", s.moving_part, s.moving_subname, s.fixed_part, s.fixed_subname)
    assert task.Clearance == pytest.approx(0.10, abs=1e-9)
    assert {(x.moving_part.Name, x.fixed_part.Name) for x in fc.core.suggest_insert_tasks(doc)} == {
        ("big_rotor", "housing")}  # an existing task is not offered again


def test_hole_chamfer_and_direction_of_a_stub_entering_the_lid(fc):
    doc = open_sample(fc, "compressor")
    try:
        from arbench_workbench.core import tasks

        rotor, lid = doc.getObject("small_rotor"), doc.getObject("lid")
        stub = _cyl(fc, rotor, 10.0)
        hole = _cyl(fc, lid, 11.0, -55.0)
        v = tasks.compute("insert", rotor, stub, lid, hole)
        assert v["Clearance"] == pytest.approx(2.0)
        assert v["HoleChamfer"] == pytest.approx(1.5)  # the lid's holes are chamfered at their lower edge
        assert v["PegChamfer"] == 0.0
        assert tuple(v["AssemblyDirection"]) == pytest.approx((0, 0, 1))  # the stub rises into the lid
        assert v["InsertionLength"] == pytest.approx(20.0 - 1.5)  # lid 20 mm thick, less the chamfer
    finally:
        fc.App.closeDocument(doc.Name)
