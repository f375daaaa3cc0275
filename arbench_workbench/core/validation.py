"""Validate annotations: every problem that would make the export wrong or the plan impossible."""
from __future__ import annotations

import re

from arbench_workbench.core import frames as fr
from arbench_workbench.core import parts as part_tree
from arbench_workbench.core.errors import Problem

NAME_PATTERN = re.compile(r"^[A-Za-z_][A-Za-z0-9_.\-]*$")


def exported_parts(doc) -> list:
    """The parts the package holds, in document order: every part an ARBench frame or symmetry refers to, and
    every other visible top-level solid (the planner must see it to avoid it)."""
    names = {o.Part.Name for o in doc.Objects if fr.arbench_kind(o) in fr.FRAME_KINDS + ("symmetry",)
             and o.Part is not None}
    names |= {o.Name for o in part_tree.assembly_parts(doc, visible_only=True)}
    return [o for o in doc.Objects if o.Name in names]


def tasks_of(doc) -> list:
    return [o for o in doc.Objects if fr.arbench_kind(o) == "task"]


def validate(doc, *, refresh: bool = True) -> list:
    """All problems of the document's annotations: errors block the export, warnings do not.

    With refresh (the default) every frame is re-bound and every task recomputed first, so the
    report is about the model as it is now, not as it was at the last recompute.
    """
    if refresh:
        from arbench_workbench.core import tasks as tk

        fr.rebind(doc)
        for task in tasks_of(doc):
            tk.update_task(task)
    problems = []
    err = lambda obj, msg: problems.append(Problem("error", obj.Name, msg))  # noqa: E731
    warn = lambda obj, msg: problems.append(Problem("warning", obj.Name, msg))  # noqa: E731
    parts = exported_parts(doc)
    if not parts:
        problems.append(Problem("error", doc.Name, "the document has no solid parts to export"))
    names = {}
    for obj in parts + [o for o in doc.Objects if fr.arbench_kind(o) in ("feature_frame", "grasp_frame",
                                                                          "task_frame", "task")]:
        name = fr.object_name(obj)
        names.setdefault(name, []).append(obj)
    for name, objs in sorted(names.items()):
        if len(objs) > 1:
            err(objs[1], "the name '{}' is used by {}".format(name, ", ".join(o.Name for o in objs)))
    for part in parts:
        if not part_tree.has_solids(part):
            err(part, "part '{}' has no solid".format(part.Label))
        pf = fr.part_frame_of(part)
        if pf is None:
            warn(part, "part '{}' has no part frame: it is exported as a moving part without material".format(part.Label))
        elif pf.Density <= 0:
            warn(pf, "part '{}' has no density: its mass and inertia are not exported".format(part.Label))
    for obj in fr.frames_of(doc):
        if obj.Part is None:
            err(obj, "frame '{}' has lost its part".format(obj.Label))
        elif obj.Stale:
            err(obj, "frame '{}' lost its element {}: {}".format(obj.Label, obj.SubElement, obj.Problem))
    for sym in [o for o in doc.Objects if fr.arbench_kind(o) == "symmetry"]:
        if sym.Frame is None or sym.Part is None or sym.Frame.Part != sym.Part:
            err(sym, "symmetry '{}' needs a frame of its own part".format(sym.Label))
    tasks = tasks_of(doc)
    for task in tasks:
        for role in ("MovingFrame", "FixedFrame", "TaskFrame"):
            if getattr(task, role) is None:
                err(task, "task '{}' has no {}".format(task.Label, role))
        if task.Problem:
            err(task, "task '{}': {}".format(task.Label, task.Problem))
        mf = task.MovingFrame
        if task.GraspFrame is None:
            warn(task, "task '{}' has no grasp frame on its moving part".format(task.Label))
        elif mf is not None and task.GraspFrame.Part != mf.Part:
            err(task, "task '{}': grasp frame '{}' is not on the moving part".format(task.Label, task.GraspFrame.Label))
        if mf is not None and mf.Part is not None:
            pf = fr.part_frame_of(mf.Part)
            if pf is not None and pf.Fixed:
                err(task, "task '{}' moves part '{}', which is marked fixed".format(task.Label, mf.Part.Label))
        for before in task.After:
            if fr.arbench_kind(before) != "task":
                err(task, "task '{}': '{}' in After is not a task".format(task.Label, before.Label))
    movers = {}
    for task in tasks:
        mf = task.MovingFrame
        if mf is not None and mf.Part is not None:
            if mf.Part.Name in movers:
                err(task, "part '{}' is moved by tasks '{}' and '{}'; the planner takes one task per moving part"
                    .format(mf.Part.Label, movers[mf.Part.Name].Label, task.Label))
            movers.setdefault(mf.Part.Name, task)
    cycle = precedence_cycle(tasks)
    if cycle:
        err(cycle[0], "the task precedences form a cycle: {}".format(" -> ".join(t.Label for t in cycle)))
    return problems


def precedence_cycle(tasks: list) -> list:
    """A cycle of tasks in the user precedences (each must come before the next), or [] when there is none."""
    state = {}
    path = []

    def visit(task):
        state[task.Name] = "open"
        path.append(task)
        for before in task.After:
            if fr.arbench_kind(before) != "task":
                continue
            if state.get(before.Name) == "open":
                return path[path.index(before):] + [before]
            if before.Name not in state:
                found = visit(before)
                if found:
                    return found
        state[task.Name] = "done"
        path.pop()
        return []

    for task in tasks:
        if task.Name not in state:
            found = visit(task)
            if found:
                return list(reversed(found))
    return []
