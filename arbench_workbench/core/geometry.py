"""Primitive classification and the frame placement rules, in the part frame (FreeCAD units: mm, rad).

`classify(shape, subname)` looks at one vertex, edge or face of a part's shape (already expressed in
the part frame, see `local_shape`) and returns a `Primitive`: its type and attributes, and the pose of
a frame placed on it by the rules of the paper:

- vertex: at the point, part axes;
- circle or arc edge: at its centre, z along the circle axis (out of the material);
- straight edge: at `edge_parameter` (0..1) along the edge, x along the tangent;
- planar face: at the face centre, z along the outward normal;
- cylindrical or conical face: on the centreline, at the end that opens out of the material, z along the
  axis pointing out of it (a peg's tip, a hole's mouth);
- sphere: at the centre;
- anything else: at the picked point or the centre of mass, z along the normal there.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Optional

import FreeCAD
import Part

from arbench_workbench.core import parts

Vector = FreeCAD.Vector

DIRECTION_TOL = 1e-7  # 1 - |cos| below this counts as parallel (about 0.03 degrees)
POSITION_TOL = 1e-4  # mm


@dataclass
class Primitive:
    """The attributes of one CAD element in the part frame (mm), and the frame the rules put on it."""

    type: str
    element: str
    pose: FreeCAD.Placement
    center: Optional[Vector] = None
    axis: Optional[Vector] = None
    normal: Optional[Vector] = None
    radius: Optional[float] = None
    radii: Optional[list] = None
    half_angle: Optional[float] = None
    area: Optional[float] = None
    length: Optional[float] = None
    extent: Optional[float] = None
    hole: Optional[bool] = None  # cylinders and cones: True for a hole (material outside), False for a peg
    axial_range: Optional[tuple] = None  # (lo, hi) along `axis` measured from `center`, mm
    end_chamfers: dict = field(default_factory=dict)  # "lo"/"hi" -> axial length of an adjacent coaxial cone
    open_end: Optional[str] = None  # "lo" or "hi": the end the frame's z points out of
    open_end_rule: Optional[str] = None  # what decided open_end: "material", "chamfer", "default" or "task"
    fit_error: Optional[float] = None  # mm: how far a free-form face lies from the cylinder or cone it is taken for

    def as_dict(self) -> dict:
        """Plain attributes (mm, part frame) without the pose, for storing on a frame object."""
        out = {"type": self.type, "element": self.element}
        for key in ("center", "axis", "normal"):
            v = getattr(self, key)
            if v is not None:
                out[key] = [v.x, v.y, v.z]
        if self.axial_range is not None:  # a cylinder's or cone's centre: the middle of its axial extent
            c = self.center + self.axis * ((self.axial_range[0] + self.axial_range[1]) / 2)
            out["center"] = [c.x, c.y, c.z]
        for key in ("radius", "radii", "half_angle", "area", "length", "extent", "hole", "fit_error"):
            v = getattr(self, key)
            if v is not None:
                out[key] = v
        return out


def global_placement(obj) -> FreeCAD.Placement:
    """The part frame in the assembly (document) frame, through any containers (App::Part) and links."""
    return parts.global_placement(obj)


def global_element(part, subname: str):
    """A copy of one element of the part, placed in the assembly frame."""
    element = get_element(local_shape(part), subname).copy()
    element.Placement = global_placement(part).multiply(FreeCAD.Placement(element.Placement))
    return element


def local_shape(part) -> "Part.Shape":
    """The part's shape expressed in its own part frame (see `parts.global_placement`)."""
    return parts.local_shape(part)


def element_names(shape, kind: str) -> list[str]:
    """All sub-element names of one kind ("Vertex", "Edge", "Face") of a shape, in index order."""
    count = {"Vertex": len(shape.Vertexes), "Edge": len(shape.Edges), "Face": len(shape.Faces)}[kind]
    return ["{}{}".format(kind, i) for i in range(1, count + 1)]


def element_kind(subname: str) -> str:
    for kind in ("Vertex", "Edge", "Face"):
        if subname.startswith(kind) and subname[len(kind):].isdigit():
            return kind
    return ""


