"""Insert, Place and Screw tasks: their geometric parameters, computed from the CAD, and their refusals.

All computations use the assembled pose (each part at its Placement) in FreeCAD units (mm, rad);
the export converts to SI. A selection that does not fit the task type raises `AnnotationError`
with a message that names the parts and elements and says what is wrong.
"""
from __future__ import annotations

import math
from typing import Optional

import FreeCAD

from arbench_workbench.core import frames as fr
from arbench_workbench.core import geometry
from arbench_workbench.core import parts as part_tree
from arbench_workbench.core.errors import AnnotationError

Vector = FreeCAD.Vector

TASK_KINDS = ("insert", "place", "screw")
ANGULAR_TOLERANCE = 1e-3  # rad: axes within this angle count as parallel
DISTANCE_TOLERANCE = 0.01  # mm: axes closer than this count as coaxial, faces closer as touching
ISO_COARSE_PITCH = {1.0: 0.25, 1.2: 0.25, 1.6: 0.35, 2.0: 0.4, 2.5: 0.45, 3.0: 0.5, 4.0: 0.7, 5.0: 0.8, 6.0: 1.0,
                    8.0: 1.25, 10.0: 1.5, 12.0: 1.75, 14.0: 2.0, 16.0: 2.0, 20.0: 2.5, 24.0: 3.0, 30.0: 3.5,
                    36.0: 4.0}
SCREW_HOLE_SLACK = 1.05  # a hole more than 5 % wider than the shank is a clearance hole, not a thread

PARAMETER_PROPERTIES = {
    # name: (group, doc) -- all computed, shown read-only; lengths in mm
    "PegDiameter": ("Insert", "peg diameter, mm"),
    "HoleDiameter": ("Insert", "hole diameter, mm"),
    "Clearance": ("Insert", "diametral clearance, hole minus peg, mm"),
    "InsertionLength": ("Insert", "the engagement: axial overlap of peg and hole when assembled, mm"),
    "Travel": ("Task", "how far the leading end travels from the mouth (or the peg's tip) to its place, mm"),
    "PegChamfer": ("Insert", "axial length of the chamfer at the peg's tip, mm"),
    "HoleChamfer": ("Insert", "axial length of the chamfer at the hole's mouth, mm"),
    "ContactArea": ("Place", "contact area of the seat, mm^2"),
    "LateralClearance": ("Place", "smallest diametral clearance of the pins or holes that guide it, mm (-1: none)"),
    "NominalDiameter": ("Screw", "nominal thread diameter, mm"),
    "EngagementLength": ("Screw", "axial thread engagement, mm"),
}


class Side:
    """One selected element of a task, in the assembled pose (global coordinates, mm)."""

    def __init__(self, part, subname: str):
        self.part = part
        self.subname = subname
        self.shape = geometry.local_shape(part)
        try:
            self.prim = geometry.classify(self.shape, subname)
        except ValueError as exc:
            raise AnnotationError("part '{}': {}".format(part.Label, exc)) from exc
        pl = geometry.global_placement(part)
        self.placement = pl
        p = self.prim
        self.axis = pl.Rotation.multVec(p.axis) if p.axis is not None else None
        self.origin = pl.multVec(p.center) if p.center is not None else None
        self.normal = pl.Rotation.multVec(p.normal) if p.normal is not None else None

    @property
    def label(self) -> str:
        return "'{}'.{}".format(self.part.Label, self.subname)

    def outward(self, end: str) -> Vector:
        """The global axis direction pointing out of the face at end 'lo' or 'hi'."""
        return -self.axis if end == "lo" else self.axis

    def interval_along(self, origin: Vector, u: Vector, extend_chamfers: bool = False) -> tuple:
        lo, hi = self.prim.axial_range
        if extend_chamfers:
            lo -= self.prim.end_chamfers.get("lo", 0.0)
            hi += self.prim.end_chamfers.get("hi", 0.0)
        ts = sorted((self.origin + self.axis * t - origin).dot(u) for t in (lo, hi))
        return ts[0], ts[1]


def _require(side: Side, types: tuple, hole: Optional[bool], what: str, task: str) -> None:
    p = side.prim
    if p.type not in types:
        raise AnnotationError("{} is a {}; {} {} task needs {} there".format(
            side.label, p.type, "an" if task[0] in "AEIOU" else "a", task, what))
    if hole is not None and p.hole != hole:
        raise AnnotationError("{} is a {}, not {}".format(side.label, "hole" if p.hole else "peg", what))


