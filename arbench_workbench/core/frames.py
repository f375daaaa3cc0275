"""Frame objects: PartFrame, FeatureFrame (roles feature, grasp, task) and the Symmetry annotation.

Each is an `App::FeaturePython` whose proxy is a class of this module. A frame stores its pose in the
part frame (`PoseInPart`), the attributes of the primitive it sits on and that primitive's geometric
signature; on every recompute it re-binds to the element that matches the signature, so a topological
renaming of the part does not move it to the wrong face.
"""
from __future__ import annotations

import json
from typing import Optional

import FreeCAD

from arbench_workbench.core import geometry
from arbench_workbench.core import parts as part_tree
from arbench_workbench.core.errors import AnnotationError, Problem

KIND_PROPERTY = "ArbenchKind"
FRAME_KINDS = ("part_frame", "feature_frame", "grasp_frame", "task_frame")
ALL_KINDS = FRAME_KINDS + ("task", "symmetry")
ROLE_KINDS = {"feature": "feature_frame", "grasp": "grasp_frame", "task": "task_frame"}
DEFAULT_AXIS_LENGTH = 20.0  # mm, for a part without a size
AXIS_FRACTION = 0.25  # a frame's drawn axes: this fraction of its part's bounding-box diagonal


class _Proxy:
    """Common proxy behaviour: no Python state is saved; everything lives in properties."""

    def __init__(self, obj):
        obj.Proxy = self

    def __getstate__(self):  # FreeCAD 0.20
        return None

    def __setstate__(self, state):
        return None

    def dumps(self):  # FreeCAD 1.0 and later
        return None

    def loads(self, state):
        return None


def _add(obj, kind: str, name: str, group: str, doc: str, value=None, *, read_only: bool = False, hidden: bool = False):
    if name not in obj.PropertiesList:
        obj.addProperty(kind, name, group, doc)
    if value is not None:
        setattr(obj, name, value)
    if read_only or hidden:
        obj.setEditorMode(name, 2 if hidden else 1)


def _add_frame_properties(obj, kind: str, role: str) -> None:
    _add(obj, "App::PropertyString", KIND_PROPERTY, "ARBench", "kind of ARBench object", kind, hidden=True)
    # a global link: the part may sit inside an App::Part container, outside the frame's scope
    _add(obj, "App::PropertyLinkGlobal", "Part", "Frame", "the part this frame belongs to")
    _add(obj, "App::PropertyString", "SubElement", "Frame", "vertex, edge or face of the part the frame sits on")
    _add(obj, "App::PropertyString", "Role", "Frame", "part, feature, grasp or task", role, read_only=True)
    _add(obj, "App::PropertyPlacement", "PoseInPart", "Frame", "pose relative to the part frame", read_only=True)
    _add(obj, "App::PropertyPlacement", "Placement", "Frame", "global pose, kept = part's global placement * PoseInPart",
         read_only=True)
    _add(obj, "App::PropertyPlacement", "Offset", "Frame", "user offset, in the frame's own axes (translation + rotation)")
    _add(obj, "App::PropertyFloat", "EdgeParameter", "Frame", "position along a straight edge, 0..1", 0.5)
    _add(obj, "App::PropertyVector", "PickedPoint", "Frame", "picked point in the part frame (free-form elements)")
    _add(obj, "App::PropertyBool", "UsePickedPoint", "Frame", "place free-form frames at PickedPoint", False)
    _add(obj, "App::PropertyVector", "AlignZ", "Frame", "if non-zero: turn the frame so z points here (part frame)")
    _add(obj, "App::PropertyBool", "Stale", "Frame", "the CAD element was lost; the pose is the last known one",
         False, read_only=True)
    _add(obj, "App::PropertyString", "Problem", "Frame", "why the frame is stale", "", read_only=True)
    _add(obj, "App::PropertyFloat", "AxisLength", "Display", "length of the drawn axes, mm", DEFAULT_AXIS_LENGTH)
    _add(obj, "App::PropertyString", "PrimitiveType", "Primitive", "type of the element", "", read_only=True)
    _add(obj, "App::PropertyString", "Primitive", "Primitive", "attributes of the element (JSON, part frame, mm)",
         "", read_only=True)
    _add(obj, "App::PropertyString", "Signature", "Primitive", "geometric signature used to re-bind (JSON)",
         "", hidden=True)


