# ARBench workbench: FreeCAD runs this file at GUI start-up, after Init.py. The workbench itself lives in
# arbench_workbench.gui.workbench, a normal module, so that it has a __file__ to find its icons from.


def _arbench_add_workbench():
    import FreeCAD
    import FreeCADGui

    try:
        from arbench_workbench.gui import labels, observer
        from arbench_workbench.gui.workbench import ARBenchWorkbench
    except Exception as exc:  # a broken workbench must not stop FreeCAD from starting; say why instead
        FreeCAD.Console.PrintError("ARBench: the workbench failed to load: {}\n".format(exc))
        return
    FreeCADGui.addWorkbench(ARBenchWorkbench())
    observer.install()
    labels.install()


_arbench_add_workbench()