def _check_coaxial(a: Side, b: Side, angular_tolerance: float, distance_tolerance: float) -> None:
    cos = min(1.0, abs(geometry.unit(a.axis).dot(geometry.unit(b.axis))))
    angle = math.acos(cos)
    if angle > angular_tolerance:
        raise AnnotationError("the axes of {} and {} are not coaxial: they are {:.3f} deg apart (tolerance {:.3f} deg)"
                              .format(a.label, b.label, math.degrees(angle), math.degrees(angular_tolerance)))
    d = a.origin - b.origin
    u = geometry.unit(b.axis)
    offset = (d - u * d.dot(u)).Length
    if offset > distance_tolerance:
        raise AnnotationError("the axes of {} and {} are not coaxial: they are {:.4f} mm apart (tolerance {:.4f} mm)"
                              .format(a.label, b.label, offset, distance_tolerance))


def _peg_and_hole(moving: Side, fixed: Side, task: str, peg_what: str, hole_what: str) -> tuple:
    """(peg side, hole side, hole_on): a pulley slid onto a shaft or a nut onto a bolt carries the hole."""
    _require(moving, ("cylinder",), None, peg_what, task)
    _require(fixed, ("cylinder",), None, hole_what, task)
    if moving.prim.hole and not fixed.prim.hole:
        return fixed, moving, "moving"
    _require(moving, ("cylinder",), False, peg_what, task)
    _require(fixed, ("cylinder",), True, hole_what, task)
    return moving, fixed, "fixed"


def _travel(peg: Side, hole: Side, peg_direction: Vector) -> float:
    """How far the peg's leading end (with its chamfer) lies past the hole's mouth when assembled: the relative
    travel, longer than the overlap when the peg passes through."""
    p_lo, p_hi = peg.interval_along(hole.origin, peg_direction, extend_chamfers=True)
    h_lo, h_hi = hole.interval_along(hole.origin, peg_direction)
    return p_hi - h_lo


def _check_parts(moving_part, fixed_part) -> None:
    if moving_part is None or fixed_part is None:
        raise AnnotationError("a task needs a moving part and a fixed part")
    if moving_part == fixed_part:
        raise AnnotationError("the faces belong to the same part '{}'; a task joins two parts".format(moving_part.Label))


def _direction(peg: Side, hole: Side) -> Vector:
    """The direction the peg travels into the hole: into the hole, along its axis."""
    mouth_out = hole.outward(hole.prim.open_end)
    tip_out = peg.outward(peg.prim.open_end)
    if hole.prim.open_end_rule == "material":  # a blind hole knows where its mouth is
        return geometry.unit(-mouth_out)
    if peg.prim.open_end_rule == "material":  # so does a peg with a head or a shoulder
        return geometry.unit(tip_out)
    if hole.prim.open_end_rule == "chamfer":  # a through hole's lead-in chamfer is its mouth
        return geometry.unit(-mouth_out)
    if peg.prim.open_end_rule == "chamfer":  # a hollow peg's (a bushing's) lead-in chamfer is its tip
        return geometry.unit(tip_out)
    # a through hole and a plain pin: the pin sticks out on the side it came from
    u = geometry.unit(hole.axis)
    p_lo, p_hi = peg.interval_along(hole.origin, u)
    h_lo, h_hi = hole.interval_along(hole.origin, u)
    lead = (h_lo + h_hi) / 2 - (p_lo + p_hi) / 2
    if abs(lead) > DISTANCE_TOLERANCE:
        return u if lead > 0 else -u
    return geometry.unit(-mouth_out)


def _axial_overlap(moving: Side, fixed: Side, direction: Vector) -> float:
    """How far the moving cylinder (its chamfers included) and the fixed one overlap along their common axis,
    in the assembled pose (negative: a gap)."""
    m_lo, m_hi = moving.interval_along(fixed.origin, direction, extend_chamfers=True)
    f_lo, f_hi = fixed.interval_along(fixed.origin, direction)
    return min(m_hi, f_hi) - max(m_lo, f_lo)


def _leading_end(side: Side, direction: Vector) -> str:
    return "lo" if side.outward("lo").dot(direction) > 0 else "hi"


