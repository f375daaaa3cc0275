"""Dialogs and task panels: the frame offset editor, and the dialogs the commands ask and report with.

Every dialog is a small QDialog subclass with an `objectName`, so that a test (or a user's macro) can
find the open dialog, fill it in and accept it.
"""
from __future__ import annotations

import FreeCAD
from PySide import QtCore, QtGui

try:  # FreeCAD 0.20's PySide shim has the widgets in QtGui only; later shims also offer QtWidgets
    from PySide import QtWidgets
except ImportError:
    QtWidgets = QtGui


def report_error(title: str, exc: BaseException) -> None:
    """Tell the user that `title` failed and why: in the report view and in a message box."""
    message = "{}: {}".format(type(exc).__name__, exc) if not str(exc) else str(exc)
    FreeCAD.Console.PrintError("ARBench: {}: {}\n".format(title, message))
    QtWidgets.QMessageBox.critical(_main_window(), "ARBench: " + title, message)


def _main_window():
    import FreeCADGui

    return FreeCADGui.getMainWindow()


def _spin(minimum: float, maximum: float, value: float, decimals: int, suffix: str) -> QtWidgets.QDoubleSpinBox:
    box = QtWidgets.QDoubleSpinBox()
    box.setRange(minimum, maximum)
    box.setDecimals(decimals)
    box.setValue(value)
    box.setSuffix(suffix)
    return box


def rpy_of(placement) -> list[float]:
    """Roll, pitch, yaw in degrees of a Placement's rotation (FreeCAD's Euler order is yaw-pitch-roll)."""
    yaw, pitch, roll = placement.Rotation.toEuler()
    return [roll, pitch, yaw]


def offset_placement(xyz, rpy_deg) -> "FreeCAD.Placement":
    """A Placement from a translation in mm and roll-pitch-yaw in degrees (rotations about x, y', z'')."""
    roll, pitch, yaw = rpy_deg
    return FreeCAD.Placement(FreeCAD.Vector(*xyz), FreeCAD.Rotation(yaw, pitch, roll))


class FrameOffsetPanel:
    """Task panel that edits a frame's Offset (xyz + roll-pitch-yaw, in the frame's own axes), its
    AxisLength and, on a straight edge, where along the edge it sits; every change is previewed. OK keeps
    them as one undo step, Cancel puts the frame back."""

    FIELDS = ("x", "y", "z", "roll (x)", "pitch (y)", "yaw (z)", "axis length")

    def __init__(self, frame):
        self.frame = frame
        self.original = self.current_values(frame)
        self.form = QtWidgets.QWidget()
        self.form.setObjectName("ARBench_FrameOffsetPanel")
        self.form.setWindowTitle("Frame offset: " + frame.Label)
        layout = QtWidgets.QFormLayout(self.form)
        offset = self.original["Offset"]
        self.xyz = [_spin(-1e5, 1e5, v, 3, " mm") for v in (offset.Base.x, offset.Base.y, offset.Base.z)]
        self.rpy = [_spin(-360.0, 360.0, v, 3, " °") for v in rpy_of(offset)]
        self.axis_length = _spin(0.1, 1e4, self.original["AxisLength"], 2, " mm")
        rows = list(zip(self.FIELDS, self.xyz + self.rpy + [self.axis_length]))
        self.along_edge = None
        if "EdgeParameter" in self.original:
            self.along_edge = _spin(0.0, 1.0, self.original["EdgeParameter"], 3, "")
            self.along_edge.setSingleStep(0.05)
            rows.append(("along the edge (0..1)", self.along_edge))
        for label, box in rows:
            layout.addRow(label, box)
            box.valueChanged.connect(self.preview)
        self.message = QtWidgets.QLabel()
        self.message.setWordWrap(True)
        layout.addRow(self.message)

    @staticmethod
    def current_values(frame) -> dict:
        values = {"Offset": FreeCAD.Placement(frame.Offset), "AxisLength": float(frame.AxisLength)}
        if getattr(frame, "PrimitiveType", "") == "line":  # the rules put it at this fraction of the edge
            values["EdgeParameter"] = float(frame.EdgeParameter)
        return values

    def typed(self) -> dict:
        values = {"Offset": offset_placement([b.value() for b in self.xyz], [b.value() for b in self.rpy]),
                  "AxisLength": self.axis_length.value()}
        if self.along_edge is not None:
            values["EdgeParameter"] = self.along_edge.value()
        return values

    def apply(self, values: dict) -> None:
        for prop, value in values.items():
            setattr(self.frame, prop, value)
        self.frame.Document.recompute()

    def preview(self, *_):
        try:
            self.apply(self.typed())
            self.message.setText("")
        except Exception as exc:  # shown in the panel while the user types; OK reports it properly
            self.message.setText(str(exc))

    def accept(self):
        # The previews were made outside any transaction; redo the final change inside one, so that it
        # is a single undo step. (An aborted transaction with no change in it would, in FreeCAD 0.20,
        # undo the command before it, so the panel opens one only when it is sure to change something.)
        doc = self.frame.Document
        typed = self.typed()
        if self.unchanged(typed):  # OK without a change: the command that made the frame stays one undo step
            self._close()
            return True
        try:
            self.apply(self.original)
            doc.openTransaction("Frame offset")
            self.apply(typed)
        except Exception as exc:
            doc.abortTransaction()
            report_error("frame offset", exc)
            return False
        doc.commitTransaction()
        self._close()
        return True

    def unchanged(self, typed: dict) -> bool:
        for prop, value in typed.items():
            old = self.original[prop]
            if isinstance(value, FreeCAD.Placement):  # (Placement.isSame is FreeCAD 0.21+)
                same = (old.Base - value.Base).Length < 1e-9 and old.Rotation.isSame(value.Rotation, 1e-9)
            else:
                same = abs(old - value) < 1e-9
            if not same:
                return False
        return True

    def reject(self):
        try:
            self.apply(self.original)
        except Exception as exc:
            report_error("frame offset", exc)
        self._close()
        return True

    @staticmethod
    def _close():
        import FreeCADGui

        FreeCADGui.ActiveDocument.resetEdit()
        FreeCADGui.Control.closeDialog()

    def getStandardButtons(self):
        buttons = QtWidgets.QDialogButtonBox.Ok | QtWidgets.QDialogButtonBox.Cancel
        try:
            return int(buttons)
        except TypeError:  # PySide6 flags are Python enums
            return buttons.value


