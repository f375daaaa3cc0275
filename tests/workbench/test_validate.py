"""Validate annotations lists every problem: errors that block the export, warnings that do not."""
from __future__ import annotations

import pytest

from tests.workbench.conftest import add_part, open_sample


def test_the_samples_validate_without_problems(fc):
    for name in ("compressor", "peg_board"):
        doc = open_sample(fc, name)
        try:
            assert fc.core.validate(doc) == []
        finally:
            fc.App.closeDocument(doc.Name)


@pytest.fixture
def pinned(fc, doc):
    """A plate with a r=3 through hole and a plain r=2.9 pin, partly in it from above."""
    V, Part = fc.V, fc.Part
    plate = add_part(fc, doc, "plate", Part.makeBox(40, 40, 10, V(-20, -20, 0)).cut(Part.makeCylinder(3, 10)))
    pin = add_part(fc, doc, "pin", Part.makeCylinder(2.9, 20), fc.App.Placement(V(0, 0, 4), fc.App.Rotation()))
    hole = [f"Face{i + 1}" for i, f in enumerate(plate.Shape.Faces) if isinstance(f.Surface, Part.Cylinder)][0]
    return doc, plate, pin, hole


def test_a_pin_in_a_through_hole_goes_in_from_the_side_it_sticks_out(fc, pinned):
    doc, plate, pin, hole = pinned
    task = fc.core.make_task("insert", pin, "Face1", plate, hole, name="push_pin")
    assert tuple(task.AssemblyDirection) == pytest.approx((0, 0, -1))
    assert task.InsertionLength == pytest.approx(6.0)
    pin.Placement = fc.App.Placement(fc.V(0, 0, -14), fc.App.Rotation())  # now it sticks out below
    doc.recompute()
    assert tuple(task.AssemblyDirection) == pytest.approx((0, 0, 1))
    # neither end of the plain through hole is chamfered: the task puts its frame at the mouth the pin enters,
    # the plate's bottom face, z out of the hole (down)
    mouth = task.FixedFrame.PoseInPart
    assert (mouth.Base.z, *mouth.Rotation.multVec(fc.V(0, 0, 1))) == pytest.approx((0.0, 0.0, 0.0, -1.0))


def test_validate_reports_each_problem(fc, pinned):
    doc, plate, pin, hole = pinned
    core = fc.core
    core.make_part_frame(plate, fixed=True)
    a = core.make_task("insert", pin, "Face1", plate, hole, name="first")
    pin2 = add_part(fc, doc, "pin2", fc.Part.makeCylinder(2.9, 20), fc.App.Placement(fc.V(0, 0, -14), fc.App.Rotation()))
    b = core.make_task("insert", pin2, "Face1", plate, hole, name="second")
    core.set_precedence(a, b)
    core.set_precedence(b, a)
    problems = core.validate(doc)
    messages = {(p.severity, p.object): p.message for p in problems}
    assert "the task precedences form a cycle" in " ".join(m for (s, _), m in messages.items() if s == "error")
    assert "no density" in messages["warning", "plate_frame"]
    assert "has no part frame" in messages["warning", "pin"]
    assert "has no grasp frame" in messages["warning", "first"]
    core.make_part_frame(pin, fixed=True)
    assert any(p.severity == "error" and "which is marked fixed" in p.message for p in core.validate(doc))
    core.make_part_frame(pin, fixed=False)
    frame = core.make_feature_frame(plate, "Face1", name="dup")
    plate.Label = "my plate"  # not a valid package name: the plate is exported under its internal name, "plate"
    frame.Label = "plate"  # ... which this frame's label now takes too
    assert any(p.severity == "error" and "the name 'plate' is used by" in p.message for p in core.validate(doc))
    with pytest.raises(core.AnnotationError, match="cannot precede itself"):
        core.set_precedence(a, a)
    b.MovingFrame = a.MovingFrame  # edited in the property view: two tasks now move one part
    assert any(p.severity == "error" and "is moved by tasks 'first' and 'second'" in p.message
               for p in core.validate(doc))


def test_validate_refreshes_tasks_that_no_longer_fit(fc, pinned):
    doc, plate, pin, hole = pinned
    fc.core.make_task("insert", pin, "Face1", plate, hole, name="push_pin")
    pin.Placement = fc.App.Placement(fc.V(1, 0, 4), fc.App.Rotation())  # moved off the axis, not recomputed
    problems = fc.core.validate(doc)
    assert any(p.severity == "error" and p.object == "push_pin" and "not coaxial" in p.message for p in problems)
