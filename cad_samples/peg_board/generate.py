"""The peg_board sample, built parametrically: `freecadcmd cad_samples/peg_board/generate.py`.

A fixed plate with four blind round holes of different diameters and clearances (0.02 to 0.5 mm), a
chamfered peg in each, and one M8x1.25 screw in a threaded hole. The threaded hole is modelled at its
nominal diameter (a cosmetic thread, as CAD models usually have it) and the shank at 7.90 mm, the
major diameter of a real M8 bolt thread; the pitch is set on the Screw task. Writes peg_board.FCStd
and package/ next to this file (or into $ARBENCH_SAMPLE_OUT). All dimensions in mm.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import sample_tools as st  # noqa: E402

import FreeCAD  # noqa: E402
import Part  # noqa: E402

from arbench_workbench import core  # noqa: E402

V = st.V
PLATE = dict(x=200.0, y=120.0, z=20.0)
HOLE_DEPTH = 15.0
PEG_LENGTH = 30.0
PEG_CHAMFER = 0.5
# name, x position, peg diameter, hole diameter
PEGS = (("peg_6", -70.0, 6.00, 6.02), ("peg_10", -35.0, 10.00, 10.05), ("peg_16", 0.0, 16.00, 16.10),
        ("peg_20", 35.0, 20.00, 20.50))
SCREW = dict(name="screw_m8", x=70.0, shank_d=7.90, hole_d=8.00, shank_length=16.0, hole_depth=18.0,
             head_d=13.0, head_length=5.3, pitch=1.25)
ALUMINIUM = ("aluminium", 2700.0)
STEEL = ("steel", 7850.0)


def build(doc):
    shape = Part.makeBox(PLATE["x"], PLATE["y"], PLATE["z"], V(-PLATE["x"] / 2, -PLATE["y"] / 2, 0))
    for _, x, _, hole_d in PEGS:
        shape = shape.cut(Part.makeCylinder(hole_d / 2, HOLE_DEPTH + 1.0, V(x, 0, PLATE["z"] - HOLE_DEPTH)))
    shape = shape.cut(Part.makeCylinder(SCREW["hole_d"] / 2, SCREW["hole_depth"] + 1.0,
                                        V(SCREW["x"], 0, PLATE["z"] - SCREW["hole_depth"])))
    plate = st.add_part(doc, "plate", shape.removeSplitter())
    pegs = {}
    for name, x, peg_d, _ in PEGS:
        peg = st.chamfer_circle(Part.makeCylinder(peg_d / 2, PEG_LENGTH), 0.0, peg_d / 2, PEG_CHAMFER)
        pegs[name] = st.add_part(doc, name, peg, (x, 0, PLATE["z"] - HOLE_DEPTH))
    shank = Part.makeCylinder(SCREW["shank_d"] / 2, SCREW["shank_length"])
    head = Part.makeCylinder(SCREW["head_d"] / 2, SCREW["head_length"], V(0, 0, SCREW["shank_length"]))
    screw = st.add_part(doc, SCREW["name"], shank.fuse(head).removeSplitter(),
                        (SCREW["x"], 0, PLATE["z"] - SCREW["shank_length"]))
    doc.recompute()
    return plate, pegs, screw


def annotate(doc, plate, pegs, screw):
    core.make_part_frame(plate, fixed=True, material=ALUMINIUM[0], density=ALUMINIUM[1])
    for name, x, peg_d, hole_d in PEGS:
        peg = pegs[name]
        core.make_part_frame(peg, material=STEEL[0], density=STEEL[1])
        core.make_grasp_frame(peg, st.plane_face(peg, PEG_LENGTH), name="{}_grasp".format(name))
        body = core.make_feature_frame(peg, st.cylinder_face(peg, peg_d / 2), name="{}_body".format(name))
        core.set_symmetry(peg, "axisymmetric", frame=body)
        hole = core.make_feature_frame(plate, st.cylinder_face(plate, hole_d / 2, (x, 0)), name="plate_{}_hole".format(name))
        core.make_task("insert", peg, body.SubElement, plate, hole.SubElement, name="insert_{}".format(name))
    core.make_part_frame(screw, material=STEEL[0], density=STEEL[1])
    core.make_grasp_frame(screw, st.plane_face(screw, SCREW["shank_length"] + SCREW["head_length"]),
                          name="screw_m8_grasp")
    shank = core.make_feature_frame(screw, st.cylinder_face(screw, SCREW["shank_d"] / 2), name="screw_m8_shank")
    core.set_symmetry(screw, "axisymmetric", frame=shank)  # where it stops turning is the seat's, not the CAD's
    thread = core.make_feature_frame(plate, st.cylinder_face(plate, SCREW["hole_d"] / 2, (SCREW["x"], 0)),
                                     name="plate_thread_m8")
    core.make_task("screw", screw, shank.SubElement, plate, thread.SubElement, name="screw_m8_in", pitch=SCREW["pitch"])
    doc.recompute()


def main():
    doc = FreeCAD.newDocument("peg_board")
    annotate(doc, *build(doc))
    st.save_and_export(doc, __file__)


if "." not in __name__:  # run by freecadcmd (module name "generate") or python; not when imported as a package
    main()