def run_dialog(dialog) -> int:
    """dialog.exec() (PySide6) or dialog.exec_() (PySide2, whose exec may be missing)."""
    run = getattr(dialog, "exec", None) or dialog.exec_
    return run()


def accepted(dialog) -> bool:
    """Run a QDialog; True when the user accepted it. (QDialog.Accepted is 1; PySide6 returns a plain int
    where its enum may not compare equal to one.)"""
    return int(run_dialog(dialog)) == 1


class _Dialog(QtWidgets.QDialog):
    def __init__(self, name: str, title: str):
        super().__init__(_main_window())
        self.setObjectName(name)
        self.setWindowTitle(title)
        self.layout_ = QtWidgets.QVBoxLayout(self)

    def add_buttons(self, ok: bool = True):
        flags = QtWidgets.QDialogButtonBox.Ok | QtWidgets.QDialogButtonBox.Cancel if ok else QtWidgets.QDialogButtonBox.Close
        self.buttons = QtWidgets.QDialogButtonBox(flags)
        self.buttons.accepted.connect(self.accept)
        self.buttons.rejected.connect(self.reject)
        self.layout_.addWidget(self.buttons)


class PitchDialog(_Dialog):
    """Asks the thread pitch of a Screw task (threads are rarely modelled, so the user says it)."""

    ISO_COARSE = 0.0  # the spin box's minimum, shown as text: let the core take the ISO coarse pitch

    def __init__(self, default_mm: float = ISO_COARSE):
        super().__init__("ARBench_PitchDialog", "ARBench: screw task")
        self.layout_.addWidget(QtWidgets.QLabel("Thread pitch of the screw (mm per turn):"))
        self.pitch = _spin(self.ISO_COARSE, 20.0, default_mm, 3, " mm")
        self.pitch.setSpecialValueText("ISO coarse, from the diameter")
        self.layout_.addWidget(self.pitch)
        self.add_buttons()

    def ask(self):
        """(True, pitch in mm or None for ISO coarse), or (False, None) when cancelled."""
        if not accepted(self):
            return False, None
        value = self.pitch.value()
        return True, (None if value <= self.ISO_COARSE else value)


PART_FRAME_CHOICE = "(the part frame)"


class SymmetryDialog(_Dialog):
    """Asks the kind of symmetry (axisymmetric or n-fold), its order, and the frame whose z is the axis."""

    KINDS = (("axisymmetric", "Axisymmetric about the frame's z axis"), ("n_fold", "n-fold about the frame's z axis"))

    def __init__(self, part, frames, chosen=None):
        super().__init__("ARBench_SymmetryDialog", "ARBench: symmetry of " + part.Label)
        form = QtWidgets.QFormLayout()
        self.kind = QtWidgets.QComboBox()
        for key, text in self.KINDS:
            self.kind.addItem(text, key)
        self.order = QtWidgets.QSpinBox()
        self.order.setRange(2, 360)
        self.order.setValue(2)
        self.frame = QtWidgets.QComboBox()
        self.frames = [None] + list(frames)  # None: the part frame
        for f in self.frames:
            self.frame.addItem(PART_FRAME_CHOICE if f is None else f.Label)
        if chosen is not None and chosen in self.frames:
            self.frame.setCurrentIndex(self.frames.index(chosen))
        self.kind.currentIndexChanged.connect(lambda *_: self.order.setEnabled(self.kind_key() == "n_fold"))
        self.order.setEnabled(False)
        for widget, name in ((self.kind, "kind"), (self.order, "order"), (self.frame, "frame")):
            widget.setObjectName(name)
        form.addRow("kind", self.kind)
        form.addRow("order n", self.order)
        form.addRow("axis frame", self.frame)
        self.layout_.addLayout(form)
        self.add_buttons()

    def kind_key(self) -> str:
        return self.KINDS[self.kind.currentIndex()][0]

    def ask(self):
        """(kind, frame or None for the part frame, order or None), or None when cancelled."""
        if not accepted(self):
            return None
        frame = self.frames[self.frame.currentIndex()]
        order = self.order.value() if self.kind_key() == "n_fold" else None
        return self.kind_key(), frame, order