def insert_parameters(moving: Side, fixed: Side, *, angular_tolerance: float = ANGULAR_TOLERANCE,
                      distance_tolerance: float = DISTANCE_TOLERANCE) -> dict:
    peg, hole, hole_on = _peg_and_hole(moving, fixed, "Insert", "a cylindrical peg face", "a cylindrical hole face")
    _check_coaxial(peg, hole, angular_tolerance, distance_tolerance)
    d, D = 2 * peg.prim.radius, 2 * hole.prim.radius
    if d > D:
        raise AnnotationError("the peg {} (diameter {:.4f} mm) is larger than the hole {} (diameter {:.4f} mm)"
                              .format(peg.label, d, hole.label, D))
    direction = _direction(peg, hole)
    overlap = _axial_overlap(peg, hole, direction)
    if overlap <= 1e-6:
        raise AnnotationError("the peg {} and the hole {} do not overlap along their axis in the assembled pose"
                              .format(peg.label, hole.label))
    peg_end = _leading_end(peg, direction)
    hole_end = _leading_end(hole, -direction)
    return {
        "PegDiameter": d, "HoleDiameter": D, "Clearance": D - d, "InsertionLength": overlap,
        "Travel": _travel(peg, hole, direction), "HoleOn": hole_on,
        "PegChamfer": peg.prim.end_chamfers.get(peg_end, 0.0),
        "HoleChamfer": hole.prim.end_chamfers.get(hole_end, 0.0),
        "AssemblyDirection": direction if hole_on == "fixed" else -direction,
    }


def place_parameters(moving: Side, fixed: Side, parts: list, *, angular_tolerance: float = ANGULAR_TOLERANCE,
                     distance_tolerance: float = DISTANCE_TOLERANCE) -> dict:
    _require(moving, ("plane",), None, "a planar face", "Place")
    _require(fixed, ("plane",), None, "a planar seat face", "Place")
    cos = moving.normal.dot(fixed.normal)
    angle = math.acos(max(-1.0, min(1.0, -cos)))
    if angle > angular_tolerance:
        raise AnnotationError("the faces {} and {} do not face each other: their normals are {:.3f} deg from "
                              "opposite (tolerance {:.3f} deg)".format(moving.label, fixed.label, math.degrees(angle),
                                                                       math.degrees(angular_tolerance)))
    gap = (moving.origin - fixed.origin).dot(fixed.normal)
    if abs(gap) > distance_tolerance:
        raise AnnotationError("the faces {} and {} are not in contact in the assembled pose: they are {:.4f} mm apart"
                              .format(moving.label, fixed.label, abs(gap)))
    face_m = geometry.global_element(moving.part, moving.subname)
    face_f = geometry.global_element(fixed.part, fixed.subname)
    try:
        area = face_m.common(face_f).Area
    except Exception as exc:  # an OCC boolean failure: say which faces, not just what OCC said
        raise AnnotationError("the contact area of {} and {} cannot be computed: {}".format(
            moving.label, fixed.label, exc)) from exc
    if area <= 1e-9:
        raise AnnotationError("the faces {} and {} do not overlap: their contact area is zero"
                              .format(moving.label, fixed.label))
    lateral = guide_clearance(moving.part, fixed.normal, parts, angular_tolerance, distance_tolerance)
    return {"SeatNormal": geometry.unit(fixed.normal), "ContactArea": area,
            "LateralClearance": -1.0 if lateral is None else lateral,
            "AssemblyDirection": geometry.unit(-fixed.normal)}


def axial_faces(part) -> list:
    """Every cylindrical face of a part, as Sides in the assembled pose."""
    shape = geometry.local_shape(part)
    out = []
    for name in geometry.element_names(shape, "Face"):
        fit = geometry.axial_fit(geometry.get_element(shape, name))
        if fit is not None and fit.kind == "cylinder":
            out.append(Side(part, name))
    return out


