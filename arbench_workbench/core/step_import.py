"""Import a STEP assembly headless: settings that do not crash FreeCAD 0.20, parts named after STEP products,
and a summary of the units and of a scale that looks wrong.

FreeCAD 0.20 segfaults in a headless `Import.insert` with link groups on; with them off the solids land in
`App::Part` containers, one per STEP product instance, with the shapes labelled after their representation
("SOLID", "SOLID001"...). A part takes its own label when that names something, else its product's (the
container's), without FreeCAD's numeric suffix; repeated names get `_2`, `_3`.
"""
from __future__ import annotations

import contextlib
import math
import os
import re

import FreeCAD

from arbench_workbench.core import parts as part_tree
from arbench_workbench.core.errors import AnnotationError

IMPORT_PREFERENCES = "User parameter:BaseApp/Preferences/Mod/Import"
SAFE_SETTINGS = {"UseLinkGroup": False, "ReadShapeCompoundMode": False, "ImportHiddenObject": True}
STEP_SUFFIXES = (".step", ".stp")
GENERIC_LABEL = re.compile(r"^(solid|body|shape|part|part__feature|compound|brep|open cascade step translator.*|"
                           r"unnamed|noname|)$", re.IGNORECASE)
NAME_PATTERN = re.compile(r"^[A-Za-z_][A-Za-z0-9_.\-]*$")
LENGTH_UNITS = (  # (regex on the STEP text, unit name, mm per unit)
    (re.compile(r"CONVERSION_BASED_UNIT\s*\(\s*'INCH'", re.IGNORECASE), "inch", 25.4),
    (re.compile(r"CONVERSION_BASED_UNIT\s*\(\s*'FOOT'", re.IGNORECASE), "foot", 304.8),
    (re.compile(r"SI_UNIT\s*\(\s*\.MILLI\.\s*,\s*\.METRE\.", re.IGNORECASE), "mm", 1.0),
    (re.compile(r"SI_UNIT\s*\(\s*\.CENTI\.\s*,\s*\.METRE\.", re.IGNORECASE), "cm", 10.0),
    (re.compile(r"SI_UNIT\s*\(\s*\$\s*,\s*\.METRE\.", re.IGNORECASE), "m", 1000.0),
)
PLAUSIBLE_EXTENT_MM = (5.0, 3000.0)  # a robot cell's assemblies: a few mm to a few m across
PLAUSIBLE_SMALLEST_HOLE_MM = (0.5, 100.0)  # the smallest peg or hole of an assembly
SCALE_FACTORS = ((25.4, "an inch model read as mm?"), (1000.0, "a model in m read as mm?"),
                 (1 / 25.4, "a mm model read as inches?"), (1 / 1000.0, "a mm model read as m?"))


def is_step(path: str) -> bool:
    return str(path).lower().endswith(STEP_SUFFIXES)


@contextlib.contextmanager
def _import_settings(settings: dict):
    """The import preferences set for one import and restored afterwards (they persist in user.cfg)."""
    group = FreeCAD.ParamGet(IMPORT_PREFERENCES)
    had = {key: (key in group.GetBools(), group.GetBool(key, True)) for key in settings}
    for key, value in settings.items():
        group.SetBool(key, value)
    try:
        yield
    finally:
        for key, (present, value) in had.items():
            if present:
                group.SetBool(key, value)
            else:
                group.RemBool(key)


def import_step(path: str, *, doc_name: str = "") -> object:
    """A new document holding the STEP file's assembly, with its parts named after their products."""
    if not os.path.isfile(path):
        raise AnnotationError("STEP file '{}' does not exist".format(path))
    import Import

    name = doc_name or re.sub(r"[^A-Za-z0-9_]", "_", os.path.splitext(os.path.basename(path))[0]) or "step"
    doc = FreeCAD.newDocument(name)
    try:
        with _import_settings(SAFE_SETTINGS):
            Import.insert(path, doc.Name)
        doc.recompute()
        if not part_tree.assembly_parts(doc):
            raise AnnotationError("STEP file '{}' holds no solids".format(path))
        name_parts(doc)
    except Exception:
        FreeCAD.closeDocument(doc.Name)
        raise
    return doc


