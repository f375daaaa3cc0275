"""The belt_drive sample, built parametrically: `freecadcmd cad_samples/belt_drive/generate.py`.

A belt-drive unit of 15 parts: a fixed base plate with two panels standing on it; a motor behind the
left panel, its shaft through the panel, and a pulley slid onto that shaft (the pulley carries the
hole); a flanged bearing in the right panel, a through-shaft slid into it from behind (its collar at
the bearing's rear face), a spacer and a pulley slid onto the shaft in front, and an end cap over the
bearing's rear end and the collar; an idler pin through the right panel from behind, and on it from
the front a flanged spacer, the idler pulley on that spacer, a washer, and a nut screwed onto the
pin's thread. The nut's thread is modelled at the minor diameter of M8 (6.647 mm), as thread holes
often are, so it overlaps the Ø8 pin. The y axis points from the front (pulleys) to the back
(motor); z is up. Writes belt_drive.FCStd and package/ next to this file (or into
$ARBENCH_SAMPLE_OUT). All dimensions in mm.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import sample_tools as st  # noqa: E402

import FreeCAD  # noqa: E402
import Part  # noqa: E402

from arbench_workbench import core  # noqa: E402

V = st.V
Y = V(0, 1, 0)
BASE = dict(x=400.0, y=200.0, z=10.0)
PANEL = dict(x=180.0, y=10.0, z=160.0)  # each panel, centred in x on its own frame, standing on the base
LEFT_X, RIGHT_X = -100.0, 100.0
MOTOR = dict(z=100.0, body_r=30.0, body_length=80.0, shaft_r=4.0, shaft_length=45.0, panel_hole_r=10.0)
MOTOR_PULLEY = dict(r=25.0, width=20.0, bore_r=4.025, front_y=-35.0)
BEARING = dict(x=RIGHT_X, z=110.0, flange_r=20.0, flange=5.0, body_r=11.0, body_length=25.0, bore_r=5.025,
               panel_hole_r=11.025)
SHAFT = dict(r=5.0, length=65.0, collar_r=8.0, collar=2.0, front_y=-45.0)
END_CAP = dict(r=15.0, bore_r=11.025, bore_depth=15.0, cavity_r=9.0, cavity_depth=5.0, wall=3.0)
SPACER = dict(r=8.0, length=8.0, bore_r=5.025)
DRIVE_PULLEY = dict(r=30.0, width=20.0, bore_r=5.025)
IDLER = dict(x=45.0, z=50.0, panel_hole_r=4.025)
PIN = dict(r=4.0, length=45.0, head_r=7.0, head=4.0)
IDLER_SPACER = dict(r=6.0, length=22.0, flange_r=10.0, flange=2.0, bore_r=4.025)
IDLER_PULLEY = dict(r=20.0, width=18.0, bore_r=6.025)
WASHER = dict(r=8.0, thickness=1.6, bore_r=4.2)
NUT = dict(r=6.5, thickness=6.5, bore_r=6.647 / 2, pitch=1.25)
CHAMFER = 0.5
STEEL = ("steel", 7850.0)
ALUMINIUM = ("aluminium", 2700.0)
PANEL_FRONT, PANEL_BACK = -PANEL["y"] / 2, PANEL["y"] / 2


def cyl(r, y0, y1, x=0.0, z=0.0):
    """A cylinder of radius r along y, from y0 to y1, with its axis through (x, z)."""
    return Part.makeCylinder(r, y1 - y0, V(x, y0, z), Y)


def ring(r_out, r_in, y0, y1):
    return cyl(r_out, y0, y1).cut(cyl(r_in, y0, y1)).removeSplitter()


def chamfer_y(shape, y, radius, size=CHAMFER):
    """shape with its circular edges of the given radius at y chamfered."""
    edges = [e for e in shape.Edges if isinstance(e.Curve, Part.Circle) and abs(e.Curve.Center.y - y) < 1e-9
             and abs(e.Curve.Radius - radius) < 1e-9]
    if not edges:
        raise RuntimeError("no circular edge of radius {} at y={}".format(radius, y))
    return shape.makeChamfer(size, edges)


def y_cylinder(obj, radius):
    """The cylindrical face of obj (part frame) with this radius and its axis along y."""
    def pred(f):
        s = f.Surface
        return isinstance(s, Part.Cylinder) and abs(s.Radius - radius) < 1e-9 and abs(abs(s.Axis.y) - 1) < 1e-9
    return st.face_name(obj, pred)


def y_plane(obj, y, normal_y, min_area=0.0):
    """The planar face of obj (part frame) at y whose outward normal is normal_y (+1 or -1) along y."""
    def pred(f):
        return (isinstance(f.Surface, Part.Plane) and abs(f.CenterOfMass.y - y) < 1e-6 and f.Area > min_area
                and abs(f.normalAt(0, 0).y - normal_y) < 1e-9)
    return st.face_name(obj, pred)


def build(doc):
    parts = {}

    def add(name, shape, position):
        parts[name] = st.add_part(doc, name, shape, position)

    add("base_plate", Part.makeBox(BASE["x"], BASE["y"], BASE["z"], V(-BASE["x"] / 2, -BASE["y"] / 2, 0)), (0, 0, 0))
    panel = Part.makeBox(PANEL["x"], PANEL["y"], PANEL["z"], V(-PANEL["x"] / 2, PANEL_FRONT, 0))
    left = panel.cut(cyl(MOTOR["panel_hole_r"], PANEL_FRONT, PANEL_BACK, 0, MOTOR["z"] - BASE["z"]))
    add("panel_left", left.removeSplitter(), (LEFT_X, 0, BASE["z"]))
    right = panel.cut(cyl(BEARING["panel_hole_r"], PANEL_FRONT, PANEL_BACK, 0, BEARING["z"] - BASE["z"]))
    right = right.cut(cyl(IDLER["panel_hole_r"], PANEL_FRONT, PANEL_BACK, IDLER["x"] - RIGHT_X, IDLER["z"] - BASE["z"]))
    add("panel_right", right.removeSplitter(), (RIGHT_X, 0, BASE["z"]))
    # motor: its frame on the front face of its body, which sits against the left panel's back face
    motor = cyl(MOTOR["body_r"], 0, MOTOR["body_length"]).fuse(cyl(MOTOR["shaft_r"], -MOTOR["shaft_length"], 0))
    motor = chamfer_y(motor.removeSplitter(), -MOTOR["shaft_length"], MOTOR["shaft_r"])
    add("motor", motor, (LEFT_X, PANEL_BACK, MOTOR["z"]))
    add("motor_pulley", ring(MOTOR_PULLEY["r"], MOTOR_PULLEY["bore_r"], 0, MOTOR_PULLEY["width"]),
        (LEFT_X, MOTOR_PULLEY["front_y"], MOTOR["z"]))
    # bearing: flange on the right panel's front face, body through the panel and out of its back
    b = BEARING
    bearing = cyl(b["flange_r"], 0, b["flange"]).fuse(cyl(b["body_r"], b["flange"], b["flange"] + b["body_length"]))
    bearing = bearing.cut(cyl(b["bore_r"], 0, b["flange"] + b["body_length"])).removeSplitter()
    bearing = chamfer_y(bearing, b["flange"] + b["body_length"], b["body_r"])
    bearing_front = PANEL_FRONT - b["flange"]
    add("bearing", bearing, (b["x"], bearing_front, b["z"]))
    bearing_rear = bearing_front + b["flange"] + b["body_length"]
    # shaft: from its front tip to the collar that sits on the bearing's rear face
    s = SHAFT
    shaft = cyl(s["r"], 0, s["length"]).fuse(cyl(s["collar_r"], s["length"], s["length"] + s["collar"]))
    shaft = chamfer_y(shaft.removeSplitter(), 0, s["r"])
    add("shaft", shaft, (b["x"], bearing_rear - s["length"], b["z"]))
    c = END_CAP
    cap_length = c["bore_depth"] + c["cavity_depth"] + c["wall"]
    cap = cyl(c["r"], 0, cap_length).cut(cyl(c["bore_r"], 0, c["bore_depth"]))
    cap = cap.cut(cyl(c["cavity_r"], c["bore_depth"], c["bore_depth"] + c["cavity_depth"])).removeSplitter()
    add("end_cap", cap, (b["x"], PANEL_BACK, b["z"]))
    spacer_front = bearing_front - SPACER["length"]
    add("shaft_spacer", ring(SPACER["r"], SPACER["bore_r"], 0, SPACER["length"]), (b["x"], spacer_front, b["z"]))
    add("drive_pulley", ring(DRIVE_PULLEY["r"], DRIVE_PULLEY["bore_r"], 0, DRIVE_PULLEY["width"]),
        (b["x"], spacer_front - DRIVE_PULLEY["width"], b["z"]))
    # idler: the pin's frame on its head's front face, against the right panel's back face
    p = PIN
    pin = cyl(p["head_r"], 0, p["head"]).fuse(cyl(p["r"], -p["length"], 0)).removeSplitter()
    add("idler_pin", chamfer_y(pin, -p["length"], p["r"]), (IDLER["x"], PANEL_BACK, IDLER["z"]))
    i = IDLER_SPACER
    idler_spacer = cyl(i["r"], 0, i["length"]).fuse(cyl(i["flange_r"], i["length"], i["length"] + i["flange"]))
    idler_spacer = idler_spacer.cut(cyl(i["bore_r"], 0, i["length"] + i["flange"])).removeSplitter()
    idler_spacer_front = PANEL_FRONT - i["flange"] - i["length"]
    add("idler_spacer", chamfer_y(idler_spacer, 0, i["r"]), (IDLER["x"], idler_spacer_front, IDLER["z"]))
    gap = (i["length"] - IDLER_PULLEY["width"]) / 2  # the pulley runs free between the flange and the washer
    add("idler_pulley", ring(IDLER_PULLEY["r"], IDLER_PULLEY["bore_r"], 0, IDLER_PULLEY["width"]),
        (IDLER["x"], idler_spacer_front + gap, IDLER["z"]))
    washer_front = idler_spacer_front - WASHER["thickness"]
    add("washer", ring(WASHER["r"], WASHER["bore_r"], 0, WASHER["thickness"]), (IDLER["x"], washer_front, IDLER["z"]))
    add("nut", ring(NUT["r"], NUT["bore_r"], 0, NUT["thickness"]),
        (IDLER["x"], washer_front - NUT["thickness"], IDLER["z"]))
    doc.recompute()
    return parts


def annotate(doc, parts):
    for name, part in parts.items():
        material = ALUMINIUM if name.startswith(("base", "panel", "end_cap")) else STEEL
        core.make_part_frame(part, fixed=name == "base_plate", material=material[0], density=material[1])

    def frame(part, sub, name):
        return core.make_feature_frame(parts[part], sub, name=name).SubElement

    def grasp(part, sub):
        core.make_grasp_frame(parts[part], sub, name="{}_grasp".format(part))

    base_top = frame("base_plate", st.plane_face(parts["base_plate"], BASE["z"], min_area=1.0), "base_plate_top")
    for side in ("panel_left", "panel_right"):
        grasp(side, st.plane_face(parts[side], PANEL["z"]))
        bottom = frame(side, st.plane_face(parts[side], 0.0), "{}_bottom".format(side))
        core.make_task("place", parts[side], bottom, parts["base_plate"], base_top, name="place_{}".format(side))
    grasp("motor", y_plane(parts["motor"], MOTOR["body_length"], 1))
    motor_front = frame("motor", y_plane(parts["motor"], 0.0, -1), "motor_front")
    panel_back = frame("panel_left", y_plane(parts["panel_left"], PANEL_BACK, 1), "panel_left_back")
    core.make_task("place", parts["motor"], motor_front, parts["panel_left"], panel_back, name="place_motor")
    motor_shaft = frame("motor", y_cylinder(parts["motor"], MOTOR["shaft_r"]), "motor_shaft")
    front_faces = {name: y_plane(parts[name], 0.0, -1) for name in
                   ("motor_pulley", "bearing", "shaft_spacer", "drive_pulley", "idler_spacer", "idler_pulley", "washer",
                    "nut")}
    for name, sub in front_faces.items():
        grasp(name, sub)
    bore = frame("motor_pulley", y_cylinder(parts["motor_pulley"], MOTOR_PULLEY["bore_r"]), "motor_pulley_bore")
    core.make_task("insert", parts["motor_pulley"], bore, parts["motor"], motor_shaft, name="insert_motor_pulley")

    body = frame("bearing", y_cylinder(parts["bearing"], BEARING["body_r"]), "bearing_body")
    seat = frame("panel_right", y_cylinder(parts["panel_right"], BEARING["panel_hole_r"]), "panel_right_bearing_hole")
    core.make_task("insert", parts["bearing"], body, parts["panel_right"], seat, name="insert_bearing")
    grasp("shaft", y_plane(parts["shaft"], SHAFT["length"] + SHAFT["collar"], 1))
    shaft = frame("shaft", y_cylinder(parts["shaft"], SHAFT["r"]), "shaft_body")
    bearing_bore = frame("bearing", y_cylinder(parts["bearing"], BEARING["bore_r"]), "bearing_bore")
    core.make_task("insert", parts["shaft"], shaft, parts["bearing"], bearing_bore, name="insert_shaft")
    cap_length = END_CAP["bore_depth"] + END_CAP["cavity_depth"] + END_CAP["wall"]
    grasp("end_cap", y_plane(parts["end_cap"], cap_length, 1))
    cap_bore = frame("end_cap", y_cylinder(parts["end_cap"], END_CAP["bore_r"]), "end_cap_bore")
    core.make_task("insert", parts["end_cap"], cap_bore, parts["bearing"], body, name="insert_end_cap")
    for name, radius in (("shaft_spacer", SPACER["bore_r"]), ("drive_pulley", DRIVE_PULLEY["bore_r"])):
        hole = frame(name, y_cylinder(parts[name], radius), "{}_bore".format(name))
        core.make_task("insert", parts[name], hole, parts["shaft"], shaft, name="insert_{}".format(name))

    grasp("idler_pin", y_plane(parts["idler_pin"], PIN["head"], 1))
    pin = frame("idler_pin", y_cylinder(parts["idler_pin"], PIN["r"]), "idler_pin_shank")
    pin_hole = frame("panel_right", y_cylinder(parts["panel_right"], IDLER["panel_hole_r"]), "panel_right_pin_hole")
    core.make_task("insert", parts["idler_pin"], pin, parts["panel_right"], pin_hole, name="insert_idler_pin")
    spacer_bore = frame("idler_spacer", y_cylinder(parts["idler_spacer"], IDLER_SPACER["bore_r"]), "idler_spacer_bore")
    core.make_task("insert", parts["idler_spacer"], spacer_bore, parts["idler_pin"], pin, name="insert_idler_spacer")
    spacer_tube = frame("idler_spacer", y_cylinder(parts["idler_spacer"], IDLER_SPACER["r"]), "idler_spacer_tube")
    pulley_bore = frame("idler_pulley", y_cylinder(parts["idler_pulley"], IDLER_PULLEY["bore_r"]), "idler_pulley_bore")
    core.make_task("insert", parts["idler_pulley"], pulley_bore, parts["idler_spacer"], spacer_tube,
                   name="insert_idler_pulley")
    washer_bore = frame("washer", y_cylinder(parts["washer"], WASHER["bore_r"]), "washer_bore")
    core.make_task("insert", parts["washer"], washer_bore, parts["idler_pin"], pin, name="insert_washer")
    nut_thread = core.make_feature_frame(parts["nut"], y_cylinder(parts["nut"], NUT["bore_r"]), name="nut_thread")
    core.set_symmetry(parts["nut"], "axisymmetric", frame=nut_thread)  # where it stops turning is the seat's, not the CAD's
    core.make_task("screw", parts["nut"], nut_thread.SubElement, parts["idler_pin"], pin, name="screw_nut",
                   pitch=NUT["pitch"])
    doc.recompute()


def main():
    doc = FreeCAD.newDocument("belt_drive")
    annotate(doc, build(doc))
    st.save_and_export(doc, __file__)


if "." not in __name__:  # run by freecadcmd (module name "generate") or python; not when imported as a package
    main()