def guide_clearance(moving_part, axis: Vector, parts: list, angular_tolerance: float,
                    distance_tolerance: float) -> Optional[float]:
    """The smallest diametral clearance of coaxial pin/hole pairs between the moving part and the others,
    with axes along `axis`, that overlap in the assembled pose (None when nothing guides it)."""
    mine = [s for s in axial_faces(moving_part) if geometry.parallel(s.axis, axis, 1 - math.cos(angular_tolerance))]
    best = None
    for other in parts:
        if other == moving_part:
            continue
        for theirs in axial_faces(other):
            for a in mine:
                if a.prim.hole == theirs.prim.hole:
                    continue
                hole, peg = (a, theirs) if a.prim.hole else (theirs, a)
                try:
                    _check_coaxial(peg, hole, angular_tolerance, distance_tolerance)
                except AnnotationError:
                    continue
                u = geometry.unit(hole.axis)
                p_lo, p_hi = peg.interval_along(hole.origin, u)
                h_lo, h_hi = hole.interval_along(hole.origin, u)
                if min(p_hi, h_hi) - max(p_lo, h_lo) <= 1e-6 or peg.prim.radius > hole.prim.radius:
                    continue
                c = 2 * (hole.prim.radius - peg.prim.radius)
                best = c if best is None else min(best, c)
    return best


def screw_parameters(moving: Side, fixed: Side, pitch: Optional[float], *,
                     angular_tolerance: float = ANGULAR_TOLERANCE, distance_tolerance: float = DISTANCE_TOLERANCE) -> dict:
    shank, thread, hole_on = _peg_and_hole(moving, fixed, "Screw", "a cylindrical screw shank face",
                                           "a cylindrical threaded hole face")
    _check_coaxial(shank, thread, angular_tolerance, distance_tolerance)
    d, D = 2 * shank.prim.radius, 2 * thread.prim.radius
    if D > d * SCREW_HOLE_SLACK:
        raise AnnotationError("the hole {} (diameter {:.3f} mm) is a clearance hole for the shank {} (diameter "
                              "{:.3f} mm), not a threaded hole".format(thread.label, D, shank.label, d))
    nominal = max(d, D)  # a threaded hole is modelled at its nominal size, or at its minor diameter
    if pitch is None or pitch <= 0:
        pitch = ISO_COARSE_PITCH.get(round(nominal, 1))
        if pitch is None:
            raise AnnotationError("set the Pitch of the screw {} (diameter {:.3f} mm is no ISO coarse size)"
                                  .format(shank.label, nominal))
    direction = _direction(shank, thread)
    engagement = _axial_overlap(shank, thread, direction)
    if engagement <= 1e-6:
        raise AnnotationError("the screw {} does not reach into the threaded hole {} in the assembled pose"
                              .format(shank.label, thread.label))
    return {"NominalDiameter": nominal, "Pitch": float(pitch), "EngagementLength": engagement,
            "Travel": _travel(shank, thread, direction), "HoleOn": hole_on,
            "AssemblyDirection": direction if hole_on == "fixed" else -direction}


def compute(kind: str, moving_part, moving_subname: str, fixed_part, fixed_subname: str, *, pitch=None,
            parts=None, angular_tolerance: float = ANGULAR_TOLERANCE,
            distance_tolerance: float = DISTANCE_TOLERANCE) -> dict:
    """The task's parameters (mm, global directions) or an AnnotationError saying why the faces don't fit."""
    if kind not in TASK_KINDS:
        raise AnnotationError("task type must be one of {}, got '{}'".format(", ".join(TASK_KINDS), kind))
    _check_parts(moving_part, fixed_part)
    moving, fixed = Side(moving_part, moving_subname), Side(fixed_part, fixed_subname)
    tol = dict(angular_tolerance=angular_tolerance, distance_tolerance=distance_tolerance)
    if kind == "insert":
        return insert_parameters(moving, fixed, **tol)
    if kind == "place":
        return place_parameters(moving, fixed, parts if parts is not None else assembly_parts(moving_part.Document),
                                **tol)
    return screw_parameters(moving, fixed, pitch, **tol)


def assembly_parts(doc) -> list:
    """The parts of the assembly (leaf solids, links, link-array elements; never a container)."""
    return part_tree.assembly_parts(doc)


# --- the Task document object ---------------------------------------------------------------------

class TaskProxy(fr._Proxy):
    def execute(self, obj):
        update_task(obj)


