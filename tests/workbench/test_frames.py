"""Frames on every primitive type, placed by the paper's rules, against hand-computed poses (part frame, mm)."""
from __future__ import annotations

import json
import math

import pytest

from tests.workbench.conftest import add_part, assert_pose, local_name

PART_PLACEMENT = ((10.0, 20.0, 30.0), 90.0)  # the part frame is moved and turned: poses stay part-relative


@pytest.fixture
def block(fc, doc):
    """A 100x100x50 block centred on x/y, with a blind bore r=10 from the top, 40 deep; moved and turned."""
    V, Part = fc.V, fc.Part
    shape = Part.makeBox(100, 100, 50, V(-50, -50, 0)).cut(Part.makeCylinder(10, 41, V(0, 0, 10)))
    pos, angle = PART_PLACEMENT
    return add_part(fc, doc, "block", shape.removeSplitter(),
                    fc.App.Placement(V(*pos), fc.App.Rotation(V(0, 0, 1), angle)))


@pytest.fixture
def peg(fc, doc):
    """A r=9.95 peg, 40 long, with a 1 mm chamfer at its lower end and a r=3 stub on top."""
    V, Part = fc.V, fc.Part
    shape = Part.makeCylinder(9.95, 40).fuse(Part.makeCylinder(3, 10, V(0, 0, 40))).removeSplitter()
    bottom = [e for e in shape.Edges if isinstance(e.Curve, Part.Circle) and abs(e.Curve.Center.z) < 1e-9]
    return add_part(fc, doc, "peg", shape.makeChamfer(1.0, bottom))


def _is_plane_at(fc, axis, value):
    def pred(f):
        return isinstance(f.Surface, fc.Part.Plane) and abs(getattr(f.CenterOfMass, axis) - value) < 1e-6
    return pred


def test_vertex_frame_is_at_the_point_with_part_axes(fc, block):
    name = local_name(fc, block, "Vertex", lambda v: (v.Point - fc.V(50, 50, 50)).Length < 1e-9)
    f = fc.core.make_feature_frame(block, name)
    assert f.PrimitiveType == "vertex"
    assert_pose(fc, f.PoseInPart, (50, 50, 50), z=(0, 0, 1), x=(1, 0, 0))


def test_straight_edge_frame_is_along_the_edge_with_x_on_the_tangent(fc, block):
    name = local_name(fc, block, "Edge", lambda e: isinstance(e.Curve, (fc.Part.Line, fc.Part.LineSegment))
                      and abs(e.CenterOfMass.y + 50) < 1e-9 and abs(e.CenterOfMass.z) < 1e-9)
    f = fc.core.make_feature_frame(block, name, edge_parameter=0.25)
    x = f.PoseInPart.Rotation.multVec(fc.V(1, 0, 0))
    assert abs(abs(x.x) - 1) < 1e-9
    expected_x = -25.0 if x.x > 0 else 25.0  # a quarter of the way from the edge's start, whichever end that is
    assert_pose(fc, f.PoseInPart, (expected_x, -50, 0), z=(0, 0, 1))
    assert json.loads(f.Primitive)["length"] == pytest.approx(100.0)


def test_circle_edge_frame_is_at_the_centre_along_the_axis_out_of_the_material(fc, block):
    name = local_name(fc, block, "Edge", lambda e: isinstance(e.Curve, fc.Part.Circle) and abs(e.Curve.Center.z - 50) < 1e-9)
    f = fc.core.make_feature_frame(block, name)
    assert f.PrimitiveType == "circle"
    assert_pose(fc, f.PoseInPart, (0, 0, 50), z=(0, 0, 1))
    assert json.loads(f.Primitive)["radius"] == pytest.approx(10.0)


def test_planar_faces_get_the_face_centre_and_the_outward_normal(fc, block):
    top = fc.core.make_feature_frame(block, local_name(fc, block, "Face", _is_plane_at(fc, "z", 50)))
    bottom = fc.core.make_feature_frame(block, local_name(fc, block, "Face", _is_plane_at(fc, "z", 0)))
    side = fc.core.make_feature_frame(block, local_name(fc, block, "Face", _is_plane_at(fc, "x", 50)))
    assert_pose(fc, top.PoseInPart, (0, 0, 50), z=(0, 0, 1), x=(1, 0, 0))
    assert_pose(fc, bottom.PoseInPart, (0, 0, 0), z=(0, 0, -1))
    assert_pose(fc, side.PoseInPart, (50, 0, 25), z=(1, 0, 0))
    assert json.loads(top.Primitive)["area"] == pytest.approx(100 * 100 - math.pi * 100)