class FrameProxy(_Proxy):
    """Proxy of every frame; the object's `ArbenchKind` says which kind it is."""

    def execute(self, obj):
        rebind_frame(obj)


class SymmetryProxy(_Proxy):
    def execute(self, obj):
        return None


# --- queries --------------------------------------------------------------------------------------

def arbench_kind(obj) -> Optional[str]:
    try:
        kind = obj.getPropertyByName(KIND_PROPERTY) if KIND_PROPERTY in obj.PropertiesList else None
    except Exception:  # a deleted object raises on any access
        return None
    return kind if kind in ALL_KINDS else None


def is_arbench_object(obj, kind: Optional[str] = None) -> bool:
    """True when obj is an ARBench annotation (of the given kind, if any)."""
    found = arbench_kind(obj)
    return found is not None and (kind is None or found == kind)


def frames_of(doc, part=None, kinds=FRAME_KINDS) -> list:
    return [o for o in doc.Objects if arbench_kind(o) in kinds and (part is None or o.Part == part)]


def part_frame_of(part):
    for o in frames_of(part.Document, part, ("part_frame",)):
        return o
    return None


def primitive_of(frame) -> dict:
    return json.loads(frame.Primitive) if frame.Primitive else {}


def object_name(obj) -> str:
    """The name an object has in the package: its label when that is a valid name, else its internal name."""
    import re

    label = obj.Label
    return label if re.match(r"^[A-Za-z_][A-Za-z0-9_.\-]*$", label) and len(label) <= 128 else obj.Name


# --- creation -------------------------------------------------------------------------------------

def _check_part(part) -> None:
    if part is None or not part_tree.has_shape(part):
        raise AnnotationError("'{}' is not a part with a shape".format(getattr(part, "Label", part)))
    if arbench_kind(part) is not None:
        raise AnnotationError("'{}' is an ARBench annotation, not a part".format(part.Label))


def axis_length_for(part) -> float:
    """The drawn axis length for frames on a part: a fraction of its size, so they show on any scale."""
    try:
        return max(1.0, round(AXIS_FRACTION * part_tree.global_shape(part).BoundBox.DiagonalLength, 1))
    except Exception:  # no shape yet
        return DEFAULT_AXIS_LENGTH


def _new_object(doc, name: str, proxy_class):
    obj = doc.addObject("App::FeaturePython", name)
    proxy_class(obj)
    if obj.Name != name:  # FreeCAD appends digits when the name is taken; the label keeps the wish
        obj.Label = name
    return obj


def _attach_view(obj, kind: str) -> None:
    if not FreeCAD.GuiUp:
        return
    try:
        from arbench_workbench.gui import view_providers
    except ImportError as exc:
        raise AnnotationError("the ARBench GUI view providers cannot be loaded: {}".format(exc)) from exc
    view_providers.attach(obj, kind)


def _to_offset(offset) -> FreeCAD.Placement:
    """A Placement, or (dx, dy, dz[, roll, pitch, yaw]) in mm and degrees, in the frame's own axes."""
    if offset is None:
        return FreeCAD.Placement()
    if isinstance(offset, FreeCAD.Placement):
        return offset
    values = [float(v) for v in offset]
    if len(values) not in (3, 6):
        raise AnnotationError("offset must be a Placement or (dx, dy, dz[, roll, pitch, yaw])")
    roll, pitch, yaw = values[3:] if len(values) == 6 else (0.0, 0.0, 0.0)
    return FreeCAD.Placement(FreeCAD.Vector(*values[:3]), FreeCAD.Rotation(yaw, pitch, roll))


def make_part_frame(part, *, fixed: Optional[bool] = None, material: Optional[str] = None,
                    density: Optional[float] = None, name: Optional[str] = None):
    """The part's own frame (its Placement). It also carries Fixed, MaterialName and Density (kg/m^3);
    calling it again on the same part returns the same frame, with the given values changed."""
    _check_part(part)
    existing = part_frame_of(part)
    obj = existing or _new_object(part.Document, name or "{}_frame".format(object_name(part)), FrameProxy)
    if existing is None:
        _add_frame_properties(obj, "part_frame", "part")
        _add(obj, "App::PropertyBool", "Fixed", "Part", "mounted on the fixture; never moved by the robot", False)
        _add(obj, "App::PropertyString", "MaterialName", "Part", "material name", "")
        _add(obj, "App::PropertyFloat", "Density", "Part", "density in kg/m^3 (0: unknown)", 0.0)
        obj.Part = part
        obj.AxisLength = axis_length_for(part)
    if fixed is not None:
        obj.Fixed = bool(fixed)
    if material is not None:
        obj.MaterialName = material
    if density is not None:
        if density <= 0:
            raise AnnotationError("density of '{}' must be positive (kg/m^3), got {}".format(part.Label, density))
        obj.Density = float(density)
    rebind_frame(obj)
    if existing is None:
        _attach_view(obj, "part_frame")
    return obj


