"""The workbench's commands: each reads the selection, calls the core, and shows the core's errors.

IsActive uses the same selection rules (gui.selection) as Activated, so a command is active exactly
when the selection fits it. Every change to the document is one undo transaction.
"""
from __future__ import annotations

import FreeCAD
import FreeCADGui

from arbench_workbench.gui import paths, selection
from arbench_workbench.gui.panels import report_error
from arbench_workbench.gui.plan_on_server import PlanOnServerCommand


def _core():
    from arbench_workbench import core

    return core


def _has_document() -> bool:
    return FreeCAD.ActiveDocument is not None


_reported: set = set()


def _report_once(command: str, exc: BaseException) -> None:
    key = (command, type(exc).__name__, str(exc))
    if key not in _reported:
        _reported.add(key)
        FreeCAD.Console.PrintError("ARBench: {} cannot check the selection: {}: {}\n".format(
            command, type(exc).__name__, exc))


class _Command:
    """Base command: a name, an icon, texts, and a transaction around the work."""

    name = ""
    icon = ""
    menu_text = ""
    tooltip = ""

    def GetResources(self):
        # NoTransaction: FreeCAD would otherwise wrap Activated in its own transaction, swallowing ours and
        # the offset panel's (so Cancel in the panel would also undo the frame the command just made).
        return {"Pixmap": paths.icon(self.icon), "MenuText": self.menu_text, "ToolTip": self.tooltip,
                "CmdType": "NoTransaction"}

    edits_annotations = True  # such commands wait while a task panel (the offset editor) is open

    def IsActive(self):
        try:
            if self.edits_annotations and FreeCADGui.Control.activeDialog():
                return False
            return _has_document() and self.fits(selection.current_picks())
        except Exception as exc:  # IsActive runs on every GUI update: say it once, don't crash or spam
            _report_once(self.name, exc)
            return False

    select = None  # the selection rule (a gui.selection function, as a staticmethod) it needs; None: any
    select_hint = ""  # what to select, said when the selection does not fit the rule

    def fits(self, picks) -> bool:
        return self.select is None or self.select(picks) is not None

    def chosen(self, picks):
        """What `select` finds in the selection; a ValueError saying what to select when it does not fit."""
        found = self.select(picks)
        if found is None:
            raise ValueError(self.select_hint)
        return found

    def Activated(self):
        doc = FreeCAD.ActiveDocument
        if doc is None:
            return
        picks = selection.current_picks()
        done, created = self.as_undo_step(doc, lambda: self.run(doc, picks))
        if done and created is not None:
            self.after(created)

    def as_undo_step(self, doc, work):
        """work() as one undo transaction, then a recompute; on an error the transaction is undone and the
        error shown. Returns (done, what work returned)."""
        doc.openTransaction(self.menu_text)
        try:
            result = work()
        except Exception as exc:
            doc.abortTransaction()
            report_error(self.menu_text, exc)
            return False, None
        doc.recompute()
        doc.commitTransaction()
        return True, result

    def run(self, doc, picks):
        """Do the command's work; return the created object (or None)."""
        raise NotImplementedError

    def after(self, created) -> None:
        """What to show once the work is committed."""
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(created)


class PartFrameCommand(_Command):
    name = "ARBench_PartFrame"
    icon = "PartFrame"
    menu_text = "Part frame"
    tooltip = "Add the part frame of the selected part (its origin and axes, the frame its features are given in)"

    select = staticmethod(selection.one_part)
    select_hint = "select one part"

    def run(self, doc, picks):
        return _core().make_part_frame(self.chosen(picks))


class FeatureFrameCommand(_Command):
    name = "ARBench_FeatureFrame"
    icon = "FeatureFrame"
    menu_text = "Feature frame"
    tooltip = ("Add a feature frame on the selected vertex, edge or face: a circle's centre, a face's centre "
               "with z along its normal, a cylinder's axis... Double-click the frame to offset it.")

    select = staticmethod(selection.one_element)
    select_hint = "select one vertex, edge or face of a part"

    def run(self, doc, picks):
        pick = self.chosen(picks)
        return _core().make_feature_frame(pick.obj, pick.subname, picked_point=pick.point)

    def after(self, created):
        super().after(created)
        FreeCADGui.ActiveDocument.setEdit(created.Name, 0)  # the offset panel


