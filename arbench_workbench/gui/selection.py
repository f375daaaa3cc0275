"""Which selections fit which command: pure functions over the current selection.

A selection is a list of `Pick`s, one per selected sub-element (or per whole object when no sub-element is
selected), in the order the user picked them. The commands' IsActive and Activated both use these
functions, so a command is active exactly when it would accept the selection.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

ANNOTATION_KINDS = ("part_frame", "feature_frame", "grasp_frame", "task_frame", "task", "symmetry")
FRAME_KINDS = ("part_frame", "feature_frame", "grasp_frame", "task_frame")
OFFSET_FRAME_KINDS = ("feature_frame", "grasp_frame", "task_frame")  # a part frame is the part's placement
ELEMENT_PREFIXES = ("Vertex", "Edge", "Face")


@dataclass(frozen=True)
class Pick:
    """One selected thing: a document object and, when one was picked, a sub-element of it."""

    obj: Any
    subname: str = ""
    point: Optional[Any] = None  # the picked point (FreeCAD.Vector, global) or None


def picks_from_selection_ex(selection_ex) -> list[Pick]:
    """Flatten FreeCADGui.Selection.getSelectionEx() into picks, keeping the picking order."""
    picks: list[Pick] = []
    for sel in selection_ex:
        names = list(sel.SubElementNames)
        if not names:
            picks.append(Pick(sel.Object))
            continue
        points = list(getattr(sel, "PickedPoints", []) or [])
        for i, name in enumerate(names):
            picks.append(Pick(sel.Object, name, points[i] if i < len(points) else None))
    return picks


def current_picks() -> list[Pick]:
    """The picks of the GUI's current selection (empty when there is no GUI or document)."""
    import FreeCAD
    import FreeCADGui

    if FreeCAD.ActiveDocument is None:
        return []
    return picks_from_selection_ex(FreeCADGui.Selection.getSelectionEx())


def annotation_kind(obj) -> Optional[str]:
    """The ARBench kind of `obj` (one of ANNOTATION_KINDS), or None for anything else."""
    from arbench_workbench import core

    for kind in ANNOTATION_KINDS:
        if core.is_arbench_object(obj, kind):
            return kind
    return None


def is_part(obj) -> bool:
    """True for a document object with a non-empty shape that is not an ARBench annotation."""
    shape = getattr(obj, "Shape", None)
    if shape is None or getattr(shape, "isNull", lambda: True)():
        return False
    return annotation_kind(obj) is None


def _key(obj) -> tuple[str, str]:
    return obj.Document.Name, obj.Name


def element_type(subname: str) -> str:
    """'Vertex', 'Edge', 'Face' or '' for the last element of a (possibly dotted) sub-element name."""
    leaf = subname.rsplit(".", 1)[-1]
    for prefix in ELEMENT_PREFIXES:
        if leaf.startswith(prefix) and leaf[len(prefix):].isdigit():
            return prefix
    return ""


def one_part(picks: list[Pick]):
    """The single part the picks are on (sub-elements allowed), or None."""
    objects = {_key(p.obj): p.obj for p in picks}
    if len(objects) != 1:
        return None
    (obj,) = objects.values()
    return obj if is_part(obj) else None


def one_element(picks: list[Pick]) -> Optional[Pick]:
    """The single picked vertex, edge or face of a part, or None."""
    if len(picks) != 1:
        return None
    (pick,) = picks
    return pick if element_type(pick.subname) and is_part(pick.obj) else None


def two_faces_on_two_parts(picks: list[Pick]) -> Optional[tuple[Pick, Pick]]:
    """(moving, fixed) when exactly two faces of two different parts are picked, in picking order."""
    if len(picks) != 2:
        return None
    moving, fixed = picks
    if _key(moving.obj) == _key(fixed.obj):
        return None
    if not all(element_type(p.subname) == "Face" and is_part(p.obj) for p in picks):
        return None
    return moving, fixed


def part_and_optional_frame(picks: list[Pick]):
    """(part, frame or None) for a symmetry: one part, plus at most one frame object, or None."""
    frames = [p.obj for p in picks if annotation_kind(p.obj) in FRAME_KINDS]
    others = [p for p in picks if annotation_kind(p.obj) is None]
    if len({_key(f) for f in frames}) > 1:
        return None
    part = one_part(others)
    if part is None:
        return None
    return part, (frames[0] if frames else None)


def one_frame(picks: list[Pick], kinds=OFFSET_FRAME_KINDS):
    """The single frame object (of one of `kinds`) picked, or None."""
    objects = {_key(p.obj): p.obj for p in picks}
    if len(objects) != 1:
        return None
    (obj,) = objects.values()
    return obj if annotation_kind(obj) in kinds else None


def two_tasks(picks: list[Pick]):
    """(first, second) when exactly two different tasks are picked, in picking order, or None."""
    objects = list({_key(p.obj): p.obj for p in picks}.values())
    if len(objects) != 2 or len(picks) != 2:
        return None
    return tuple(objects) if all(annotation_kind(o) == "task" for o in objects) else None


def frame_and_element(picks: list[Pick]):
    """(frame, pick of an element of the frame's part): a frame to re-bind and where to, or None."""
    frames = [p.obj for p in picks if annotation_kind(p.obj) in OFFSET_FRAME_KINDS]
    elements = [p for p in picks if annotation_kind(p.obj) is None and element_type(p.subname)]
    if len(picks) != 2 or len(frames) != 1 or len(elements) != 1:
        return None
    frame, element = frames[0], elements[0]
    return (frame, element) if frame.Part is not None and _key(frame.Part) == _key(element.obj) else None