def get_element(shape, subname: str):
    kind = element_kind(subname)
    if not kind:
        raise ValueError("'{}' is not a vertex, edge or face name".format(subname))
    index = int(subname[len(kind):])
    items = {"Vertex": shape.Vertexes, "Edge": shape.Edges, "Face": shape.Faces}[kind]
    if not 1 <= index <= len(items):
        raise ValueError("the shape has no {}".format(subname))
    return items[index - 1]


# --- small vector helpers -------------------------------------------------------------------------

def unit(v: Vector) -> Vector:
    n = v.Length
    return Vector(v.x / n, v.y / n, v.z / n)


def parallel(a: Vector, b: Vector, tol: float = DIRECTION_TOL) -> bool:
    return 1.0 - abs(unit(a).dot(unit(b))) < tol


def rotation_from_axes(x: Vector, z: Vector) -> FreeCAD.Rotation:
    """The rotation whose columns are x, z×x, z (x is made orthogonal to z first)."""
    z = unit(z)
    x = unit(x - z * x.dot(z))
    y = z.cross(x)
    m = FreeCAD.Matrix(x.x, y.x, z.x, 0, x.y, y.y, z.y, 0, x.z, y.z, z.z, 0, 0, 0, 0, 1)
    return FreeCAD.Placement(m).Rotation


def x_for_z(z: Vector) -> Vector:
    """A deterministic x axis orthogonal to z: the part's x projected, else the part's y."""
    for ref in (Vector(1, 0, 0), Vector(0, 1, 0)):
        x = ref - z * ref.dot(unit(z))
        if x.Length > 1e-6:
            return unit(x)
    raise ValueError("degenerate z axis")


def frame_from_z(origin: Vector, z: Vector) -> FreeCAD.Placement:
    return FreeCAD.Placement(origin, rotation_from_axes(x_for_z(z), z))


def frame_from_x(origin: Vector, x: Vector) -> FreeCAD.Placement:
    """A frame with x along the given direction, z the part's z made orthogonal (else the part's y)."""
    x = unit(x)
    for ref in (Vector(0, 0, 1), Vector(0, 1, 0)):
        z = ref - x * ref.dot(x)
        if z.Length > 1e-6:
            return FreeCAD.Placement(origin, rotation_from_axes(x, z))
    raise ValueError("degenerate x axis")


# --- material probes ------------------------------------------------------------------------------

def _inside(shape, point: Vector) -> bool:
    return bool(shape.isInside(point, 1e-7, True))


def material_along(shape, start: Vector, direction: Vector) -> float:
    """Length of material on the ray from `start` along `direction` (mm), within the shape's extent."""
    reach = shape.BoundBox.DiagonalLength + 1.0
    d = unit(direction)
    edge = Part.LineSegment(start + d * 1e-6, start + d * reach).toShape()
    try:
        common = shape.common(edge)
        return sum(e.Length for e in common.Edges)
    except Part.OCCError:  # rare boolean failure: fall back to sampling along the ray
        steps = 400
        return sum(reach / steps for i in range(steps) if _inside(shape, start + d * (reach * (i + 0.5) / steps)))


def outward_normal(shape, face, u: float, v: float) -> Vector:
    """The face normal at (u, v), pointing out of the material (checked by probing the solid)."""
    n = unit(face.normalAt(u, v))
    if not shape.Solids:
        return n
    p = face.valueAt(u, v)
    eps = max(1e-3, 1e-4 * shape.BoundBox.DiagonalLength)
    if _inside(shape, p + n * eps) and not _inside(shape, p - n * eps):
        return -n
    return n


# --- classification -------------------------------------------------------------------------------

def classify(shape, subname: str, *, edge_parameter: float = 0.5, picked_point: Optional[Vector] = None) -> Primitive:
    """Classify the element `subname` of `shape` (part frame) and place a frame on it by the rules."""
    element = get_element(shape, subname)
    kind = element_kind(subname)
    if kind == "Vertex":
        p = element.Point
        return Primitive("vertex", subname, FreeCAD.Placement(p, FreeCAD.Rotation()), center=p)
    if kind == "Edge":
        return _classify_edge(shape, element, subname, edge_parameter, picked_point)
    return _classify_face(shape, element, subname, picked_point)


