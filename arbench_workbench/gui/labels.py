"""Which frame labels are drawn: a frame's name shows while the frame or its part is selected or under the
pointer (or always, with the frame's `ShowLabel` view property), so that the names of frames sitting close
together do not pile up into an unreadable cluster in the default view.
"""
from __future__ import annotations

_observer = None


class _HighlightObserver:
    """Follows FreeCAD's selection and preselection, and redraws the labels whenever what is highlighted changes."""

    def __init__(self):
        self.preselected: dict[str, set[str]] = {}
        self.shown: dict[str, frozenset[str]] = {}

    def names(self, doc_name: str) -> frozenset[str]:
        import FreeCADGui

        names = set(self.preselected.get(doc_name, ()))
        for sel in FreeCADGui.Selection.getSelectionEx(doc_name, 0):
            names.add(sel.ObjectName)
            for sub in sel.SubElementNames:
                names.update(sub.split("."))  # a path through containers names each object on it
        return frozenset(names)

    def changed(self, doc_name: str) -> None:
        names = self.names(doc_name)
        if self.shown.get(doc_name) != names:
            self.shown[doc_name] = names
            redraw_labels(doc_name)

    def addSelection(self, doc, obj, sub, pnt):
        self.changed(doc)

    def removeSelection(self, doc, obj, sub):
        self.changed(doc)

    def setSelection(self, doc):
        self.changed(doc)

    def clearSelection(self, doc):
        for name in list(self.shown):
            self.changed(name)

    def setPreselection(self, doc, obj, sub):
        self.preselected[doc] = {obj, *sub.split(".")} - {""}
        self.changed(doc)

    def removePreselection(self, doc, obj, sub):
        self.preselected.pop(doc, None)
        self.changed(doc)


def highlighted(doc_name: str) -> frozenset[str]:
    """Names of the objects of the document that are selected or preselected now."""
    if _observer is None:
        return frozenset()
    return _observer.names(doc_name)


def label_shown(frame) -> bool:
    """True when `frame`'s name is to be drawn now."""
    vobj = getattr(frame, "ViewObject", None)
    if vobj is not None and bool(getattr(vobj, "ShowLabel", False)):
        return True
    names = highlighted(frame.Document.Name)
    part = getattr(frame, "Part", None)
    return frame.Name in names or (part is not None and part.Name in names)


def redraw_labels(doc_name: str) -> None:
    import FreeCAD

    from arbench_workbench.gui.view_providers import ViewProviderFrame

    doc = FreeCAD.listDocuments().get(doc_name)
    for obj in doc.Objects if doc is not None else ():
        proxy = getattr(getattr(obj, "ViewObject", None), "Proxy", None)
        if isinstance(proxy, ViewProviderFrame):
            proxy.refresh_label()


def install() -> None:
    """Start following the selection (once per session)."""
    global _observer
    if _observer is None:
        import FreeCADGui

        _observer = _HighlightObserver()
        FreeCADGui.Selection.addObserver(_observer)
