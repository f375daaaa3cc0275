"""Export the assembly package: `assembly.json` (sorted, SI units) and `meshes/<part>.stl` (binary, m).

This is the one place where FreeCAD's mm become m. Re-exporting an unchanged model writes
byte-identical files: binary STL with a fixed header, JSON with sorted keys and rounded floats,
and zip entries with a fixed date.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import struct
import tempfile
import zipfile
from typing import Optional

import FreeCAD

from arbench_workbench.core import frames as fr
from arbench_workbench.core import geometry
from arbench_workbench.core.errors import AnnotationError
from arbench_workbench.core.validation import exported_parts, tasks_of, validate

SCHEMA_VERSION = "1.1"
EXPORTER = "arbench_workbench 0.1.0"
MM = 1e-3  # m per mm
DEFAULT_LINEAR_DEFLECTION = 0.01  # mm, when the assembly has no clearance to derive it from
MAX_LINEAR_DEFLECTION = 0.05  # mm
MAX_ANGULAR_DEFLECTION = 0.5  # rad
STL_HEADER = b"arbench_workbench binary STL; units m; part frame".ljust(80, b" ")
ZIP_DATE = (1980, 1, 1, 0, 0, 0)


# --- number formatting ----------------------------------------------------------------------------

def _num(x: float) -> float:
    """A float rounded to 12 significant digits, with noise below 1e-14 and -0.0 turned into 0.0."""
    x = float(x)
    if abs(x) < 1e-14:
        return 0.0
    return float("{:.12g}".format(x)) + 0.0


def _m(v) -> list:
    return [_num(c * MM) for c in (v.x, v.y, v.z)] if hasattr(v, "x") else [_num(c * MM) for c in v]


def _unitvec(v) -> list:
    u = geometry.unit(v)
    return [_num(u.x), _num(u.y), _num(u.z)]


def _quat(rotation) -> list:
    x, y, z, w = rotation.Q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    q = [w / n, x / n, y / n, z / n]
    lead = next((c for c in q if abs(c) > 1e-12), 1.0)
    if lead < 0:
        q = [-c for c in q]
    return [_num(c) for c in q]


def _pose(placement, relative_to: str) -> dict:
    return {"xyz": _m(placement.Base), "wxyz": _quat(placement.Rotation), "relative_to": relative_to}


# --- tessellation ---------------------------------------------------------------------------------

def _largest_radius(shapes) -> float:
    """The largest radius of any curved face or circular edge (mm); it sets the common angular step."""
    r = 0.0
    for shape in shapes:
        for face in shape.Faces:
            s = face.Surface
            r = max([r] + [float(getattr(s, a)) for a in ("Radius", "MajorRadius") if hasattr(s, a)])
            if not isinstance(s, geometry.ANALYTIC_SURFACES):  # a B-spline cylinder
                fit = geometry.axial_fit(face)
                r = max(r, fit.radius or 0.0) if fit is not None else r
        for edge in shape.Edges:
            if hasattr(edge.Curve, "Radius"):
                r = max(r, float(edge.Curve.Radius))
    return r


def deflections(shapes, smallest_clearance: Optional[float]) -> tuple:
    """(linear mm, angular rad): chord error at most 1/10 of the smallest clearance, and one angular step
    for every radius, so a peg and its bore get the same number of sections."""
    linear = DEFAULT_LINEAR_DEFLECTION if smallest_clearance is None else smallest_clearance / 10.0
    linear = min(linear, MAX_LINEAR_DEFLECTION)
    radius = _largest_radius(shapes)
    angular = MAX_ANGULAR_DEFLECTION
    if radius > linear:
        angular = min(angular, 2.0 * math.acos(1.0 - linear / radius))
    return linear, angular


def mesh_bytes(shape, linear: float, angular: float) -> bytes:
    """A binary STL of the shape (given in the part frame, mm), in m."""
    import MeshPart

    shape = shape.cleaned()  # drop any earlier triangulation: the mesh must not depend on history
    mesh = MeshPart.meshFromShape(Shape=shape, LinearDeflection=linear, AngularDeflection=angular, Relative=False)
    points, facets = mesh.Topology
    out = [STL_HEADER, struct.pack("<I", len(facets))]
    for a, b, c in facets:
        pa, pb, pc = points[a], points[b], points[c]
        n = (pb - pa).cross(pc - pa)
        n = geometry.unit(n) if n.Length > 0 else FreeCAD.Vector(0, 0, 0)
        out.append(struct.pack("<12fH", n.x, n.y, n.z, pa.x * MM, pa.y * MM, pa.z * MM, pb.x * MM, pb.y * MM,
                               pb.z * MM, pc.x * MM, pc.y * MM, pc.z * MM, 0))
    return b"".join(out)


# --- mass properties ------------------------------------------------------------------------------

def _mass_properties(shape) -> tuple:
    """(volume mm^3, centre of mass mm, inertia about it for unit density, mm^5 as 3x3 list)."""
    solids = shape.Solids
    volume = sum(s.Volume for s in solids)
    com = FreeCAD.Vector(0, 0, 0)
    for s in solids:
        com += s.CenterOfMass * s.Volume
    com = com * (1.0 / volume)
    inertia = [[0.0] * 3 for _ in range(3)]
    for s in solids:
        m = s.MatrixOfInertia
        d = s.CenterOfMass - com
        dv = (d.x, d.y, d.z)
        dd = d.dot(d)
        for i in range(3):
            for j in range(3):
                inertia[i][j] += m.A[4 * i + j] + s.Volume * ((dd if i == j else 0.0) - dv[i] * dv[j])
    return volume, com, inertia


def _primitive_dict(prim: dict) -> dict:
    out = {"type": prim["type"], "element": prim.get("element")}
    for key in ("center",):
        if key in prim:
            out[key] = _m(prim[key])
    for key in ("axis", "normal"):
        if key in prim:
            out[key] = _unitvec(FreeCAD.Vector(*prim[key]))
    for key in ("radius", "length", "extent"):
        if prim.get(key) is not None:
            out[key] = _num(prim[key] * MM)
    if prim.get("radii") is not None:
        out["radii"] = [_num(r * MM) for r in prim["radii"]]
    if prim.get("area") is not None:
        out["area"] = _num(prim["area"] * MM * MM)
    if prim.get("half_angle") is not None:
        out["half_angle"] = _num(prim["half_angle"])
    if prim.get("hole") is not None:
        out["hole"] = bool(prim["hole"])
    if out.get("radius") is not None and out["radius"] <= 0:
        del out["radius"]
    return out


def _task_parameters(task) -> dict:
    if task.TaskType == "insert":
        return {"type": "insert", "peg_diameter": _num(task.PegDiameter * MM), "hole_diameter": _num(task.HoleDiameter * MM),
                "clearance": _num(_num(task.HoleDiameter * MM) - _num(task.PegDiameter * MM)),
                "insertion_length": _num(task.InsertionLength * MM), "travel": _num(task.Travel * MM),
                "peg_chamfer": _num(task.PegChamfer * MM), "hole_chamfer": _num(task.HoleChamfer * MM)}
    if task.TaskType == "place":
        out = {"type": "place", "seat_normal": _unitvec(task.SeatNormal), "contact_area": _num(task.ContactArea * MM * MM)}
        if task.LateralClearance >= 0:
            out["lateral_clearance"] = _num(task.LateralClearance * MM)
        return out
    return {"type": "screw", "nominal_diameter": _num(task.NominalDiameter * MM), "pitch": _num(task.Pitch * MM),
            "engagement_length": _num(task.EngagementLength * MM), "travel": _num(task.Travel * MM)}


def smallest_clearance(doc) -> Optional[float]:
    """The smallest diametral clearance (mm) of the tasks: insert clearances and guided place clearances."""
    values = []
    for t in tasks_of(doc):
        if t.TaskType == "insert" and t.Clearance > 0:
            values.append(t.Clearance)
        if t.TaskType == "place" and t.LateralClearance > 0:
            values.append(t.LateralClearance)
    return min(values) if values else None


def _source(doc, source_path: Optional[str] = None) -> dict:
    path = source_path or doc.FileName
    if path and os.path.isfile(path):
        with open(path, "rb") as f:
            digest = hashlib.sha256(f.read()).hexdigest()
        model = os.path.basename(path)
    else:  # an unsaved document: hash its name, so the field stays meaningful and deterministic
        digest = hashlib.sha256(("unsaved:" + doc.Name).encode()).hexdigest()
        model = doc.Name + ".FCStd (unsaved)"
    return {"model": model, "sha256": digest, "freecad_version": ".".join(FreeCAD.Version()[:3]), "exporter": EXPORTER}


def build_package(doc, name: Optional[str] = None, source_path: Optional[str] = None) -> tuple:
    """(assembly.json content, {mesh path: STL bytes}) for a validated document; source_path names the model
    it came from when that is not the document's own file (an imported STEP file)."""
    errors = [p for p in validate(doc, refresh=True) if p.severity == "error"]
    if errors:
        raise AnnotationError("cannot export '{}': {}".format(doc.Label, "; ".join(str(p) for p in errors)))
    parts = exported_parts(doc)
    shapes = {p.Name: geometry.local_shape(p) for p in parts}
    clearance = smallest_clearance(doc)
    linear, angular = deflections(list(shapes.values()), clearance)
    meshes = {}
    part_entries = []
    for part in parts:
        pname = fr.object_name(part)
        shape = shapes[part.Name]
        stl = mesh_bytes(shape, linear, angular)
        mesh_path = "meshes/{}.stl".format(pname)
        meshes[mesh_path] = stl
        volume, com, inertia = _mass_properties(shape)
        bb = shape.BoundBox  # (optimalBoundingBox crashes FreeCAD 0.20 on some shapes)
        entry = {"name": pname, "label": part.Label, "mesh": mesh_path, "mesh_sha256": hashlib.sha256(stl).hexdigest(),
                 "placement": _pose(geometry.global_placement(part), "assembly"), "fixed": False, "volume": _num(volume * MM ** 3),
                 "center_of_mass": _m(com),
                 "bounding_box": {"min": _m((bb.XMin, bb.YMin, bb.ZMin)), "max": _m((bb.XMax, bb.YMax, bb.ZMax))}}
        pf = fr.part_frame_of(part)
        if pf is not None:
            entry["fixed"] = bool(pf.Fixed)
            if pf.MaterialName or pf.Density > 0:
                entry["material"] = {"name": pf.MaterialName or "unnamed"}
                if pf.Density > 0:
                    entry["material"]["density"] = _num(pf.Density)
                    entry["mass"] = _num(pf.Density * volume * MM ** 3)
                    entry["inertia"] = [[_num(pf.Density * v * MM ** 5) for v in row] for row in inertia]
        sym = [o for o in doc.Objects if fr.arbench_kind(o) == "symmetry" and o.Part == part]
        if sym:
            s = sym[0]
            entry["symmetry"] = {"kind": s.Kind, "frame": fr.object_name(s.Frame)}
            if s.Kind == "n_fold":
                entry["symmetry"]["order"] = int(s.Order)
        part_entries.append(entry)
    frame_entries = []
    # part frames are the parts' own placements; one is listed as a frame only when a symmetry refers to it
    symmetry_frames = {o.Frame.Name for o in doc.Objects if fr.arbench_kind(o) == "symmetry" and o.Frame is not None}
    for f in fr.frames_of(doc):
        if fr.arbench_kind(f) == "part_frame" and f.Name not in symmetry_frames:
            continue
        pname = fr.object_name(f.Part)
        entry = {"name": fr.object_name(f), "role": f.Role, "part": pname,
                 "pose": _pose(FreeCAD.Placement(f.PoseInPart), pname), "stale": bool(f.Stale)}
        if f.Primitive:
            entry["primitive"] = _primitive_dict(fr.primitive_of(f))
        if fr.arbench_kind(f) == "grasp_frame":
            entry["approach"] = _unitvec(f.Approach)
        frame_entries.append(entry)
    task_entries, precedence = [], []
    for t in tasks_of(doc):
        entry = {"name": fr.object_name(t), "type": t.TaskType, "moving_part": fr.object_name(t.MovingFrame.Part),
                 "fixed_part": fr.object_name(t.FixedFrame.Part), "moving_frame": fr.object_name(t.MovingFrame),
                 "fixed_frame": fr.object_name(t.FixedFrame), "task_frame": fr.object_name(t.TaskFrame),
                 "hole_on": t.HoleOn or "fixed",
                 "assembly_direction": _unitvec(t.AssemblyDirection), "parameters": _task_parameters(t)}
        if t.GraspFrame is not None:
            entry["grasp_frame"] = fr.object_name(t.GraspFrame)
        task_entries.append(entry)
        for before in t.After:
            precedence.append({"before": fr.object_name(before), "after": entry["name"], "reason": "user"})
    tessellation = {"linear_deflection": _num(linear * MM), "angular_deflection": _num(angular)}
    if clearance is not None:
        tessellation["smallest_clearance"] = _num(clearance * MM)
    content = {
        "schema_version": SCHEMA_VERSION, "name": name or fr.object_name(doc),
        "units": {"length": "m", "angle": "rad", "mass": "kg", "force": "N"}, "assembly_frame": "assembly",
        "source": _source(doc, source_path), "tessellation": tessellation, "parts": part_entries, "frames": frame_entries,
        "tasks": task_entries, "precedence": precedence,
    }
    return content, meshes


