"""The compressor sample (paper 4's use case), built parametrically: `freecadcmd cad_samples/compressor/generate.py`.

A housing on a fixture with two parallel blind bores; a small and a big rotor (plain cylinders with a
shaft stub and a small chamfer at the lower end) inserted downwards; a lid with two chamfered holes
that the stubs pass through, placed on the housing. Writes compressor.FCStd and package/ next to this
file (or into $ARBENCH_SAMPLE_OUT). All dimensions in mm.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import sample_tools as st  # noqa: E402

import FreeCAD  # noqa: E402
import Part  # noqa: E402

from arbench_workbench import core  # noqa: E402

V = st.V
FIXTURE = dict(x=400.0, y=300.0, z=20.0)
HOUSING = dict(x=300.0, y=200.0, z=222.0)
BORE_DEPTH = 192.0
SMALL = dict(name="small_rotor", x=-55.0, body_d=61.00, bore_d=61.10, stub_d=20.0, lid_hole_d=22.0)
BIG = dict(name="big_rotor", x=55.0, body_d=75.50, bore_d=75.58, stub_d=24.0, lid_hole_d=26.0)
ROTOR_LENGTH = 192.0
STUB_LENGTH = 40.0
ROTOR_CHAMFER = 1.0
LID_Z = 20.0
LID_CHAMFER = 1.5
STEEL = ("steel", 7850.0)
ALUMINIUM = ("aluminium", 2700.0)


def build(doc):
    floor_z = HOUSING["z"] - BORE_DEPTH
    fixture = st.add_part(doc, "fixture", Part.makeBox(FIXTURE["x"], FIXTURE["y"], FIXTURE["z"],
                                                       V(-FIXTURE["x"] / 2, -FIXTURE["y"] / 2, 0)))
    housing_shape = Part.makeBox(HOUSING["x"], HOUSING["y"], HOUSING["z"], V(-HOUSING["x"] / 2, -HOUSING["y"] / 2, 0))
    for r in (SMALL, BIG):
        housing_shape = housing_shape.cut(Part.makeCylinder(r["bore_d"] / 2, BORE_DEPTH + 1.0, V(r["x"], 0, floor_z)))
    housing = st.add_part(doc, "housing", housing_shape.removeSplitter(), (0, 0, FIXTURE["z"]))
    rotors = {}
    for r in (SMALL, BIG):
        body = Part.makeCylinder(r["body_d"] / 2, ROTOR_LENGTH)
        stub = Part.makeCylinder(r["stub_d"] / 2, STUB_LENGTH, V(0, 0, ROTOR_LENGTH))
        shape = st.chamfer_circle(body.fuse(stub).removeSplitter(), 0.0, r["body_d"] / 2, ROTOR_CHAMFER)
        rotors[r["name"]] = st.add_part(doc, r["name"], shape, (r["x"], 0, FIXTURE["z"] + floor_z))
    lid_shape = Part.makeBox(HOUSING["x"], HOUSING["y"], LID_Z, V(-HOUSING["x"] / 2, -HOUSING["y"] / 2, 0))
    for r in (SMALL, BIG):
        lid_shape = lid_shape.cut(Part.makeCylinder(r["lid_hole_d"] / 2, LID_Z, V(r["x"], 0, 0)))
    lid_shape = lid_shape.removeSplitter()
    for r in (SMALL, BIG):  # chamfer the holes' lower edges: the stubs enter from below
        edges = [e for e in lid_shape.Edges if isinstance(e.Curve, Part.Circle) and abs(e.Curve.Center.z) < 1e-9
                 and abs(e.Curve.Center.x - r["x"]) < 1e-9]
        lid_shape = lid_shape.makeChamfer(LID_CHAMFER, edges)
    lid = st.add_part(doc, "lid", lid_shape, (0, 0, FIXTURE["z"] + HOUSING["z"]))
    doc.recompute()
    return fixture, housing, rotors, lid


def annotate(doc, fixture, housing, rotors, lid):
    core.make_part_frame(fixture, fixed=True, material=STEEL[0], density=STEEL[1])
    core.make_part_frame(housing, fixed=True, material=ALUMINIUM[0], density=ALUMINIUM[1])
    for rotor in rotors.values():
        core.make_part_frame(rotor, material=STEEL[0], density=STEEL[1])
    core.make_part_frame(lid, material=ALUMINIUM[0], density=ALUMINIUM[1])
    tasks = []
    for r, task_name in ((SMALL, "insert_littlerotor"), (BIG, "insert_bigrotor")):
        rotor = rotors[r["name"]]
        top = st.plane_face(rotor, ROTOR_LENGTH + STUB_LENGTH)
        core.make_grasp_frame(rotor, top, name="{}_grasp".format(r["name"]))
        body = core.make_feature_frame(rotor, st.cylinder_face(rotor, r["body_d"] / 2), name="{}_body".format(r["name"]))
        core.set_symmetry(rotor, "axisymmetric", frame=body)
        bore_name = "housing_{}_bore".format(r["name"].split("_")[0])
        core.make_feature_frame(housing, st.cylinder_face(housing, r["bore_d"] / 2, (r["x"], 0)), name=bore_name)
        tasks.append(core.make_task("insert", rotor, body.SubElement, housing, doc.getObject(bore_name).SubElement,
                                    name=task_name))
    core.make_grasp_frame(lid, st.plane_face(lid, LID_Z), name="lid_grasp")
    lid_bottom = core.make_feature_frame(lid, st.plane_face(lid, 0.0), name="lid_bottom")
    housing_top = core.make_feature_frame(housing, st.plane_face(housing, HOUSING["z"]), name="housing_top")
    place = core.make_task("place", lid, lid_bottom.SubElement, housing, housing_top.SubElement, name="place_lid")
    for t in tasks:
        core.set_precedence(t, place)
    doc.recompute()


def main():
    doc = FreeCAD.newDocument("compressor")
    annotate(doc, *build(doc))
    st.save_and_export(doc, __file__)


if "." not in __name__:  # run by freecadcmd (module name "generate") or python; not when imported as a package
    main()