def update_task(obj) -> Optional[str]:
    """Recompute a task's parameters from its frames; returns (and stores in Problem) why it fails, if it does."""
    mf, ff = obj.MovingFrame, obj.FixedFrame
    if mf is None or ff is None or mf.Part is None or ff.Part is None:
        obj.Problem = "its moving or fixed frame was deleted"
        return obj.Problem
    if mf.Stale or ff.Stale:
        obj.Problem = "its frame '{}' lost its element".format((mf if mf.Stale else ff).Label)
        return obj.Problem
    try:
        values = compute(obj.TaskType, mf.Part, mf.SubElement, ff.Part, ff.SubElement,
                         pitch=obj.Pitch if obj.Pitch > 0 else None,
                         angular_tolerance=obj.AngularTolerance, distance_tolerance=obj.DistanceTolerance)
    except AnnotationError as exc:
        obj.Problem = str(exc)
        return obj.Problem
    _add_computed_properties(obj)  # a task saved before they existed gets them here
    obj.HoleOn = values.pop("HoleOn", "fixed")
    for key, value in values.items():
        if key == "Pitch" and obj.Pitch > 0:
            continue
        setattr(obj, key, value)
    obj.Problem = ""
    if obj.TaskType != "place":
        _open_undecided_ends(obj)
    tf = obj.TaskFrame
    if tf is not None and tf.Part is not None:
        local = geometry.global_placement(tf.Part).Rotation.inverted().multVec(FreeCAD.Vector(obj.AssemblyDirection))
        if (tf.AlignZ - local).Length > 1e-9:
            tf.AlignZ = local
            fr.rebind_frame(tf)
    return None


def _open_undecided_ends(obj) -> None:
    """A through hole (or a plain pin) whose geometry does not say which end is open gets it from the task:
    the hole's frame at the mouth the peg enters, z out of the hole; the peg's at its tip, z along the travel."""
    peg_travel = FreeCAD.Vector(obj.AssemblyDirection) * (1.0 if obj.HoleOn != "moving" else -1.0)
    hole_frame = obj.FixedFrame if obj.HoleOn != "moving" else obj.MovingFrame
    for frame in (obj.MovingFrame, obj.FixedFrame, obj.TaskFrame):
        if frame is None or frame.Part is None or fr.primitive_of(frame).get("type") not in ("cylinder", "cone"):
            continue
        side = Side(frame.Part, frame.SubElement)
        if side.prim.open_end_rule != "default":
            continue
        is_hole = frame == hole_frame or (frame == obj.TaskFrame and obj.HoleOn == "moving")
        want = (lambda end: side.outward(end).dot(peg_travel) < 0) if is_hole else (
            lambda end: side.outward(end).dot(peg_travel) > 0)
        fr.set_open_end(frame, "lo" if want("lo") else "hi")


def _add_task_properties(obj, kind: str) -> None:
    add = fr._add
    add(obj, "App::PropertyString", fr.KIND_PROPERTY, "ARBench", "kind of ARBench object", "task", hidden=True)
    add(obj, "App::PropertyString", "TaskType", "Task", "insert, place or screw", kind, read_only=True)
    add(obj, "App::PropertyLink", "MovingFrame", "Task", "feature frame on the moving part's face")
    add(obj, "App::PropertyLink", "FixedFrame", "Task", "feature frame on the fixed part's face")
    add(obj, "App::PropertyLink", "TaskFrame", "Task", "instantaneous task frame for force control")
    add(obj, "App::PropertyLink", "GraspFrame", "Task", "where the gripper takes the moving part")
    add(obj, "App::PropertyLinkList", "After", "Task", "tasks that must be done before this one (user precedence)")
    add(obj, "App::PropertyFloat", "Pitch", "Screw", "thread pitch, mm per turn (0: ISO coarse)", 0.0)
    add(obj, "App::PropertyFloat", "AngularTolerance", "Task", "coaxial / parallel tolerance, rad", ANGULAR_TOLERANCE)
    add(obj, "App::PropertyFloat", "DistanceTolerance", "Task", "coaxial / contact tolerance, mm", DISTANCE_TOLERANCE)
    add(obj, "App::PropertyVector", "AssemblyDirection", "Task", "unit direction the moving part travels, global",
        read_only=True)
    add(obj, "App::PropertyVector", "SeatNormal", "Place", "outward normal of the seat face, global", read_only=True)
    add(obj, "App::PropertyString", "Problem", "Task", "why the task's faces no longer fit it", "", read_only=True)
    _add_computed_properties(obj)


def _add_computed_properties(obj) -> None:
    fr._add(obj, "App::PropertyString", "HoleOn", "Task", "which part carries the hole or the internal thread: "
            "fixed or moving (a pulley onto a shaft, a nut onto a bolt)", read_only=True)
    for name, (group, doc) in PARAMETER_PROPERTIES.items():
        fr._add(obj, "App::PropertyFloat", name, group, doc, read_only=True)


