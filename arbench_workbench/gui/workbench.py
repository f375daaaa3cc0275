"""The ARBench workbench: a toolbar and an "ARBench" menu holding the commands."""
from __future__ import annotations

import FreeCADGui

from arbench_workbench.gui import paths


class ARBenchWorkbench(FreeCADGui.Workbench):
    """Annotate an assembly for robotic assembly: frames, tasks, symmetry; export the package."""

    MenuText = "ARBench"
    ToolTip = "Annotate CAD assemblies with feature frames and assembly tasks, and export the assembly package"
    Icon = paths.icon("ARBench")

    def Initialize(self):
        from arbench_workbench.gui import commands

        annotate, package = commands.register_all()
        self.appendToolbar("ARBench annotate", annotate)
        self.appendToolbar("ARBench package", package)
        self.appendMenu("ARBench", annotate + ["Separator"] + package)

    def Activated(self):
        pass

    def Deactivated(self):
        pass

    def ContextMenu(self, recipient):
        from arbench_workbench.gui import commands

        if recipient == "View":
            self.appendContextMenu("ARBench", [c.name for c in commands.ANNOTATE_COMMANDS])

    def GetClassName(self):
        return "Gui::PythonWorkbench"