def _without_suffix(label: str, labels: set) -> str:
    """FreeCAD's uniquifying suffix removed: 'BOLT001' -> 'BOLT' when 'BOLT' is another object's label."""
    m = re.match(r"^(.*?)(\d{3,})$", label)
    return m.group(1) if m and m.group(1) in labels else label


def _clean(name: str) -> str:
    name = re.sub(r"[^A-Za-z0-9_.\-]+", "_", name.strip()).strip("_") or "part"
    return name if NAME_PATTERN.match(name) else "_" + name


def product_name(part, labels: set) -> str:
    """The part's own label, or its nearest named container's (its STEP product) when its own is generic."""
    obj = part
    while obj is not None:
        label = _without_suffix(obj.Label, labels)
        if not GENERIC_LABEL.match(label):
            return _clean(label)
        obj = part_tree.structural_parent(obj)
    return _clean(part.Label)


def name_parts(doc) -> dict:
    """Label every part after its product, unique with _2, _3; returns {object name: part name}."""
    labels = {o.Label for o in doc.Objects}
    parts = part_tree.assembly_parts(doc)
    wanted = [product_name(p, labels) for p in parts]
    taken = set()
    names = {}
    for part, base in zip(parts, wanted):
        name, n = base, 1
        while name in taken:
            n += 1
            name = "{}_{}".format(base, n)
        taken.add(name)
        names[part.Name] = name
    part_objects = {p.Name for p in parts}
    for obj in doc.Objects:  # free the names for the parts: a container keeps its product name plus "_group"
        if obj.Name not in part_objects and obj.Label in taken:
            obj.Label = obj.Label + "_group"
    for part in parts:
        part.Label = names[part.Name]
    return names


def file_length_unit(path: str) -> tuple:
    """(unit name, mm per unit) that the STEP file declares for lengths, or ("unknown", None)."""
    with open(path, "r", errors="replace") as f:
        text = f.read()
    for pattern, unit, mm in LENGTH_UNITS:
        if pattern.search(text):
            return unit, mm
    return "unknown", None


def _smallest_cylinder(shape) -> float:
    from arbench_workbench.core import geometry

    radii = [fit.radius for fit in (geometry.axial_fit(f) for f in shape.Faces) if fit is not None and fit.radius]
    return 2 * min(radii) if radii else math.nan


def scale_summary(doc, path: str = "") -> dict:
    """The model's size, the file's unit, and whether the model looks mis-scaled (with the factor it is off by)."""
    parts = part_tree.assembly_parts(doc)
    box = None
    smallest = math.nan
    for part in parts:
        shape = part_tree.global_shape(part)
        box = shape.BoundBox if box is None else box.united(shape.BoundBox)
        d = _smallest_cylinder(shape)
        if not math.isnan(d) and (math.isnan(smallest) or d < smallest):
            smallest = d
    extent = max(box.XLength, box.YLength, box.ZLength) if box is not None else 0.0
    unit, _ = file_length_unit(path) if path and is_step(path) else ("FreeCAD document (mm)", 1.0)
    out = {"file_unit": unit, "extent_mm": extent, "smallest_cylinder_mm": None if math.isnan(smallest) else smallest,
           "parts": len(parts), "suspect_factor": None, "warning": ""}
    if _plausible(extent, smallest):
        return out
    for factor, why in SCALE_FACTORS:
        if _plausible(extent / factor, smallest / factor):
            out["suspect_factor"] = factor
            out["warning"] = ("the model is {:.0f} mm across and its smallest peg or hole is {:.1f} mm: it looks {:g}x too "
                              "{} ({})".format(extent, smallest, factor if factor > 1 else 1 / factor,
                                               "large" if factor > 1 else "small", why))
            return out
    out["warning"] = "the model is {:.3g} mm across: check its units".format(extent)
    return out


def _plausible(extent: float, smallest: float) -> bool:
    lo, hi = PLAUSIBLE_EXTENT_MM
    if not lo <= extent <= hi:
        return False
    if math.isnan(smallest):
        return True
    lo, hi = PLAUSIBLE_SMALLEST_HOLE_MM
    return lo <= smallest <= hi
