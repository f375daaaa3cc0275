"""Tasks whose moving part carries the hole: a pulley slid onto a shaft, a nut screwed onto a bolt."""
from __future__ import annotations

import pytest

from tests.workbench.conftest import add_part, local_name


def _cyl(fc, obj, r):
    return local_name(fc, obj, "Face", lambda f: isinstance(f.Surface, fc.Part.Cylinder)
                      and abs(f.Surface.Radius - r) < 1e-9)


@pytest.fixture
def shaft_and_pulley(fc, doc):
    """A shaft (r=5, z 5..60, on a r=10 collar) and a pulley (r=20, 10 thick, bore r=5.05) at z 40..50."""
    V, Part = fc.V, fc.Part
    shaft = add_part(fc, doc, "shaft", Part.makeCylinder(10, 5).fuse(Part.makeCylinder(5, 60)).removeSplitter())
    pulley = add_part(fc, doc, "pulley", Part.makeCylinder(20, 10).cut(Part.makeCylinder(5.05, 10)),
                      fc.App.Placement(V(0, 0, 40), fc.App.Rotation()))
    return doc, shaft, pulley


def test_a_pulley_onto_a_shaft_carries_the_hole(fc, shaft_and_pulley):
    doc, shaft, pulley = shaft_and_pulley
    task = fc.core.make_task("insert", pulley, _cyl(fc, pulley, 5.05), shaft, _cyl(fc, shaft, 5.0))
    assert task.HoleOn == "moving"
    assert tuple(task.AssemblyDirection) == pytest.approx((0, 0, -1))  # the pulley goes down onto the shaft
    assert task.PegDiameter == pytest.approx(10.0) and task.HoleDiameter == pytest.approx(10.1)
    assert task.InsertionLength == pytest.approx(10.0)  # the engagement: the pulley's thickness
    assert task.Travel == pytest.approx(20.0)  # from the shaft's tip (z 60) down to z 40
    assert task.TaskFrame.Part == pulley  # the hole's frame, z along the assembly direction
    assert tuple(task.TaskFrame.Placement.Rotation.multVec(fc.V(0, 0, 1))) == pytest.approx((0, 0, -1))
    content, _meshes = fc.core.export.build_package(doc)
    (entry,) = content["tasks"]
    assert entry["hole_on"] == "moving" and entry["moving_part"] == "pulley" and entry["fixed_part"] == "shaft"
    assert entry["parameters"]["travel"] == pytest.approx(0.020)
    assert entry["parameters"]["insertion_length"] == pytest.approx(0.010)
    from assembly_service.package.models import AssemblyPackage

    assert AssemblyPackage.model_validate(content).tasks[0].hole_on == "moving"


def test_a_nut_onto_a_bolt_carries_the_thread(fc, doc):
    V, Part = fc.V, fc.Part
    bolt = add_part(fc, doc, "bolt", Part.makeCylinder(7, 5).fuse(Part.makeCylinder(4, 30)).removeSplitter())
    nut = add_part(fc, doc, "nut", Part.makeCylinder(7, 6).cut(Part.makeCylinder(4, 6)),
                   fc.App.Placement(V(0, 0, 20), fc.App.Rotation()))
    task = fc.core.make_task("screw", nut, _cyl(fc, nut, 4.0), bolt, _cyl(fc, bolt, 4.0))
    assert task.HoleOn == "moving"
    assert tuple(task.AssemblyDirection) == pytest.approx((0, 0, -1))
    assert task.NominalDiameter == pytest.approx(8.0) and task.Pitch == pytest.approx(1.25)
    assert task.EngagementLength == pytest.approx(6.0)
    assert task.Travel == pytest.approx(10.0)  # its lower face from the bolt's tip (z 30) to z 20


def test_two_pegs_are_still_refused(fc, shaft_and_pulley):
    doc, shaft, pulley = shaft_and_pulley
    with pytest.raises(fc.core.AnnotationError, match="is a peg, not a cylindrical hole face"):
        fc.core.make_task("insert", shaft, _cyl(fc, shaft, 5.0), pulley, _cyl(fc, pulley, 20.0))


def test_a_pulley_onto_a_hollow_bushing_goes_on_from_its_chamfered_end(fc, doc):
    # A bushing has no material on its axis, so only its lead-in chamfer says which end is its tip.
    V, Part = fc.V, fc.Part
    tube = Part.makeCylinder(6, 22).fuse(Part.makeCylinder(10, 2, V(0, 0, -2))).cut(Part.makeCylinder(4, 24, V(0, 0, -2)))
    tube = tube.removeSplitter()
    top = [e for e in tube.Edges if isinstance(e.Curve, Part.Circle) and abs(e.Curve.Center.z - 22) < 1e-9
           and abs(e.Curve.Radius - 6) < 1e-9]
    bushing = add_part(fc, doc, "bushing", tube.makeChamfer(0.5, top))
    pulley = add_part(fc, doc, "pulley", Part.makeCylinder(20, 18).cut(Part.makeCylinder(6.025, 18)),
                      fc.App.Placement(V(0, 0, 1), fc.App.Rotation()))  # below the tube's middle
    task = fc.core.make_task("insert", pulley, _cyl(fc, pulley, 6.025), bushing, _cyl(fc, bushing, 6.0))
    assert task.HoleOn == "moving"
    assert tuple(task.AssemblyDirection) == pytest.approx((0, 0, -1))  # down towards the flange
    assert task.Travel == pytest.approx(22.0 - 1.0)  # from the tube's top down to the pulley's lower face