def _classify_edge(shape, edge, subname, edge_parameter, picked_point) -> Primitive:
    curve = edge.Curve
    first, last = edge.FirstParameter, edge.LastParameter
    if isinstance(curve, (Part.Line, Part.LineSegment)):
        t = first + min(max(edge_parameter, 0.0), 1.0) * (last - first)
        p = edge.valueAt(t)
        direction = unit(edge.tangentAt(t))
        return Primitive("line", subname, frame_from_x(p, direction), center=p, axis=direction, length=edge.Length)
    if isinstance(curve, Part.Circle):
        closed = abs(abs(last - first) - 2 * math.pi) < 1e-9
        c, a = curve.Center, unit(curve.Axis)
        if material_along(shape, c, -a) < material_along(shape, c, a) - POSITION_TOL:
            a = -a
        return Primitive("circle" if closed else "arc", subname, frame_from_z(c, a), center=c, axis=a,
                         radius=curve.Radius, length=edge.Length)
    if isinstance(curve, Part.Ellipse):
        c, a = curve.Center, unit(curve.Axis)
        if material_along(shape, c, -a) < material_along(shape, c, a) - POSITION_TOL:
            a = -a
        return Primitive("ellipse", subname, frame_from_z(c, a), center=c, axis=a,
                         radii=[curve.MajorRadius, curve.MinorRadius], length=edge.Length)
    p = picked_point if picked_point is not None else edge.CenterOfMass
    t = edge.Curve.parameter(p)
    p = edge.valueAt(t)
    tangent = unit(edge.tangentAt(t))
    try:
        n = unit(edge.normalAt(t))
        pose = FreeCAD.Placement(p, rotation_from_axes(tangent, n))
    except (Part.OCCError, ZeroDivisionError):
        pose = frame_from_x(p, tangent)
    return Primitive("curve", subname, pose, center=p, axis=tangent, length=edge.Length)


def _classify_face(shape, face, subname, picked_point) -> Primitive:
    surface = face.Surface
    if isinstance(surface, Part.Plane) or plane_fit(face) is not None:
        c = face.CenterOfMass
        u, v = face.Surface.parameter(c)
        n = outward_normal(shape, face, u, v)
        return Primitive("plane", subname, frame_from_z(c, n), center=c, normal=n, area=face.Area)
    fit = axial_fit(face)
    if fit is not None:
        return _classify_axial(shape, face, subname, fit)
    if isinstance(surface, Part.Sphere):
        c = surface.Center
        return Primitive("sphere", subname, FreeCAD.Placement(c, FreeCAD.Rotation()), center=c,
                         radius=surface.Radius, area=face.Area)
    if isinstance(surface, Part.Toroid):
        c, a = surface.Center, unit(surface.Axis)
        return Primitive("torus", subname, frame_from_z(c, a), center=c, axis=a,
                         radii=[surface.MajorRadius, surface.MinorRadius], area=face.Area)
    p = picked_point if picked_point is not None else face.CenterOfMass
    u, v = surface.parameter(p)
    p = face.valueAt(u, v)
    n = outward_normal(shape, face, u, v)
    return Primitive("surface", subname, frame_from_z(p, n), center=p, normal=n, area=face.Area)


# --- surfaces that are cylinders, cones or planes without saying so (B-splines from a STEP writer) -----

ANALYTIC_SURFACES = (Part.Plane, Part.Cylinder, Part.Cone, Part.Sphere, Part.Toroid)
FIT_TOLERANCE = 0.01  # mm: a free-form face this close to a cylinder, cone or plane is treated as one
FIT_SAMPLES = 7  # per parameter direction


@dataclass(frozen=True)
class AxialFit:
    """A cylinder or cone: a point on its axis, the unit axis, the radius (cylinder) or half-angle and apex
    (cone), and how far the face deviates from it (mm; 0 for an analytic surface)."""

    kind: str
    origin: Vector
    axis: Vector
    radius: Optional[float] = None
    half_angle: Optional[float] = None
    apex: Optional[Vector] = None
    error: float = 0.0