def test_hole_frame_is_at_its_mouth_pointing_out(fc, block):
    f = fc.core.make_feature_frame(block, local_name(fc, block, "Face", lambda f: isinstance(f.Surface, fc.Part.Cylinder)))
    prim = json.loads(f.Primitive)
    assert (prim["type"], prim["hole"], prim["radius"], prim["extent"]) == ("cylinder", True, 10.0, pytest.approx(40.0))
    assert prim["center"] == pytest.approx([0, 0, 30]) and prim["axis"] == pytest.approx([0, 0, 1])
    assert_pose(fc, f.PoseInPart, (0, 0, 50), z=(0, 0, 1))


def test_peg_frame_is_at_its_tip_pointing_out_and_its_chamfer_is_a_cone(fc, peg):
    body = fc.core.make_feature_frame(peg, local_name(fc, peg, "Face", lambda f: isinstance(f.Surface, fc.Part.Cylinder)
                                                     and abs(f.Surface.Radius - 9.95) < 1e-9))
    assert json.loads(body.Primitive)["hole"] is False
    assert_pose(fc, body.PoseInPart, (0, 0, 1), z=(0, 0, -1))  # the cylinder ends where the 1 mm chamfer starts
    cone = fc.core.make_feature_frame(peg, local_name(fc, peg, "Face", lambda f: isinstance(f.Surface, fc.Part.Cone)))
    prim = json.loads(cone.Primitive)
    assert prim["type"] == "cone" and prim["half_angle"] == pytest.approx(math.pi / 4)
    assert sorted(prim["radii"]) == [pytest.approx(8.95), pytest.approx(9.95)]
    assert_pose(fc, cone.PoseInPart, (0, 0, 0), z=(0, 0, -1))


def test_sphere_frame_is_at_the_centre(fc, doc):
    ball = add_part(fc, doc, "ball", fc.Part.makeSphere(7, fc.V(1, 2, 3)))
    f = fc.core.make_feature_frame(ball, "Face1")
    assert f.PrimitiveType == "sphere"
    assert_pose(fc, f.PoseInPart, (1, 2, 3), z=(0, 0, 1))
    assert json.loads(f.Primitive)["radius"] == pytest.approx(7.0)


def test_free_form_face_frame_is_at_the_picked_point_along_the_normal(fc, doc):
    V = fc.V
    ellipse = fc.Part.Ellipse(V(0, 0, 0), 20, 10)
    solid = fc.Part.Face(fc.Part.Wire(ellipse.toShape())).extrude(V(0, 0, 10))
    part = add_part(fc, doc, "oval", solid, fc.App.Placement(V(5, 0, 0), fc.App.Rotation()))
    side = local_name(fc, part, "Face", lambda f: not isinstance(f.Surface, fc.Part.Plane))
    f = fc.core.make_feature_frame(part, side, picked_point=V(25, 0, 5))  # global: the part sits at x=5
    assert f.PrimitiveType == "surface"
    assert_pose(fc, f.PoseInPart, (20, 0, 5), z=(1, 0, 0), tol=1e-5)
    rim = local_name(fc, part, "Edge", lambda e: isinstance(e.Curve, fc.Part.Ellipse) and abs(e.Curve.Center.z) < 1e-9)
    e = fc.core.make_feature_frame(part, rim)
    assert e.PrimitiveType == "ellipse" and json.loads(e.Primitive)["radii"] == [20.0, 10.0]
    assert_pose(fc, e.PoseInPart, (0, 0, 0), z=(0, 0, -1))  # the material lies above the bottom rim


def test_offset_and_global_placement(fc, block):
    top = local_name(fc, block, "Face", _is_plane_at(fc, "z", 50))
    f = fc.core.make_feature_frame(block, top, offset=(1, 2, 3, 0, 0, 90))
    # offset in the frame's own axes: translate (1,2,3), then yaw 90 deg about its z
    assert_pose(fc, f.PoseInPart, (1, 2, 53), z=(0, 0, 1), x=(0, 1, 0))
    expected = block.Placement.multiply(f.PoseInPart)
    assert_pose(fc, f.Placement, tuple(expected.Base), z=tuple(expected.Rotation.multVec(fc.V(0, 0, 1))))
    pos, _ = PART_PLACEMENT
    assert_pose(fc, f.Placement, (pos[0] - 2, pos[1] + 1, pos[2] + 53))  # the part is turned 90 deg about z
    fc.core.set_frame_offset(f, (0, 0, -3))
    assert_pose(fc, f.PoseInPart, (0, 0, 47), z=(0, 0, 1), x=(1, 0, 0))