def make_feature_frame(part, subname: str, *, role: str = "feature", name: Optional[str] = None, offset=None,
                       edge_parameter: float = 0.5, picked_point=None, approach=None):
    """A frame on a vertex, edge or face of `part`, placed by the paper's rules.

    picked_point is global (as the GUI reports it). role is "feature", "grasp" or "task".
    Every check runs before the object is made, so a refused frame leaves nothing behind.
    """
    _check_part(part)
    if role not in ROLE_KINDS:
        raise AnnotationError("role must be one of {}, got '{}'".format(sorted(ROLE_KINDS), role))
    shape = geometry.local_shape(part)
    local_pick = None
    if picked_point is not None:
        local_pick = geometry.global_placement(part).inverse().multVec(FreeCAD.Vector(*picked_point))
    try:
        prim = geometry.classify(shape, subname, edge_parameter=float(edge_parameter), picked_point=local_pick)
    except ValueError as exc:
        raise AnnotationError("part '{}': {}".format(part.Label, exc)) from exc
    except Exception as exc:  # OCC failures on odd geometry: name the element
        raise AnnotationError("part '{}': {} cannot be classified: {}".format(part.Label, subname, exc)) from exc
    approach_vector = None
    if role == "grasp" and approach is not None:
        approach_vector = FreeCAD.Vector(*approach)
        if approach_vector.Length < 1e-9:
            raise AnnotationError("grasp approach direction must not be zero")
    offset_placement = _to_offset(offset)
    kind = ROLE_KINDS[role]
    obj = _new_object(part.Document, name or "{}_{}".format(object_name(part), subname), FrameProxy)
    try:
        _add_frame_properties(obj, kind, role)
        if role == "grasp":
            _add(obj, "App::PropertyVector", "Approach", "Grasp", "approach direction, in the frame's own axes",
                 FreeCAD.Vector(0, 0, -1))
            if approach_vector is not None:
                obj.Approach = geometry.unit(approach_vector)
        obj.Part = part
        obj.AxisLength = axis_length_for(part) * (0.6 if role == "task" else 1.0)  # a task frame: inside
        obj.SubElement = subname
        obj.EdgeParameter = float(edge_parameter)
        obj.Offset = offset_placement
        if local_pick is not None:
            obj.PickedPoint = local_pick
            obj.UsePickedPoint = True
        obj.Signature = json.dumps(geometry.signature(prim), sort_keys=True)
        _apply(obj, prim)
        _attach_view(obj, kind)
    except Exception:
        part.Document.removeObject(obj.Name)
        raise
    return obj


def make_grasp_frame(part, subname: str, *, approach=None, name: Optional[str] = None, offset=None):
    """A grasp frame: where the gripper takes the part; approach is in the frame's axes (default -z)."""
    return make_feature_frame(part, subname, role="grasp", name=name, offset=offset, approach=approach)


def set_symmetry(part, kind: str, *, frame=None, order: Optional[int] = None, name: Optional[str] = None):
    """Annotate the part's rotational symmetry about the z of `frame` (default: the part frame)."""
    _check_part(part)
    if kind not in ("axisymmetric", "n_fold"):
        raise AnnotationError("symmetry kind must be 'axisymmetric' or 'n_fold', got '{}'".format(kind))
    if kind == "n_fold" and (order is None or int(order) < 2):
        raise AnnotationError("n_fold symmetry of '{}' needs an order of at least 2".format(part.Label))
    if kind == "axisymmetric" and order is not None:
        raise AnnotationError("axisymmetric symmetry takes no order")
    if frame is None:
        frame = part_frame_of(part) or make_part_frame(part)
    if not is_arbench_object(frame) or arbench_kind(frame) not in FRAME_KINDS or frame.Part != part:
        raise AnnotationError("symmetry frame '{}' is not a frame of part '{}'".format(
            getattr(frame, "Label", frame), part.Label))
    existing = [o for o in part.Document.Objects if arbench_kind(o) == "symmetry" and o.Part == part]
    obj = existing[0] if existing else _new_object(part.Document, name or "{}_symmetry".format(object_name(part)),
                                                   SymmetryProxy)
    if not existing:
        _add(obj, "App::PropertyString", KIND_PROPERTY, "ARBench", "kind of ARBench object", "symmetry", hidden=True)
        _add(obj, "App::PropertyLink", "Part", "Symmetry", "the symmetric part")
        _add(obj, "App::PropertyLink", "Frame", "Symmetry", "frame whose z is the symmetry axis")
        _add(obj, "App::PropertyString", "Kind", "Symmetry", "axisymmetric or n_fold")
        _add(obj, "App::PropertyInteger", "Order", "Symmetry", "n for n-fold symmetry (0 otherwise)", 0)
        obj.Part = part
    obj.Frame = frame
    obj.Kind = kind
    obj.Order = int(order or 0)
    if not existing:
        _attach_view(obj, "symmetry")
    return obj