def _samples(face) -> tuple:
    """Points and unit normals on a grid over the face's parameter range (inset from its borders)."""
    umin, umax, vmin, vmax = face.ParameterRange
    points, normals = [], []
    for i in range(FIT_SAMPLES):
        for j in range(FIT_SAMPLES):
            u = umin + (umax - umin) * (i + 0.5) / FIT_SAMPLES
            v = vmin + (vmax - vmin) * (j + 0.5) / FIT_SAMPLES
            try:
                n = face.normalAt(u, v)
            except Part.OCCError:  # a degenerate point (a cone's apex)
                continue
            if n.Length < 1e-12:
                continue
            p = face.valueAt(u, v)
            points.append((p.x, p.y, p.z))
            normals.append((n.x / n.Length, n.y / n.Length, n.z / n.Length))
    return points, normals


def plane_fit(face) -> Optional[tuple]:
    """(point, unit normal) when a free-form face is flat within FIT_TOLERANCE, else None."""
    if isinstance(face.Surface, ANALYTIC_SURFACES):
        return None
    import numpy as np

    points, normals = _samples(face)
    if len(points) < 3:
        return None
    n = np.mean(np.array(normals), axis=0)
    if np.linalg.norm(n) < 0.999:
        return None
    n = n / np.linalg.norm(n)
    pts = np.array(points)
    c = pts.mean(axis=0)
    if np.max(np.abs((pts - c) @ n)) > FIT_TOLERANCE:
        return None
    return Vector(*c), Vector(*n)


def axial_fit(face) -> Optional[AxialFit]:
    """The cylinder or cone a face is: its own surface when analytic, else a fit within FIT_TOLERANCE."""
    s = face.Surface
    if isinstance(s, Part.Cylinder):
        return AxialFit("cylinder", s.Center, unit(s.Axis), radius=s.Radius)
    if isinstance(s, Part.Cone):
        return AxialFit("cone", s.Apex, unit(s.Axis), half_angle=abs(s.SemiAngle), apex=s.Apex)
    if isinstance(s, ANALYTIC_SURFACES):
        return None
    try:
        return _fit_axial(face)
    except (Part.OCCError, ValueError, ZeroDivisionError):
        return None


def _fit_axial(face) -> Optional[AxialFit]:
    """Fit a surface of revolution with straight generators: every normal makes the same angle with the axis
    (0 for a cylinder), and every normal line passes through the axis."""
    import numpy as np

    points, normals = _samples(face)
    if len(points) < 9:
        return None
    P, N = np.array(points), np.array(normals)
    centred = N - N.mean(axis=0)
    values, vectors = np.linalg.eigh(centred.T @ centred / len(N))
    if values[-1] < 1e-4:  # the normals hardly turn: flat, or too small a sliver to tell
        return None
    a = vectors[:, 0]
    c = float(np.mean(N @ a))
    # the point nearest every normal line lies on the axis
    M = np.zeros((3, 3))
    b = np.zeros(3)
    for p, n in zip(P, N):
        Q = np.eye(3) - np.outer(n, n)
        M += Q
        b += Q @ p
    o = np.linalg.lstsq(M, b, rcond=None)[0]
    rel = P - o
    t = rel @ a
    r = np.linalg.norm(rel - np.outer(t, a), axis=1)
    if abs(c) < 1e-6:
        radius = float(np.mean(r))
        error = float(np.max(np.abs(r - radius)))
        if error > FIT_TOLERANCE:
            return None
        return AxialFit("cylinder", Vector(*o), Vector(*a), radius=radius, error=error)
    k, r0 = np.polyfit(t, r, 1)
    half_angle = math.atan(abs(k))
    error = float(np.max(np.abs(r - (k * t + r0)))) * math.cos(half_angle)
    if error > FIT_TOLERANCE or abs(k) < 1e-9:
        return None
    apex = o + a * (-r0 / k)
    return AxialFit("cone", Vector(*apex), Vector(*a), half_angle=half_angle, apex=Vector(*apex), error=error)


def axial_interval(face, origin: Vector, axis: Vector) -> tuple:
    """The face's extent along an axis, measured from origin (mm), from its vertices and a mid point."""
    pts = [v.Point for v in face.Vertexes]
    umin, umax, vmin, vmax = face.ParameterRange
    pts += [face.valueAt((umin + umax) / 2, vmin), face.valueAt((umin + umax) / 2, vmax)]
    ts = [(p - origin).dot(axis) for p in pts]
    return (min(ts), max(ts))


