"""The ARBench core: annotations, task computation, validation and the package export, without any GUI.

It runs in FreeCAD's own Python (headless or not) and imports nothing of the other arbench layers.
"""
from arbench_workbench.core.errors import AnnotationError, Problem
from arbench_workbench.core.export import export_package
from arbench_workbench.core.frames import (
    is_arbench_object,
    make_feature_frame,
    make_grasp_frame,
    make_part_frame,
    rebind,
    rebind_to,
    set_frame_offset,
    set_symmetry,
)
from arbench_workbench.core.step_import import import_step, scale_summary
from arbench_workbench.core.suggest import Suggestion, fix_base_part, make_suggested_task, suggest_fits, suggest_insert_tasks
from arbench_workbench.core.tasks import make_task, set_precedence
from arbench_workbench.core.validation import validate

__all__ = [
    "AnnotationError",
    "Problem",
    "Suggestion",
    "export_package",
    "fix_base_part",
    "import_step",
    "is_arbench_object",
    "make_feature_frame",
    "make_grasp_frame",
    "make_part_frame",
    "make_suggested_task",
    "make_task",
    "rebind",
    "rebind_to",
    "set_frame_offset",
    "set_precedence",
    "scale_summary",
    "set_symmetry",
    "suggest_fits",
    "suggest_insert_tasks",
    "validate",
]
