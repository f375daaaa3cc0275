"""Test assemblies the way CAD tools write them: parts in `App::Part` containers, with links and a link array.

Used in the test process (FreeCAD imported) and by `freecadcmd` to write STEP files through FreeCAD's own
exporter (`python -m`-free: `freecadcmd -c "exec(open(THIS).read())"` with ARBENCH_STEP_OUT and
ARBENCH_STEP_SCHEME set; the scheme must be chosen before Part is first imported).

The bolted plates (mm): a base PLATE 120x60x10 and a BRACKET flange 120x60x8 on it, each with two
clearance holes Ø8.4 at x = 30 and 90; two M8 BOLTs (shank Ø7.9, head Ø13) through a WASHER on top,
the bracket, the plate and a WASHER below, held by a NUT (thread Ø8.0). The second bolt is an `App::Link`
to the first, the second nut a link to the first, and the four washers one link array.
"""
from __future__ import annotations

import math
import os

BOLT_X = (30.0, 90.0)
HOLE_D, SHANK_D, THREAD_D = 8.4, 7.9, 8.0
PLATE_T, BRACKET_T, WASHER_T, NUT_T = 10.0, 8.0, 1.6, 6.5
HEAD_D, HEAD_T, SHANK_L = 13.0, 5.5, 30.0
WASHER_OD = 16.0
TOP = PLATE_T + BRACKET_T + WASHER_T  # z of the bolt heads' undersides
# the part names an import must give, and where each part frame is (mm)
EXPECTED_PARTS = {
    "PLATE": (0, 0, 0), "BRACKET": (0, 0, PLATE_T),
    "BOLT": (30, 30, TOP), "BOLT_2": (90, 30, TOP),
    "NUT": (30, 30, -WASHER_T - NUT_T), "NUT_2": (90, 30, -WASHER_T - NUT_T),
    "WASHER": (30, 30, PLATE_T + BRACKET_T), "WASHER_2": (90, 30, PLATE_T + BRACKET_T),
    "WASHER_3": (30, 30, -WASHER_T), "WASHER_4": (90, 30, -WASHER_T),
}


def cylinder(radius, height, base, split: bool):
    """A cylinder; split: made of two half cylinders, so its side is two faces, as some STEP writers write it."""
    import FreeCAD
    import Part

    if not split:
        return Part.makeCylinder(radius, height, base)
    z = FreeCAD.Vector(0, 0, 1)
    half = Part.makeCylinder(radius, height, base, z, 180)
    other = half.copy()
    other.rotate(base, z, 180)
    return half.fuse(other)


def _tidy(shape, split: bool):
    return shape if split else shape.removeSplitter()


def _holed(box, scale: float, thickness: float, split: bool = False):
    """box with the two clearance holes through it."""
    import FreeCAD

    for x in BOLT_X:
        box = box.cut(cylinder(HOLE_D / 2 * scale, thickness * scale, FreeCAD.Vector(x * scale, 30 * scale, 0), split))
    return _tidy(box, split)


def _product(doc, name, shape, position, nurbs, parent=None):
    """An App::Part named after the product, holding one solid labelled SOLID (as CAD exporters write it)."""
    import FreeCAD

    container = doc.addObject("App::Part", name)
    container.Label = name
    solid = doc.addObject("Part::Feature", "SOLID")
    solid.Label = "SOLID"
    solid.Shape = shape.toNurbs() if nurbs else shape
    container.addObject(solid)
    container.Placement = FreeCAD.Placement(FreeCAD.Vector(*position), FreeCAD.Rotation())
    if parent is not None:
        parent.addObject(container)
    return container


def _link(doc, name, target, position, parent):
    import FreeCAD

    link = doc.addObject("App::Link", name)
    link.LinkedObject = target
    link.Placement = FreeCAD.Placement(FreeCAD.Vector(*position), FreeCAD.Rotation())
    parent.addObject(link)
    return link