def _reuse_or_make_frame(part, subname: str):
    for o in fr.frames_of(part.Document, part, ("feature_frame",)):
        if o.SubElement == subname and not o.Stale:
            return o
    return fr.make_feature_frame(part, subname, role="feature")


def _refuse_duplicate(doc, moving_part, moving_subname: str, fixed_part, fixed_subname: str) -> None:
    """The planner takes one task per moving part, and two tasks on one pair of faces are one task twice."""
    faces = {(moving_part.Name, moving_subname), (fixed_part.Name, fixed_subname)}
    for t in [o for o in doc.Objects if fr.arbench_kind(o) == "task"]:
        mf, ff = t.MovingFrame, t.FixedFrame
        if mf is None or ff is None or mf.Part is None or ff.Part is None:
            continue
        if {(mf.Part.Name, mf.SubElement), (ff.Part.Name, ff.SubElement)} == faces:
            raise AnnotationError("task '{}' already joins {}.{} and {}.{}".format(
                t.Label, moving_part.Label, moving_subname, fixed_part.Label, fixed_subname))
        if mf.Part == moving_part:
            raise AnnotationError("part '{}' is already moved by task '{}'; the planner takes one task per moving "
                                  "part".format(moving_part.Label, t.Label))


def make_task(kind: str, moving_part, moving_subname: str, fixed_part, fixed_subname: str, *,
              name: Optional[str] = None, pitch: Optional[float] = None, grasp=None,
              angular_tolerance: float = ANGULAR_TOLERANCE, distance_tolerance: float = DISTANCE_TOLERANCE):
    """Create an Insert, Place or Screw task between two faces; refuse faces that don't fit with a message.

    It creates (or reuses) the feature frames on both faces and the task frame on the moving face.
    A refused task leaves nothing behind: every check runs first, and a late failure removes what was made.
    """
    if pitch is not None and pitch <= 0:
        raise AnnotationError("the pitch of task '{}' must be positive, got {}".format(name or kind, pitch))
    values = compute(kind, moving_part, moving_subname, fixed_part, fixed_subname, pitch=pitch,
                     angular_tolerance=angular_tolerance, distance_tolerance=distance_tolerance)
    doc = moving_part.Document
    _refuse_duplicate(doc, moving_part, moving_subname, fixed_part, fixed_subname)
    if grasp is None:
        grasps = fr.frames_of(doc, moving_part, ("grasp_frame",))
        grasp = grasps[0] if grasps else None
    elif fr.arbench_kind(grasp) != "grasp_frame" or grasp.Part != moving_part:
        raise AnnotationError("'{}' is not a grasp frame of the moving part '{}'".format(
            getattr(grasp, "Label", grasp), moving_part.Label))
    name = name or "{}_{}".format(kind, fr.object_name(moving_part))
    before = {o.Name for o in doc.Objects}
    try:
        moving_frame = _reuse_or_make_frame(moving_part, moving_subname)
        fixed_frame = _reuse_or_make_frame(fixed_part, fixed_subname)
        task_frame = fr.make_feature_frame(moving_part, moving_subname, role="task", name="{}_task".format(name))
        obj = fr._new_object(doc, name, TaskProxy)
        _add_task_properties(obj, kind)
        obj.MovingFrame, obj.FixedFrame, obj.TaskFrame, obj.GraspFrame = moving_frame, fixed_frame, task_frame, grasp
        obj.AngularTolerance, obj.DistanceTolerance = float(angular_tolerance), float(distance_tolerance)
        obj.Pitch = float(pitch) if pitch is not None else float(values.get("Pitch", 0.0))
        problem = update_task(obj)
        if problem:
            raise AnnotationError(problem)
        fr._attach_view(obj, "task")
    except Exception:
        for o in reversed(list(doc.Objects)):
            if o.Name not in before:
                doc.removeObject(o.Name)
        raise
    return obj


def set_precedence(before, after) -> None:
    """Record that task `before` must be done before task `after` (a user precedence)."""
    for t in (before, after):
        if fr.arbench_kind(t) != "task":
            raise AnnotationError("'{}' is not an ARBench task".format(getattr(t, "Label", t)))
    if before == after:
        raise AnnotationError("a task cannot precede itself ('{}')".format(before.Label))
    if before not in after.After:
        after.After = list(after.After) + [before]