def _is_hole(shape, face, origin: Vector, axis: Vector) -> bool:
    """True when the material lies outside the face's radius (a hole), False for a peg."""
    umin, umax, vmin, vmax = face.ParameterRange
    u, v = (umin + umax) / 2, (vmin + vmax) / 2
    p = face.valueAt(u, v)
    radial = p - origin
    radial = radial - axis * radial.dot(axis)
    radial = unit(radial)
    eps = max(1e-3, min(0.05, 0.01 * radial.Length))
    outside_solid = _inside(shape, p + radial * eps)
    inside_solid = _inside(shape, p - radial * eps)
    if outside_solid != inside_solid:
        return outside_solid
    return outward_normal(shape, face, u, v).dot(radial) < 0


def adjacent_chamfers(shape, face, origin: Vector, axis: Vector, interval: tuple) -> dict:
    """Coaxial cones sharing an edge with the face at either end: {"lo"/"hi": axial length}."""
    found = {}
    for edge in face.Edges:
        for other in shape.ancestorsOfType(edge, Part.Face):
            if other.isSame(face):
                continue
            cone = axial_fit(other)
            if cone is None or cone.kind != "cone":
                continue
            apex, cone_axis = cone.apex, cone.axis
            offset = apex - origin
            if not parallel(cone_axis, axis) or (offset - axis * offset.dot(axis)).Length > POSITION_TOL:
                continue
            lo, hi = axial_interval(other, origin, axis)
            if abs(hi - interval[0]) < 1e-3:
                found["lo"] = max(found.get("lo", 0.0), hi - lo)
            elif abs(lo - interval[1]) < 1e-3:
                found["hi"] = max(found.get("hi", 0.0), hi - lo)
    return found


def _classify_axial(shape, face, subname, fit: AxialFit) -> Primitive:
    origin, axis = fit.origin, unit(fit.axis)
    # a canonical origin: the axis point nearest the part origin, so signatures don't depend on trimming
    origin = origin - axis * origin.dot(axis)
    lo, hi = axial_interval(face, origin, axis)
    hole = _is_hole(shape, face, origin, axis)
    chamfers = adjacent_chamfers(shape, face, origin, axis, (lo, hi))
    lo_point, hi_point = origin + axis * lo, origin + axis * hi
    # a peg's tip chamfer is material on the axis beyond its end, but it is the tip, not more part
    beyond_lo = max(0.0, material_along(shape, lo_point, -axis) - chamfers.get("lo", 0.0))
    beyond_hi = max(0.0, material_along(shape, hi_point, axis) - chamfers.get("hi", 0.0))
    if abs(beyond_lo - beyond_hi) > POSITION_TOL:
        open_end, rule = ("lo" if beyond_lo < beyond_hi else "hi"), "material"
    elif ("lo" in chamfers) != ("hi" in chamfers):  # a through feature: its chamfered end is its entry
        open_end, rule = ("lo" if "lo" in chamfers else "hi"), "chamfer"
    else:
        open_end, rule = "hi", "default"
    z = -axis if open_end == "lo" else axis
    end_point = lo_point if open_end == "lo" else hi_point
    common = dict(center=origin, axis=axis, area=face.Area, extent=hi - lo, hole=hole, axial_range=(lo, hi),
                  end_chamfers=chamfers, open_end=open_end, open_end_rule=rule, fit_error=fit.error or None)
    if fit.kind == "cylinder":
        return Primitive("cylinder", subname, frame_from_z(end_point, z), radius=fit.radius, **common)
    semi = fit.half_angle
    radii = []
    for t in (lo, hi):
        radii.append(abs((fit.apex - origin).dot(axis) - t) * math.tan(abs(semi)))
    return Primitive("cone", subname, frame_from_z(end_point, z), radii=radii, half_angle=abs(semi),
                     radius=max(radii) if max(radii) > 0 else None, **common)


def open_at(prim: Primitive, end: str) -> Primitive:
    """The axial primitive with its frame at end "lo" or "hi", z out of it: a through feature whose geometry
    leaves its open end undecided ("default") gets it from its task (the mouth the peg enters, the peg's tip)."""
    if prim.axial_range is None or end not in ("lo", "hi"):
        raise ValueError("{} is not a cylinder or cone, or '{}' is not an end (lo, hi)".format(prim.element, end))
    t = prim.axial_range[0] if end == "lo" else prim.axial_range[1]
    z = -prim.axis if end == "lo" else prim.axis
    return replace(prim, pose=frame_from_z(prim.center + prim.axis * t, z), open_end=end, open_end_rule="task")


