"""Topological renaming: a fillet renumbers the faces; every frame stays on its face. A lost element goes stale."""
from __future__ import annotations

import json

import pytest


def _geometry():
    from arbench_workbench.core import geometry  # needs FreeCAD: import only once the fixture has set it up

    return geometry


@pytest.fixture
def body(fc, doc):
    """A PartDesign body: a 100x60x40 block with a r=10 blind bore, 30 deep, from the top."""
    import PartDesign  # noqa: F401  (registers the PartDesign features)

    b = doc.addObject("PartDesign::Body", "Body")
    box = b.newObject("PartDesign::AdditiveBox", "Box")
    box.Length, box.Width, box.Height = 100, 60, 40
    hole = b.newObject("PartDesign::SubtractiveCylinder", "Bore")
    hole.Radius, hole.Height = 10, 30
    hole.Placement = fc.App.Placement(fc.V(50, 30, 10), fc.App.Rotation())
    doc.recompute()
    return b


def _element(fc, body, kind, predicate):
    shape = _geometry().local_shape(body)
    items = {"Face": shape.Faces, "Edge": shape.Edges, "Vertex": shape.Vertexes}[kind]
    hits = ["{}{}".format(kind, i + 1) for i, e in enumerate(items) if predicate(e)]
    assert len(hits) == 1, hits
    return hits[0]


def _geometry_of(body, subname):
    """What the named element is now: its type and defining geometry (for comparing before and after)."""
    geometry = _geometry()
    prim = geometry.classify(geometry.local_shape(body), subname)
    sig = geometry.signature(prim)
    return {k: v for k, v in sig.items() if k not in ("center", "size")}


def test_a_fillet_renames_faces_and_every_frame_rebinds_to_its_face(fc, doc, body):
    core, Part = fc.core, fc.Part
    picks = {
        "top": _element(fc, body, "Face", lambda f: isinstance(f.Surface, Part.Plane) and abs(f.CenterOfMass.z - 40) < 1e-6),
        "bore": _element(fc, body, "Face", lambda f: isinstance(f.Surface, Part.Cylinder)),
        "floor": _element(fc, body, "Face", lambda f: isinstance(f.Surface, Part.Plane) and abs(f.CenterOfMass.z - 10) < 1e-6),
        "far_side": _element(fc, body, "Face", lambda f: isinstance(f.Surface, Part.Plane) and abs(f.CenterOfMass.x - 100) < 1e-6),
        "mouth": _element(fc, body, "Edge", lambda e: isinstance(e.Curve, Part.Circle) and abs(e.Curve.Center.z - 40) < 1e-6),
        "corner": _element(fc, body, "Vertex", lambda v: (v.Point - fc.V(100, 60, 40)).Length < 1e-9),
    }
    frames = {k: core.make_feature_frame(body, sub, name=k) for k, sub in picks.items()}
    before = {k: _geometry_of(body, f.SubElement) for k, f in frames.items()}
    edge = _element(fc, body, "Edge", lambda e: isinstance(e.Curve, (Part.Line, Part.LineSegment))
                    and e.BoundBox.XMax < 1e-6 and e.BoundBox.YMax < 1e-6)  # the vertical edge at x=0, y=0
    fillet = body.newObject("PartDesign::Fillet", "Fillet")
    fillet.Base = (doc.getObject("Bore"), [edge])
    fillet.Radius = 5
    doc.recompute()  # the frames re-bind on recompute, through their dependency on the body
    assert fillet.isValid() and len(body.Shape.Faces) == 9
    renamed = [k for k, f in frames.items() if f.SubElement != picks[k]]
    assert renamed, "the fillet should have renamed some elements, else this test proves nothing"
    for k, f in frames.items():
        assert not f.Stale, (k, f.Problem)
        assert _geometry_of(body, f.SubElement) == before[k], k
    assert frames["top"].PoseInPart.Rotation.multVec(fc.V(0, 0, 1)).z == pytest.approx(1.0)
    assert (frames["bore"].PoseInPart.Base - fc.V(50, 30, 40)).Length < 1e-9
    assert fc.core.rebind(doc) == []


def test_a_lost_element_goes_stale_keeps_its_pose_and_blocks_the_export(fc, doc, body, tmp_path):
    core, Part = fc.core, fc.Part
    bore = core.make_feature_frame(body, _element(fc, body, "Face", lambda f: isinstance(f.Surface, Part.Cylinder)),
                                   name="bore")
    core.make_part_frame(body)
    pose = fc.App.Placement(bore.PoseInPart)
    doc.getObject("Bore").Radius = 12  # the bore the frame was on no longer exists
    doc.recompute()
    assert bore.Stale and "no face of part 'Body' matches" in bore.Problem
    assert (bore.PoseInPart.Base - pose.Base).Length < 1e-12 and bore.PoseInPart.Rotation.isSame(pose.Rotation, 1e-12)
    problems = core.validate(doc)
    assert any(p.severity == "error" and p.object == "bore" and "lost its element" in p.message for p in problems)
    with pytest.raises(core.AnnotationError, match="frame 'bore' lost its element"):
        core.export_package(doc, str(tmp_path / "pkg"))
    assert not (tmp_path / "pkg").exists()
    doc.getObject("Bore").Radius = 10  # back as it was: the frame finds its face again
    doc.recompute()
    assert not bore.Stale and json.loads(bore.Primitive)["radius"] == 10.0


def test_a_split_bore_goes_stale_with_its_candidates_and_rebind_keeps_the_task(fc, doc, body):
    """A groove across the bore splits its face in two: the frame must not stay silently on one half."""
    core, Part = fc.core, fc.Part
    bore = _element(fc, body, "Face", lambda f: isinstance(f.Surface, Part.Cylinder))
    peg = doc.addObject("Part::Feature", "peg")
    peg.Shape = Part.makeCylinder(9.95, 40, fc.V(50, 30, 10))
    doc.recompute()
    core.make_part_frame(body, fixed=True)
    task = core.make_task("insert", peg, "Face1", body, bore, name="insert_peg")
    assert task.InsertionLength == pytest.approx(30.0)
    groove = body.newObject("PartDesign::SubtractiveCylinder", "Groove")
    groove.Radius, groove.Height = 12, 2
    groove.Placement = fc.App.Placement(fc.V(50, 30, 20), fc.App.Rotation())
    doc.recompute()
    halves = [f"Face{i + 1}" for i, f in enumerate(_geometry().local_shape(body).Faces)
              if isinstance(f.Surface, Part.Cylinder) and abs(f.Surface.Radius - 10) < 1e-9]
    assert len(halves) == 2
    hole = task.FixedFrame
    assert hole.Stale and "was split" in hole.Problem and sorted(hole.Candidates) == sorted(halves)
    assert task.Problem and any(p.severity == "error" and p.object == hole.Name for p in core.validate(doc))
    lower = min(halves, key=lambda n: _geometry().local_shape(body).Faces[int(n[4:]) - 1].CenterOfMass.z)
    core.rebind_to(hole, lower)
    doc.recompute()
    assert not hole.Stale and hole.SubElement == lower and list(hole.Candidates) == []
    assert task.FixedFrame == hole and task.Problem == ""
    assert task.InsertionLength == pytest.approx(10.0)  # the lower half, z 10..20, is what the peg now seats in
    assert json.loads(hole.Signature)["size"] == pytest.approx(_geometry().local_shape(body).Faces[
        int(lower[4:]) - 1].Area)  # the signature is refreshed: the next recompute keeps it
    assert core.validate(doc) == [p for p in core.validate(doc) if p.severity == "warning"]