def build_bolted(doc, *, nurbs: bool = False, split: bool = False, scale: float = 1.0):
    """The bolted plates in `doc`; returns the top container. nurbs: every surface a B-spline; split: the bolts'
    shanks and the plates' holes in two halves; scale multiplies every length (a mis-scaled model)."""
    import FreeCAD
    import Part

    V = FreeCAD.Vector
    s = scale
    asm = doc.addObject("App::Part", "ASSEMBLY")
    asm.Label = "ASSEMBLY"
    plate = _holed(Part.makeBox(120 * s, 60 * s, PLATE_T * s), s, PLATE_T, split)
    _product(doc, "PLATE", plate, (0, 0, 0), nurbs, asm)
    bracket = _holed(Part.makeBox(120 * s, 60 * s, BRACKET_T * s), s, BRACKET_T)
    bracket = bracket.fuse(Part.makeBox(120 * s, 8 * s, 40 * s, V(0, 52 * s, 0))).removeSplitter()
    _product(doc, "BRACKET", bracket, (0, 0, PLATE_T * s), nurbs, asm)
    bolt = cylinder(SHANK_D / 2 * s, SHANK_L * s, V(0, 0, -SHANK_L * s), split)
    bolt = _tidy(bolt.fuse(Part.makeCylinder(HEAD_D / 2 * s, HEAD_T * s)), split)
    bolt1 = _product(doc, "BOLT", bolt, (BOLT_X[0] * s, 30 * s, TOP * s), nurbs, asm)
    _link(doc, "BOLT_LINK", bolt1, (BOLT_X[1] * s, 30 * s, TOP * s), asm)
    nut = Part.makePolygon([V(HEAD_D / 2 * s * math.cos(math.radians(60 * i)), HEAD_D / 2 * s * math.sin(math.radians(60 * i)),
                              0) for i in range(7)])
    nut = Part.Face(nut).extrude(V(0, 0, NUT_T * s)).cut(Part.makeCylinder(THREAD_D / 2 * s, NUT_T * s)).removeSplitter()
    nut_z = (-WASHER_T - NUT_T) * s
    nut1 = _product(doc, "NUT", nut, (BOLT_X[0] * s, 30 * s, nut_z), nurbs, asm)
    _link(doc, "NUT_LINK", nut1, (BOLT_X[1] * s, 30 * s, nut_z), asm)
    washer = Part.makeCylinder(WASHER_OD / 2 * s, WASHER_T * s).cut(Part.makeCylinder(HOLE_D / 2 * s, WASHER_T * s))
    source = _product(doc, "WASHER", washer, (0, 0, 0), nurbs)  # the array's source, outside the assembly, hidden
    source.Visibility = False
    array = doc.addObject("App::Link", "WASHERS")
    array.LinkedObject = source
    array.ElementCount = 4
    doc.recompute()
    for element, (x, z) in zip(array.ElementList, [(BOLT_X[0], PLATE_T + BRACKET_T), (BOLT_X[1], PLATE_T + BRACKET_T),
                                                   (BOLT_X[0], -WASHER_T), (BOLT_X[1], -WASHER_T)]):
        element.Placement = FreeCAD.Placement(V(x * s, 30 * s, z * s), FreeCAD.Rotation())
    asm.addObject(array)
    doc.recompute()
    return asm


def wrap_sample(source_doc, doc):
    """A sample's parts, each as a product container (its name) holding one SOLID, under one ASSEMBLY."""
    from arbench_workbench.core import parts as part_tree

    asm = doc.addObject("App::Part", "ASSEMBLY")
    for part in part_tree.assembly_parts(source_doc):
        pl = part_tree.global_placement(part)
        c = _product(doc, part.Label, part_tree.local_shape(part), (0, 0, 0), False, asm)
        c.Placement = pl
    doc.recompute()
    return asm


def write_step_files(out_dir: str, samples_dir: str) -> list:
    """bolted.step, bolted_nurbs.step, bolted_inch.step and one per sample, with the scheme preset by the caller."""
    import FreeCAD
    import Import

    written = []
    for name, kwargs in (("bolted", {}), ("bolted_nurbs", {"nurbs": True, "split": True}), ("bolted_x25.4", {"scale": 25.4})):
        doc = FreeCAD.newDocument("b")
        asm = build_bolted(doc, **kwargs)
        path = os.path.join(out_dir, name + ".step")
        Import.export([asm], path)
        written.append(path)
        FreeCAD.closeDocument(doc.Name)
    for sample in ("compressor", "peg_board"):
        src = FreeCAD.openDocument(os.path.join(samples_dir, sample, sample + ".FCStd"))
        doc = FreeCAD.newDocument("s")
        asm = wrap_sample(src, doc)
        path = os.path.join(out_dir, sample + ".stp")
        Import.export([asm], path)
        written.append(path)
        FreeCAD.closeDocument(doc.Name)
        FreeCAD.closeDocument(src.Name)
    return written


def _main() -> None:
    import sys

    import FreeCAD

    FreeCAD.ParamGet("User parameter:BaseApp/Preferences/Mod/Part/STEP").SetString(
        "Scheme", os.environ.get("ARBENCH_STEP_SCHEME", "AP214IS"))
    repo = os.environ["ARBENCH_REPO"]
    sys.path.insert(0, repo)
    for p in write_step_files(os.environ["ARBENCH_STEP_OUT"], os.path.join(repo, "cad_samples")):
        print("wrote", p)


if os.environ.get("ARBENCH_STEP_OUT") and __name__ in ("__main__", "cad_models"):
    _main()
