"""Helpers shared by the sample generators (run by FreeCAD headless: `freecadcmd cad_samples/<name>/generate.py`)."""
from __future__ import annotations

import os
import sys

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_loaded = sys.modules.get("arbench_workbench")  # a copy in FreeCAD's Mod folder, registered by its Init.py
if _loaded is not None and not os.path.abspath(getattr(_loaded, "__file__", "") or "").startswith(REPO_ROOT + os.sep):
    for _name in [n for n in sys.modules if n == "arbench_workbench" or n.startswith("arbench_workbench.")]:
        del sys.modules[_name]
if REPO_ROOT in sys.path:
    sys.path.remove(REPO_ROOT)
sys.path.insert(0, REPO_ROOT)

import FreeCAD  # noqa: E402
import Part  # noqa: E402

V = FreeCAD.Vector


def add_part(doc, name: str, shape, position=(0.0, 0.0, 0.0)):
    """A Part::Feature holding `shape` (built in its own part frame) placed at `position` (mm)."""
    obj = doc.addObject("Part::Feature", name)
    obj.Label = name
    obj.Shape = shape
    obj.Placement = FreeCAD.Placement(V(*position), FreeCAD.Rotation())
    return obj


def face_name(obj, predicate) -> str:
    """The name of the one face of obj's shape (in its part frame) for which predicate(face) holds."""
    shape = obj.Shape.copy()
    shape.Placement = FreeCAD.Placement()
    hits = ["Face{}".format(i + 1) for i, f in enumerate(shape.Faces) if predicate(f)]
    if len(hits) != 1:
        raise RuntimeError("{}: expected one matching face, found {}".format(obj.Name, hits))
    return hits[0]


def cylinder_face(obj, radius: float, center_xy=(0.0, 0.0)):
    def pred(f):
        s = f.Surface
        return (isinstance(s, Part.Cylinder) and abs(s.Radius - radius) < 1e-9
                and abs(s.Center.x - center_xy[0]) < 1e-6 and abs(s.Center.y - center_xy[1]) < 1e-6)
    return face_name(obj, pred)


def plane_face(obj, z: float, normal_z: float = 1.0, min_area: float = 0.0):
    def pred(f):
        return (isinstance(f.Surface, Part.Plane) and abs(f.CenterOfMass.z - z) < 1e-6 and f.Area > min_area
                and abs(abs(f.normalAt(0, 0).z) - 1) < 1e-9)
    return face_name(obj, pred)


def chamfer_circle(shape, z: float, radius: float, size: float):
    """shape with the circular edges of the given radius at height z chamfered by `size`."""
    edges = [e for e in shape.Edges if isinstance(e.Curve, Part.Circle) and abs(e.Curve.Center.z - z) < 1e-9
             and abs(e.Curve.Radius - radius) < 1e-9]
    if not edges:
        raise RuntimeError("no circular edge of radius {} at z={}".format(radius, z))
    return shape.makeChamfer(size, edges)


def out_dir(default_file: str) -> str:
    """Where the generator writes: ARBENCH_SAMPLE_OUT, else the generator's own folder."""
    return os.environ.get("ARBENCH_SAMPLE_OUT") or os.path.dirname(os.path.abspath(default_file))


def export_saved(model_path: str, package_dir: str) -> dict:
    """Export the package from the saved model, exactly as `arbench export` would (a fresh load of the file
    gives the same meshes every time; a shape still in memory may differ in its last float bits)."""
    from arbench_workbench import core

    doc = FreeCAD.openDocument(model_path)
    try:
        content = core.export_package(doc, package_dir)
    finally:
        FreeCAD.closeDocument(doc.Name)
    print("exported {} parts, {} frames, {} tasks to {}".format(
        len(content["parts"]), len(content["frames"]), len(content["tasks"]), package_dir))
    return content


def save_and_export(doc, generator_file: str) -> None:
    """Validate `doc`, save it as <name>.FCStd where the generator writes, and export its package from
    the saved file (unless ARBENCH_SAMPLE_NO_EXPORT is set)."""
    from arbench_workbench import core

    for problem in core.validate(doc):
        print(problem)
    out = out_dir(generator_file)
    path = os.path.join(out, doc.Name + ".FCStd")
    if os.path.exists(path):  # else FreeCAD keeps the old file as a .FCStd1 backup
        os.remove(path)
    doc.saveAs(path)
    FreeCAD.closeDocument(doc.Name)
    if not os.environ.get("ARBENCH_SAMPLE_NO_EXPORT"):
        export_saved(path, os.path.join(out, "package"))