def set_frame_offset(frame, offset) -> None:
    """Set a frame's user offset (a Placement, or (dx, dy, dz[, roll, pitch, yaw]) in mm and degrees) and re-pose it."""
    if arbench_kind(frame) not in ("feature_frame", "grasp_frame", "task_frame"):
        raise AnnotationError("'{}' is not a feature, grasp or task frame".format(getattr(frame, "Label", frame)))
    frame.Offset = _to_offset(offset)
    rebind_frame(frame)


# --- pose computation and re-binding -------------------------------------------------------------

def _classify(obj, shape, subname: str):
    picked = obj.PickedPoint if obj.UsePickedPoint else None
    return geometry.classify(shape, subname, edge_parameter=obj.EdgeParameter, picked_point=picked)


def _apply(obj, prim) -> None:
    """Store a primitive's attributes and the frame pose the rules give, with OpenEnd, AlignZ and Offset applied."""
    open_end = getattr(obj, "OpenEnd", "")
    if open_end and prim.open_end_rule == "default":  # the geometry left it open; the task decided
        prim = geometry.open_at(prim, open_end)
    pose = FreeCAD.Placement(prim.pose)
    align = FreeCAD.Vector(obj.AlignZ)
    if align.Length > 1e-9:
        z = pose.Rotation.multVec(FreeCAD.Vector(0, 0, 1))
        pose = FreeCAD.Placement(pose.Base, FreeCAD.Rotation(z, geometry.unit(align)).multiply(pose.Rotation))
    pose = pose.multiply(FreeCAD.Placement(obj.Offset))
    obj.PrimitiveType = prim.type
    obj.Primitive = json.dumps(prim.as_dict(), sort_keys=True)
    obj.PoseInPart = pose
    obj.Stale = False
    obj.Problem = ""
    _set_candidates(obj, [])
    _update_placement(obj)


def _update_placement(obj) -> None:
    if obj.Part is not None:
        obj.Placement = geometry.global_placement(obj.Part).multiply(FreeCAD.Placement(obj.PoseInPart))


def set_open_end(obj, end: str) -> None:
    """Put an axial frame at the end ("lo"/"hi") its task enters or leads with, when its geometry does not say.

    The property is added only when a task needs it, so frames the geometry decides are saved as before."""
    if getattr(obj, "OpenEnd", "") == end:
        return
    if not hasattr(obj, "OpenEnd"):
        _add(obj, "App::PropertyString", "OpenEnd", "Frame", "lo or hi: the end of a through cylinder its task "
             "enters (a hole's mouth) or leads with (a peg's tip), used when the geometry leaves it open", "",
             read_only=True)
    obj.OpenEnd = end
    rebind_frame(obj)


