"""What a part is in a document with containers and links: a leaf shape at its global placement.

- `App::Part` containers and groups are never parts; the solids inside them are, at the placement the
  containers around them give.
- An `App::Link` is one rigid part (the shape it links to, at the link's placement); a link array is not
  a part, each of its elements is.
- A shape consumed by another shape feature (a Cut's base, a Body's features) is not a part.

A part's frame is the placement of its global shape: for a `Part::Feature` that is its Placement composed
with its containers', for a link the link's own placement composed with its containers'.
"""
from __future__ import annotations

import FreeCAD
import Part

KIND_PROPERTY = "ArbenchKind"
CONTAINER_TYPES = ("App::Part", "App::DocumentObjectGroup", "App::LinkGroup")
LINK_TYPES = ("App::Link", "App::LinkElement", "App::LinkPython")


def _is_annotation(obj) -> bool:
    try:
        return KIND_PROPERTY in obj.PropertiesList
    except Exception:  # a deleted object raises on any access
        return True


def is_container(obj) -> bool:
    return any(obj.isDerivedFrom(t) for t in CONTAINER_TYPES)


def is_link(obj) -> bool:
    return obj.TypeId in LINK_TYPES


def link_elements(obj) -> list:
    """The elements of a link array (empty for a plain link or any other object)."""
    return list(getattr(obj, "ElementList", None) or []) if is_link(obj) else []


def structural_parent(obj):
    """The container whose Group holds obj, or the link array whose element it is (None at the top)."""
    for parent in obj.InList:
        if _is_annotation(parent):
            continue
        if is_container(parent) and obj in (getattr(parent, "Group", None) or []):
            return parent
        if obj in link_elements(parent):
            return parent
    return None


def path_of(obj) -> tuple:
    """(top-level object, sub-object path) of obj in the document's tree, e.g. (asm, "BOLT.SOLID.")."""
    chain = [obj]
    parent = structural_parent(obj)
    while parent is not None and parent not in chain:
        chain.insert(0, parent)
        parent = structural_parent(parent)
    return chain[0], "".join(o.Name + "." for o in chain[1:])


def global_shape(obj):
    """The part's shape in the assembly (document) frame; its Placement is the part frame."""
    root, sub = path_of(obj)
    return Part.getShape(root, sub, needSubElement=False, transform=True)


def global_placement(obj) -> FreeCAD.Placement:
    """The part frame in the assembly frame: obj's placement composed with every container or link around it."""
    if _is_annotation(obj) or not _has_shape(obj):
        getter = getattr(obj, "getGlobalPlacement", None)
        return FreeCAD.Placement(getter() if getter is not None else obj.Placement)
    return FreeCAD.Placement(global_shape(obj).Placement)


def local_shape(obj):
    """The part's shape expressed in its own part frame."""
    shape = global_shape(obj).copy()
    shape.Placement = FreeCAD.Placement()
    return shape


def _has_shape(obj) -> bool:
    return is_link(obj) or getattr(obj, "Shape", None) is not None


def has_shape(obj) -> bool:
    """obj has a non-empty shape (a broken link or a deleted object has none)."""
    try:
        return _has_shape(obj) and not global_shape(obj).isNull()
    except Exception:  # a broken link or an object without geometry
        return False


def has_solids(obj) -> bool:
    return has_shape(obj) and bool(global_shape(obj).Solids)


def visible(obj) -> bool:
    """obj is shown, and so is every container around it."""
    while obj is not None:
        if not getattr(obj, "Visibility", True):
            return False
        obj = structural_parent(obj)
    return True


def _consumed(obj) -> bool:
    """obj is the input of another shape feature (a Cut's base, a feature inside a Body)."""
    for user in obj.InList:
        if _is_annotation(user) or is_container(user) or is_link(user):
            continue
        if getattr(user, "Shape", None) is not None:
            return True
    return False


def assembly_parts(doc, *, visible_only: bool = False) -> list:
    """The parts of the assembly, in document order: leaf solids, links and link-array elements."""
    out = []
    for obj in doc.Objects:
        if _is_annotation(obj) or is_container(obj) or link_elements(obj):
            continue
        if not is_link(obj) and (getattr(obj, "Shape", None) is None or _consumed(obj)):
            continue
        if not has_solids(obj) or (visible_only and not visible(obj)):
            continue
        out.append(obj)
    return out
