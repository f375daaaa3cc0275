# ARBench workbench: FreeCAD runs this file at start-up, with or without a GUI.
# FreeCAD 0.20 executes it with no __file__, from the Mod folder it put on sys.path, and that folder may be
# called anything (ARBench, a link, a copy): so find our folder on sys.path and register it as the
# `arbench_workbench` package, which the document objects' proxies are saved under.


def _arbench_register_package():
    import importlib.util
    import os
    import sys

    if "arbench_workbench" in sys.modules:
        return
    here = globals().get("__file__")
    candidates = [os.path.dirname(os.path.abspath(here))] if here else []
    candidates += [p for p in sys.path if isinstance(p, str)]
    for folder in map(os.path.normpath, candidates):
        if (os.path.isfile(os.path.join(folder, "InitGui.py"))
                and os.path.isfile(os.path.join(folder, "gui", "view_providers.py"))
                and os.path.isfile(os.path.join(folder, "__init__.py"))):
            spec = importlib.util.spec_from_file_location(
                "arbench_workbench", os.path.join(folder, "__init__.py"), submodule_search_locations=[folder])
            module = importlib.util.module_from_spec(spec)
            sys.modules["arbench_workbench"] = module
            spec.loader.exec_module(module)
            return
    import FreeCAD
    FreeCAD.Console.PrintError("ARBench: could not find the arbench_workbench folder on sys.path\n")


_arbench_register_package()
