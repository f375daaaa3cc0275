"""The script FreeCAD runs headless for `arbench export`: `freecadcmd headless_export.py`.

freecadcmd passes no arguments to a script, so it reads them from the environment:
ARBENCH_EXPORT_MODEL (the .FCStd), ARBENCH_EXPORT_OUT (package folder, or zip path),
ARBENCH_EXPORT_ZIP ("1" for a zip) and ARBENCH_EXPORT_RESULT (where to write a JSON status:
{"ok": bool, "error": str, "problems": [...], "package": {...summary}}).
"""
import json
import os
import sys
import traceback

HERE = os.path.dirname(os.path.abspath(__file__))
REPO_ROOT = os.path.dirname(HERE)


def _use_this_package() -> None:
    """Import arbench_workbench from this script's own folder: the document's proxies are saved under
    arbench_workbench.core, and a copy installed in FreeCAD's Mod folder (registered by its Init.py at
    start-up) may be an older version than the exporter being run."""
    loaded = sys.modules.get("arbench_workbench")
    if loaded is not None and os.path.dirname(os.path.abspath(getattr(loaded, "__file__", "") or "")) != HERE:
        for name in [n for n in sys.modules if n == "arbench_workbench" or n.startswith("arbench_workbench.")]:
            del sys.modules[name]
    if REPO_ROOT in sys.path:
        sys.path.remove(REPO_ROOT)
    sys.path.insert(0, REPO_ROOT)


_use_this_package()


def run(model: str, out: str, as_zip: bool) -> dict:
    import FreeCAD

    from arbench_workbench import core

    doc = FreeCAD.openDocument(model)
    try:
        doc.recompute()
        content = core.export_package(doc, out, as_zip=as_zip)
        problems = [{"severity": p.severity, "object": p.object, "message": p.message} for p in core.validate(doc)]
        return {"ok": True, "error": "", "problems": problems, "name": content["name"]}
    finally:
        FreeCAD.closeDocument(doc.Name)


def main() -> None:
    result_path = os.environ.get("ARBENCH_EXPORT_RESULT", "")
    try:
        result = run(os.environ["ARBENCH_EXPORT_MODEL"], os.environ["ARBENCH_EXPORT_OUT"],
                     os.environ.get("ARBENCH_EXPORT_ZIP", "") == "1")
    except Exception as exc:  # report every failure to the caller instead of FreeCAD's console
        result = {"ok": False, "error": "{}: {}".format(type(exc).__name__, exc), "problems": [],
                  "traceback": traceback.format_exc()}
    if result_path:
        with open(result_path, "w") as f:
            json.dump(result, f)
    else:
        print(json.dumps(result))


if "." not in __name__:  # freecadcmd runs this file as module "headless_export"
    main()
