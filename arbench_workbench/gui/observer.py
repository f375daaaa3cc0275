"""Give ARBench objects their view providers when a document is opened.

A model annotated headless (a sample's build script, `arbench export` work, a macro run in freecadcmd)
has no saved view providers, so its frames and tasks would be invisible in the GUI. After a document is
restored, every ARBench object whose view has no proxy gets the one that draws it.
"""
from __future__ import annotations

import FreeCAD

_observer = None


def missing_view_providers(doc) -> list:
    """(object, kind) for each ARBench object of `doc` that has a view but no view provider proxy."""
    from arbench_workbench.gui.selection import annotation_kind
    from arbench_workbench.gui.view_providers import is_ours

    found = []
    for obj in doc.Objects:
        kind = annotation_kind(obj)
        vobj = getattr(obj, "ViewObject", None)
        if kind is not None and vobj is not None and not is_ours(getattr(vobj, "Proxy", None)):
            found.append((obj, kind))
    return found


def attach_missing(doc) -> int:
    """Attach the missing view providers of `doc`; returns how many were attached."""
    from arbench_workbench.gui import view_providers

    missing = missing_view_providers(doc)
    for obj, kind in missing:
        view_providers.attach(obj, kind)
    return len(missing)


class _RestoreObserver:
    """FreeCAD 1.x reports a finished restore; 0.20 only reports the document being created and activated,
    so those schedule a check too, which waits until the document is no longer restoring."""

    def slotFinishRestoreDocument(self, doc):
        _schedule(doc.Name)

    def slotCreatedDocument(self, doc):
        _schedule(doc.Name)

    def slotActivateDocument(self, doc):
        _schedule(doc.Name)


RETRY_MS = 100
MAX_TRIES = 600  # a minute of restoring, at most


def _schedule(name: str, tries: int = 0) -> None:
    from PySide import QtCore

    # The GUI restores its own part of the document after the App part: attach once both are done.
    QtCore.QTimer.singleShot(0 if tries == 0 else RETRY_MS, lambda: _attach_later(name, tries))


def _attach_later(name: str, tries: int) -> None:
    doc = FreeCAD.listDocuments().get(name)
    if doc is None:
        return
    if getattr(doc, "Restoring", False):
        if tries < MAX_TRIES:
            _schedule(name, tries + 1)
        return
    try:
        attach_missing(doc)
    except Exception as exc:  # drawing is a convenience; a fault must not break opening the document
        FreeCAD.Console.PrintError("ARBench: could not draw the annotations of {}: {}\n".format(name, exc))


def install() -> None:
    """Start watching for restored documents (once per session)."""
    global _observer
    if _observer is None:
        _observer = _RestoreObserver()
        FreeCAD.addDocumentObserver(_observer)