class GraspFrameCommand(_Command):
    name = "ARBench_GraspFrame"
    icon = "GraspFrame"
    menu_text = "Grasp frame"
    tooltip = ("Mark where the gripper takes the part: a grasp frame on the selected face, edge or vertex; the "
               "gripper comes in along the frame's -z (its Approach property)")

    select = staticmethod(selection.one_element)
    select_hint = "select one vertex, edge or face of a part"

    def run(self, doc, picks):
        pick = self.chosen(picks)
        return _core().make_grasp_frame(pick.obj, pick.subname)


class _TaskCommand(_Command):
    kind = ""
    select = staticmethod(selection.two_faces_on_two_parts)
    select_hint = "select a face of the moving part, then a face of the fixed part"

    def pitch(self):
        """(accepted, pitch in mm or None) for a screw task."""
        return True, None

    def run(self, doc, picks):
        moving, fixed = self.chosen(picks)
        kwargs = {}
        if self.kind == "screw":
            accepted, pitch = self.pitch()
            if not accepted:
                return None
            kwargs["pitch"] = pitch
        return _core().make_task(self.kind, moving.obj, moving.subname, fixed.obj, fixed.subname, **kwargs)


class InsertTaskCommand(_TaskCommand):
    name = "ARBench_InsertTask"
    icon = "InsertTask"
    kind = "insert"
    menu_text = "Insert task"
    tooltip = ("Insert a peg into a hole: select the peg's cylindrical face, then the hole's. "
               "Computes diameters, clearance, insertion length, chamfers and the direction.")


class PlaceTaskCommand(_TaskCommand):
    name = "ARBench_PlaceTask"
    icon = "PlaceTask"
    kind = "place"
    menu_text = "Place task"
    tooltip = "Place a part on a seat: select the moving part's face, then the seat face of the fixed part"


class ScrewTaskCommand(_TaskCommand):
    name = "ARBench_ScrewTask"
    icon = "ScrewTask"
    kind = "screw"
    menu_text = "Screw task"
    tooltip = "Screw a screw into a threaded hole: select the shank's face, then the hole's; you are asked the pitch"

    def pitch(self):
        from arbench_workbench.gui.panels import PitchDialog

        return PitchDialog().ask()


class SymmetryCommand(_Command):
    name = "ARBench_Symmetry"
    icon = "Symmetry"
    menu_text = "Symmetry"
    tooltip = ("Say how the selected part is symmetric (axisymmetric, or n-fold) about the z axis of its "
               "part frame or of one of its feature frames, so the planner may turn it freely about that axis")

    select = staticmethod(selection.part_and_optional_frame)
    select_hint = "select one part, and optionally one of its frames"

    def run(self, doc, picks):
        from arbench_workbench.gui.panels import SymmetryDialog

        part, frame = self.chosen(picks)
        answer = SymmetryDialog(part, frames_of(doc, part, selection.OFFSET_FRAME_KINDS), chosen=frame).ask()
        if answer is None:
            return None
        kind, frame, order = answer
        return _core().set_symmetry(part, kind, frame=frame, order=order)


def frames_of(doc, part, kinds=selection.FRAME_KINDS) -> list:
    """The frame objects (of `kinds`) of `doc` that belong to `part`."""
    frames = []
    for obj in doc.Objects:
        if selection.annotation_kind(obj) not in kinds:
            continue
        if getattr(obj, "Part", None) == part:
            frames.append(obj)
    return frames


class TaskOrderCommand(_Command):
    name = "ARBench_TaskOrder"
    icon = "TaskOrder"
    menu_text = "Task order"
    tooltip = ("Require that the first selected task is done before the second (a user precedence, "
               "kept in the assembly package beside the planner's own)")

    select = staticmethod(selection.two_tasks)
    select_hint = "select the task that comes first, then the task that comes after it"

    def run(self, doc, picks):
        before, after = self.chosen(picks)
        _core().set_precedence(before, after)
        FreeCAD.Console.PrintMessage("ARBench: '{}' before '{}'\n".format(before.Label, after.Label))
        return None


class EditFrameCommand(_Command):
    name = "ARBench_EditFrame"
    icon = "EditFrame"
    menu_text = "Edit frame offset"
    tooltip = ("Offset the selected feature, grasp or task frame: a translation and roll-pitch-yaw, in the "
               "frame's own axes, from where its sub-element puts it")

    select = staticmethod(selection.one_frame)

    def Activated(self):
        frame = self.select(selection.current_picks())
        if frame is not None:
            FreeCADGui.ActiveDocument.setEdit(frame.Name, 0)