def dumps(content: dict) -> bytes:
    return (json.dumps(content, sort_keys=True, indent=2) + "\n").encode()


def _write_folder(out_dir: str, files: dict) -> None:
    """Write the package folder all at once: into a temporary sibling, then swapped in."""
    out_dir = os.path.abspath(out_dir)
    if os.path.isdir(out_dir) and os.listdir(out_dir) and not os.path.isfile(os.path.join(out_dir, "assembly.json")):
        raise AnnotationError("'{}' exists and is not an assembly package; refusing to replace it".format(out_dir))
    parent = os.path.dirname(out_dir)
    os.makedirs(parent, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix=".arbench-export-", dir=parent)
    os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes it 0700
    try:
        for rel, data in files.items():
            path = os.path.join(tmp, rel)
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "wb") as f:
                f.write(data)
        old = None
        if os.path.exists(out_dir):
            old = tempfile.mkdtemp(prefix=".arbench-old-", dir=parent)
            os.replace(out_dir, os.path.join(old, "package"))
        os.replace(tmp, out_dir)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        if os.path.exists(tmp):
            shutil.rmtree(tmp, ignore_errors=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _write_zip(path: str, files: dict) -> None:
    path = os.path.abspath(path)
    fd, tmp = tempfile.mkstemp(prefix=".arbench-export-", suffix=".zip", dir=os.path.dirname(path))
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())  # as an ordinary new file; mkstemp makes it 0600
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            for rel in sorted(files):
                info = zipfile.ZipInfo(rel, date_time=ZIP_DATE)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                z.writestr(info, files[rel])
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def export_package(doc, out_dir: str, *, as_zip: bool = False, name: Optional[str] = None,
                   source_path: Optional[str] = None, extra_files: Optional[dict] = None) -> dict:
    """Write the package to the folder out_dir (or the zip out_dir[.zip]); returns the assembly.json content.

    extra_files ({relative path: bytes}, e.g. a suggest.json report) are written with it, all at once."""
    content, meshes = build_package(doc, name, source_path)
    files = dict(extra_files or {})
    files.update(meshes)
    files["assembly.json"] = dumps(content)
    if as_zip:
        _write_zip(out_dir if str(out_dir).endswith(".zip") else str(out_dir) + ".zip", files)
    else:
        _write_folder(str(out_dir), files)
    return content
