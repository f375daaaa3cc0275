"""Bring an older `assembly.json` up to the current schema version, before it is validated.

Each step takes a document of one version to the next; a document of the current version, or of
a version this service does not know, is returned as it is (the schema check then names the field).
"""
from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

Document = dict[str, Any]


def _hole_on_fixed(doc: Document) -> Document:
    """1.0 -> 1.1: every 1.0 task had its hole (or internal thread) on the fixed part."""
    out = copy.deepcopy(doc)
    for task in out.get("tasks", []) if isinstance(out.get("tasks"), list) else []:
        if isinstance(task, dict):
            task.setdefault("hole_on", "fixed")
    out["schema_version"] = "1.1"
    return out


STEPS: dict[str, Callable[[Document], Document]] = {"1.0": _hole_on_fixed}


def migrate(doc: Document) -> Document:
    """The document in the current version; the input is not modified."""
    while isinstance(doc.get("schema_version"), str) and doc["schema_version"] in STEPS:
        doc = STEPS[doc["schema_version"]](doc)
    return doc