class ProblemsDialog(_Dialog):
    """Lists every problem that Validate found: severity, object, message."""

    def __init__(self, problems):
        super().__init__("ARBench_ProblemsDialog", "ARBench: validation")
        summary = "No problems found." if not problems else "{} problem(s) found:".format(len(problems))
        self.layout_.addWidget(QtWidgets.QLabel(summary))
        self.table = QtWidgets.QTableWidget(len(problems), 3)
        self.table.setHorizontalHeaderLabels(["severity", "object", "message"])
        for row, problem in enumerate(problems):
            for col, text in enumerate(problem_row(problem)):
                self.table.setItem(row, col, QtWidgets.QTableWidgetItem(text))
        self.table.horizontalHeader().setStretchLastSection(True)
        self.table.setEditTriggers(QtWidgets.QAbstractItemView.NoEditTriggers)
        self.layout_.addWidget(self.table)
        self.resize(720, 320)
        self.add_buttons(ok=False)


def problem_row(problem) -> tuple[str, str, str]:
    obj = getattr(problem, "object", None)
    name = obj if isinstance(obj, str) else getattr(obj, "Label", "") if obj is not None else ""
    return str(getattr(problem, "severity", "")), str(name), str(getattr(problem, "message", problem))


def _label(obj) -> str:
    return obj if isinstance(obj, str) else getattr(obj, "Label", str(obj))


def suggestion_text(s) -> str:
    if hasattr(s, "describe"):
        return s.describe()
    clearance = getattr(s, "clearance", None)
    clearance_text = "{:.3f} mm".format(clearance) if isinstance(clearance, (int, float)) else "?"
    return "{} {}  into  {} {}   (diametral clearance {})".format(
        _label(s.moving_part), s.moving_subname, _label(s.fixed_part), s.fixed_subname, clearance_text)


class SuggestionsDialog(_Dialog):
    """Lists coaxial peg/hole pairs with their clearance; the user ticks the Insert tasks to create."""

    def __init__(self, suggestions):
        super().__init__("ARBench_SuggestionsDialog", "ARBench: suggested insert tasks")
        self.suggestions = list(suggestions)
        text = ("No coaxial peg/hole pairs found between parts." if not self.suggestions
                else "One Insert task per moving part, in the assembled pose; the unambiguous ones are ticked. "
                     "Tick the Insert tasks to create:")
        self.layout_.addWidget(QtWidgets.QLabel(text))
        self.list = QtWidgets.QListWidget()
        for s in self.suggestions:
            item = QtWidgets.QListWidgetItem(suggestion_text(s))
            item.setFlags(item.flags() | QtCore.Qt.ItemIsUserCheckable)
            item.setCheckState(QtCore.Qt.Checked if getattr(s, "ticked", True) else QtCore.Qt.Unchecked)
            self.list.addItem(item)
        self.layout_.addWidget(self.list)
        self.resize(720, 320)
        self.add_buttons()

    def chosen(self):
        return [s for i, s in enumerate(self.suggestions) if self.list.item(i).checkState() == QtCore.Qt.Checked]

    def ask(self):
        """The ticked suggestions, or None when cancelled."""
        return self.chosen() if accepted(self) else None


def ask_export_target(document_name: str):
    """Asks where to export: a .zip file or a folder; returns (path, as_zip) or None when cancelled."""
    box = QtWidgets.QMessageBox(_main_window())
    box.setObjectName("ARBench_ExportKindDialog")
    box.setWindowTitle("ARBench: export assembly")
    box.setText("Export the assembly package of '{}' as a folder or as a .zip file?".format(document_name))
    folder = box.addButton("Folder…", QtWidgets.QMessageBox.AcceptRole)
    archive = box.addButton(".zip file…", QtWidgets.QMessageBox.AcceptRole)
    box.addButton(QtWidgets.QMessageBox.Cancel)
    run_dialog(box)
    if box.clickedButton() is folder:
        path = QtWidgets.QFileDialog.getExistingDirectory(_main_window(), "Export assembly package into folder")
        return (path, False) if path else None
    if box.clickedButton() is archive:
        path, _ = QtWidgets.QFileDialog.getSaveFileName(
            _main_window(), "Export assembly package", document_name + ".zip", "Zip archive (*.zip)")
        if not path:
            return None
        return (path if path.lower().endswith(".zip") else path + ".zip"), True
    return None
