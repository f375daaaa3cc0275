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


ISOMETRIC = (0.742906, 0.307722, 0.594473, 1.22747)  # FreeCAD's isometric view: Coin axis and angle (rad)


def gui_document_xml(doc) -> str:
    """A GuiDocument.xml that shows every object and looks at the model isometrically.

    FreeCAD 0.20 writes none when it saves headless, and then opens every object hidden."""
    import math

    box = None
    for o in doc.Objects:
        shape = getattr(o, "Shape", None)
        if shape is not None and not shape.isNull() and shape.Solids:
            box = shape.BoundBox if box is None else box.united(shape.BoundBox)
    c = box.Center
    size = box.DiagonalLength
    d = size * 2.0
    view = FreeCAD.Vector(1, -1, 1) * (1 / math.sqrt(3))  # where the isometric camera stands, seen from the model
    pos = c + view * d
    camera = ("OrthographicCamera {&#10;  viewportMapping ADJUST_CAMERA&#10;  position %.6g %.6g %.6g&#10;"
              "  orientation %g %g %g %g&#10;  nearDistance %.6g&#10;  farDistance %.6g&#10;  aspectRatio 1&#10;"
              "  focalDistance %.6g&#10;  height %.6g&#10;&#10;}&#10;") % (
        pos.x, pos.y, pos.z, *ISOMETRIC, d - size, d + size, d, size * 0.7)
    providers = "".join(
        '        <ViewProvider name="{}" expanded="0">\n            <Properties Count="1" TransientCount="0">\n'
        '                <Property name="Visibility" type="App::PropertyBool" status="1">\n'
        '                    <Bool value="true"/>\n                </Property>\n            </Properties>\n'
        '        </ViewProvider>\n'.format(o.Name) for o in doc.Objects)
    return ("<?xml version='1.0' encoding='utf-8'?>\n<Document SchemaVersion=\"1\" HasExpansion=\"1\">\n"
            "    <Expand />\n    <ViewProviderData Count=\"{}\">\n{}    </ViewProviderData>\n"
            "    <Camera settings=\"{}\"/>\n</Document>\n").format(len(doc.Objects), providers, camera)


def add_gui_document(path: str, xml: str) -> None:
    """Put GuiDocument.xml into a saved .FCStd (a temporary copy renamed over it)."""
    import zipfile

    tmp = path + ".tmp"
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            if info.filename != "GuiDocument.xml":
                dst.writestr(info, src.read(info.filename))
        info = zipfile.ZipInfo("GuiDocument.xml", date_time=src.getinfo("Document.xml").date_time)
        info.compress_type = zipfile.ZIP_DEFLATED
        dst.writestr(info, xml)
    os.replace(tmp, path)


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
    xml = gui_document_xml(doc)
    FreeCAD.closeDocument(doc.Name)
    add_gui_document(path, xml)
    if not os.environ.get("ARBENCH_SAMPLE_NO_EXPORT"):
        export_saved(path, os.path.join(out, "package"))