class RebindCommand(_Command):
    name = "ARBench_Rebind"
    icon = "Rebind"
    menu_text = "Rebind frame"
    tooltip = ("Point the selected frame (a stale one, say) at the selected element of its part: its tasks and "
               "precedences stay, its geometric signature is refreshed")

    select = staticmethod(selection.frame_and_element)
    select_hint = "select a feature, grasp or task frame and one vertex, edge or face of its part"

    def run(self, doc, picks):
        frame, element = self.chosen(picks)
        _core().rebind_to(frame, element.subname)
        FreeCAD.Console.PrintMessage("ARBench: '{}' now on {}\n".format(frame.Label, element.subname))
        return frame


class ExportCommand(_Command):
    edits_annotations = False
    name = "ARBench_Export"
    icon = "Export"
    menu_text = "Export assembly"
    tooltip = "Write the assembly package (assembly.json and one STL per part) into a folder or a .zip file"

    def Activated(self):
        from arbench_workbench.gui.panels import ask_export_target

        doc = FreeCAD.ActiveDocument
        if doc is None:
            return
        target = ask_export_target(doc.Label)
        if target is None:
            return
        path, as_zip = target
        try:
            summary = _core().export_package(doc, path, as_zip=as_zip)
        except Exception as exc:
            report_error(self.menu_text, exc)
            return
        FreeCAD.Console.PrintMessage("ARBench: exported {} ({} parts, {} tasks) to {}\n".format(
            doc.Label, len(summary.get("parts", [])), len(summary.get("tasks", [])), path))


class ValidateCommand(_Command):
    edits_annotations = False
    name = "ARBench_Validate"
    icon = "Validate"
    menu_text = "Validate annotations"
    tooltip = "Check every frame and task (lost sub-elements, missing frames, bad tasks) and list every problem"

    def Activated(self):
        from arbench_workbench.gui.panels import ProblemsDialog, problem_row, run_dialog

        doc = FreeCAD.ActiveDocument
        if doc is None:
            return
        try:
            problems = list(_core().validate(doc))
        except Exception as exc:
            report_error(self.menu_text, exc)
            return
        for problem in problems:
            severity, name, message = problem_row(problem)
            write = FreeCAD.Console.PrintError if severity == "error" else FreeCAD.Console.PrintWarning
            write("ARBench: {} {}: {}\n".format(severity, name, message))
        FreeCAD.Console.PrintMessage("ARBench: validation found {} problem(s)\n".format(len(problems)))
        run_dialog(ProblemsDialog(problems))


class SuggestTasksCommand(_Command):
    name = "ARBench_SuggestTasks"
    icon = "SuggestTasks"
    menu_text = "Suggest tasks"
    tooltip = "Find coaxial cylindrical peg/hole pairs between parts and offer Insert tasks with their clearance"

    def Activated(self):
        from arbench_workbench.gui.panels import SuggestionsDialog

        doc = FreeCAD.ActiveDocument
        if doc is None:
            return
        try:
            suggestions = list(_core().suggest_insert_tasks(doc))
        except Exception as exc:
            report_error(self.menu_text, exc)
            return
        chosen = SuggestionsDialog(suggestions).ask()
        if not chosen:
            return
        self.as_undo_step(doc, lambda: [_core().make_suggested_task(s) for s in chosen])


ANNOTATE_COMMANDS = (PartFrameCommand, FeatureFrameCommand, GraspFrameCommand, EditFrameCommand,
                     InsertTaskCommand, PlaceTaskCommand, ScrewTaskCommand, TaskOrderCommand, SymmetryCommand,
                     RebindCommand)
PACKAGE_COMMANDS = (SuggestTasksCommand, ValidateCommand, ExportCommand, PlanOnServerCommand)
ALL_COMMANDS = ANNOTATE_COMMANDS + PACKAGE_COMMANDS


def register_all() -> tuple[list[str], list[str]]:
    """Register every command with FreeCADGui; returns (annotate names, package names)."""
    for cls in ALL_COMMANDS:
        FreeCADGui.addCommand(cls.name, cls())
    return [c.name for c in ANNOTATE_COMMANDS], [c.name for c in PACKAGE_COMMANDS]