def test_part_frame_grasp_frame_and_symmetry(fc, block, peg):
    core = fc.core
    pf = core.make_part_frame(block, fixed=True, material="steel", density=7850)
    assert core.is_arbench_object(pf, "part_frame") and pf.Fixed and pf.Density == 7850
    assert_pose(fc, pf.PoseInPart, (0, 0, 0), z=(0, 0, 1))
    assert core.make_part_frame(block) == pf  # one part frame per part
    top = local_name(fc, peg, "Face", _is_plane_at(fc, "z", 50))
    g = core.make_grasp_frame(peg, top, name="peg_grasp")
    assert core.is_arbench_object(g, "grasp_frame") and g.Role == "grasp"
    assert tuple(g.Approach) == (0, 0, -1)
    g2 = core.make_grasp_frame(peg, top, approach=(0, 0, -2), name="peg_grasp2")
    assert tuple(g2.Approach) == (0, 0, -1)
    sym = core.set_symmetry(peg, "n_fold", frame=g, order=6)
    assert core.is_arbench_object(sym, "symmetry") and sym.Order == 6 and sym.Frame == g
    with pytest.raises(core.AnnotationError, match="needs an order"):
        core.set_symmetry(peg, "n_fold", frame=g)
    with pytest.raises(core.AnnotationError, match="is not a frame of part"):
        core.set_symmetry(peg, "axisymmetric", frame=pf)


def test_bad_selections_for_frames_are_refused(fc, block):
    core = fc.core
    with pytest.raises(core.AnnotationError, match="has no Face99"):
        core.make_feature_frame(block, "Face99")
    with pytest.raises(core.AnnotationError, match="role must be one of"):
        core.make_feature_frame(block, "Face1", role="banana")
    frame = core.make_feature_frame(block, "Face1")
    with pytest.raises(core.AnnotationError, match="is not a part with a shape|is an ARBench annotation"):
        core.make_feature_frame(frame, "Face1")


def test_arc_and_torus_frames(fc, doc):
    V, Part = fc.V, fc.Part
    box = Part.makeBox(100, 100, 50)
    vertical = [e for e in box.Edges if e.BoundBox.XMax < 1e-9 and e.BoundBox.YMax < 1e-9]
    rounded = add_part(fc, doc, "rounded", box.makeFillet(5, vertical))
    arc = local_name(fc, rounded, "Edge", lambda e: isinstance(e.Curve, Part.Circle) and abs(e.Curve.Center.z - 50) < 1e-9)
    f = fc.core.make_feature_frame(rounded, arc)
    assert f.PrimitiveType == "arc" and json.loads(f.Primitive)["radius"] == pytest.approx(5.0)
    assert_pose(fc, f.PoseInPart, (5, 5, 50), z=(0, 0, 1))
    ring = add_part(fc, doc, "ring", Part.makeTorus(20, 5, V(0, 0, 7)))
    t = fc.core.make_feature_frame(ring, "Face1")
    assert t.PrimitiveType == "torus" and json.loads(t.Primitive)["radii"] == [20.0, 5.0]
    assert_pose(fc, t.PoseInPart, (0, 0, 7), z=(0, 0, 1))


def test_free_form_edge_frame_is_at_the_picked_point_with_x_along_the_curve(fc, doc):
    V, Part = fc.V, fc.Part
    curve = Part.BSplineCurve()
    curve.interpolate([V(0, 0, 0), V(10, 5, 0), V(20, 0, 0)])
    closing = Part.LineSegment(V(20, 0, 0), V(0, 0, 0))
    solid = Part.Face(Part.Wire([curve.toShape(), closing.toShape()])).extrude(V(0, 0, 4))
    part = add_part(fc, doc, "blob", solid)
    name = local_name(fc, part, "Edge", lambda e: isinstance(e.Curve, Part.BSplineCurve) and abs(e.CenterOfMass.z) < 1e-9)
    f = fc.core.make_feature_frame(part, name, picked_point=V(10, 5, 0))
    assert f.PrimitiveType == "curve"
    x = f.PoseInPart.Rotation.multVec(V(1, 0, 0))
    assert_pose(fc, f.PoseInPart, (10, 5, 0), tol=1e-6)
    assert abs(x.y) < 1e-6 and abs(abs(x.x) - 1) < 1e-6  # the curve's tangent at its apex