def could_be(shape, subname: str, primitive_type: str) -> bool:
    """A cheap test whether an element can be of a primitive type, before classifying it in full."""
    classes = {"plane": (Part.Plane,), "cylinder": (Part.Cylinder,), "cone": (Part.Cone,), "sphere": (Part.Sphere,),
               "torus": (Part.Toroid,), "line": (Part.Line, Part.LineSegment), "circle": (Part.Circle,),
               "arc": (Part.Circle,), "ellipse": (Part.Ellipse,)}.get(primitive_type)
    if classes is None:
        return True
    element = get_element(shape, subname)
    if element_kind(subname) == "Face":
        geom = element.Surface
        if not isinstance(geom, ANALYTIC_SURFACES):  # free-form: only a fit can tell
            return primitive_type in ("plane", "cylinder", "cone")
        return isinstance(geom, classes)
    return isinstance(getattr(element, "Curve", None), classes)


# --- signatures and matching ----------------------------------------------------------------------

def signature(prim: Primitive) -> dict:
    """The geometric signature of an element: what stays the same when FreeCAD renames it.

    It holds the underlying geometry (plane, axis line and radius, circle, point) and, as tie-breakers,
    the element's centre and size, which a fillet may change.
    """
    sig = {"type": prim.type}
    if prim.type == "plane":
        sig.update(normal=_vec(prim.normal), offset=prim.normal.dot(prim.center))
    elif prim.type in ("cylinder", "cone"):
        sig.update(axis=_vec(_canonical(prim.axis)), point=_vec(prim.center), hole=prim.hole,
                   radius=prim.radius if prim.type == "cylinder" else None, half_angle=prim.half_angle)
    elif prim.type in ("circle", "arc", "ellipse", "torus"):
        sig.update(axis=_vec(_canonical(prim.axis)), point=_vec(prim.center), radius=prim.radius, radii=prim.radii)
    elif prim.type == "line":
        d = _canonical(prim.axis)
        p = prim.center - d * prim.center.dot(d)
        sig.update(axis=_vec(d), point=_vec(p))
    elif prim.type in ("vertex", "sphere"):
        sig.update(point=_vec(prim.center), radius=prim.radius)
    sig["center"] = _vec(prim.center) if prim.center is not None else None
    sig["size"] = prim.area if prim.area is not None else prim.length
    return sig


def _vec(v: Vector) -> list:
    return [v.x, v.y, v.z]


def _canonical(d: Vector) -> Vector:
    """A direction with its sign fixed (first non-zero component positive), for unsigned axes."""
    for c in (d.x, d.y, d.z):
        if abs(c) > 1e-9:
            return d if c > 0 else -d
    return d


def _close(a, b, tol) -> bool:
    if a is None or b is None:
        return a is None and b is None
    if isinstance(a, list):
        return len(a) == len(b) and all(abs(x - y) <= tol for x, y in zip(a, b))
    if isinstance(a, bool) or isinstance(b, bool):
        return a == b
    return abs(a - b) <= tol


def same_geometry(sig: dict, other: dict) -> bool:
    """True when two signatures describe the same underlying geometry (centre and size may differ)."""
    if sig.get("type") != other.get("type"):
        return False
    for key in sig:
        if key in ("type", "center", "size"):
            continue
        tol = 1e-6 if key in ("normal", "axis", "half_angle") else POSITION_TOL
        if not _close(sig[key], other.get(key), tol):
            return False
    if sig["type"] == "surface":  # free-form: only the centre and size identify it
        return _close(sig.get("center"), other.get("center"), 1e-3) and _close(sig.get("size"), other.get("size"), 1e-3)
    return True


def mismatch(sig: dict, other: dict) -> float:
    """How far apart two same-geometry signatures are, for choosing the best of several matches."""
    d = 0.0
    if sig.get("center") is not None and other.get("center") is not None:
        d += math.dist(sig["center"], other["center"])
    if sig.get("size") is not None and other.get("size") is not None:
        d += abs(sig["size"] - other["size"]) / max(abs(sig["size"]), 1e-9)
    return d