def rebind_frame(obj, shape=None) -> Optional[Problem]:
    """Re-bind one frame to the element matching its signature; mark it stale when none matches."""
    part = obj.Part
    if part is None:
        obj.Stale = True
        obj.Problem = "its part was deleted"
        return Problem("error", obj.Name, "frame '{}' has lost its part".format(obj.Label))
    if arbench_kind(obj) == "part_frame":
        obj.PoseInPart = FreeCAD.Placement()
        _update_placement(obj)
        return None
    if not part_tree.has_shape(part):
        return _stale(obj, "part '{}' has no shape".format(part.Label))
    shape = shape if shape is not None else geometry.local_shape(part)
    sig = json.loads(obj.Signature) if obj.Signature else None
    name = obj.SubElement
    kind = geometry.element_kind(name)
    if sig is None:
        return _stale(obj, "it has no geometric signature")
    current = _try_classify(obj, shape, name)
    if current is not None and geometry.same_geometry(sig, geometry.signature(current)) and _same_size(
            sig, geometry.signature(current)):
        best = current
    else:
        candidates = _matching(obj, shape, sig, kind)
        if not candidates:
            return _stale(obj, "no {} of part '{}' matches its element {} any more".format(
                kind.lower(), part.Label, name))
        whole = [c for c in candidates if _same_size(sig, geometry.signature(c[2]))]
        if len(candidates) > 1 and not whole:  # the element was split (a groove across a bore): ask the user
            return _stale(obj, "its element {} was split: {} of part '{}' now share its geometry; "
                          "Rebind it to one".format(name, ", ".join(c[1] for c in candidates), part.Label),
                          candidates=[c[1] for c in candidates])
        candidates.sort(key=lambda c: (c[0], c[1]))
        _, name, best = candidates[0]
        obj.SubElement = name
    _apply(obj, best)
    return None


SPLIT_SIZE_TOLERANCE = 0.01  # relative: an element this much smaller than it was may be one piece of it


def _same_size(sig: dict, other: dict) -> bool:
    a, b = sig.get("size"), other.get("size")
    return a is None or b is None or abs(a - b) <= SPLIT_SIZE_TOLERANCE * max(abs(a), 1e-9)


def _matching(obj, shape, sig: dict, kind: str) -> list:
    """(mismatch, element name, primitive) of every element of the same kind with the signature's geometry."""
    out = []
    for other in geometry.element_names(shape, kind):
        if not geometry.could_be(shape, other, sig["type"]):
            continue
        prim = _try_classify(obj, shape, other)
        if prim is not None:
            prim_sig = geometry.signature(prim)
            if geometry.same_geometry(sig, prim_sig):
                out.append((geometry.mismatch(sig, prim_sig), other, prim))
    return out


def rebind_to(frame, subname: str) -> None:
    """Point a frame at another element of its part (the repair of a stale frame) and refresh its signature.

    Its tasks and precedences stay as they are; a task frame on the same old element moves with it.
    """
    if arbench_kind(frame) not in ("feature_frame", "grasp_frame", "task_frame"):
        raise AnnotationError("'{}' is not a feature, grasp or task frame".format(getattr(frame, "Label", frame)))
    part = frame.Part
    if part is None or not part_tree.has_shape(part):
        raise AnnotationError("frame '{}' has no part to re-bind to".format(frame.Label))
    try:
        prim = _classify(frame, geometry.local_shape(part), subname)
    except Exception as exc:  # ValueError for a bad name, OCC errors on odd geometry
        raise AnnotationError("part '{}': {} cannot be classified: {}".format(part.Label, subname, exc)) from exc
    old = frame.SubElement
    followers = [t.TaskFrame for t in part.Document.Objects if arbench_kind(t) == "task" and t.MovingFrame == frame
                 and t.TaskFrame is not None and t.TaskFrame.SubElement == old]
    for f in [frame] + followers:
        f.SubElement = subname
        f.Signature = json.dumps(geometry.signature(prim), sort_keys=True)
        _apply(f, prim)


def _set_candidates(obj, names: list) -> None:
    if names or "Candidates" in obj.PropertiesList:
        _add(obj, "App::PropertyStringList", "Candidates", "Frame", "elements a stale frame may be re-bound to",
             read_only=True)
        obj.Candidates = list(names)


def _try_classify(obj, shape, name):
    try:
        return _classify(obj, shape, name)
    except Exception:  # any element that cannot be classified (OCC errors included) is simply no match
        return None


def _stale(obj, why: str, candidates: Optional[list] = None) -> Problem:
    obj.Stale = True
    obj.Problem = why
    _set_candidates(obj, candidates or [])
    _update_placement(obj)
    return Problem("error", obj.Name, "frame '{}' lost its element: {}".format(obj.Label, why))


def rebind(doc) -> list:
    """Re-bind every frame of the document; returns a Problem for each frame that lost its element."""
    problems = []
    shapes = {}
    for obj in frames_of(doc):
        part = obj.Part
        shape = None
        if part is not None and part_tree.has_shape(part):
            shape = shapes.setdefault(part.Name, geometry.local_shape(part))
        problem = rebind_frame(obj, shape)
        if problem is not None:
            problems.append(problem)
    return problems
