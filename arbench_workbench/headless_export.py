"""The script FreeCAD runs headless for `arbench export`: `freecadcmd headless_export.py`.

freecadcmd passes no arguments to a script, so it reads them from the environment:
ARBENCH_EXPORT_MODEL (the .FCStd, .step or .stp), ARBENCH_EXPORT_OUT (package folder, or zip path),
ARBENCH_EXPORT_ZIP ("1" for a zip), ARBENCH_EXPORT_SUGGEST ("1": annotate the unambiguous suggested
tasks and write suggest.json into the package) and ARBENCH_EXPORT_RESULT (where to write a JSON status:
{"ok": bool, "error": str, "problems": [...], "scale": {...}, "suggest": {...}}).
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


def _open(model: str):
    import FreeCAD

    from arbench_workbench import core

    if core.step_import.is_step(model):
        return core.import_step(model)
    doc = FreeCAD.openDocument(model)
    doc.recompute()
    return doc


def _annotate_suggestions(doc) -> dict:
    """Create the ticked suggestions' tasks; fix the largest part when none is fixed; the report as a dict."""
    from arbench_workbench import core

    fixed = core.fix_base_part(doc)
    fits = core.suggest_fits(doc)
    created, failed = [], []
    for s in [f for f in fits if f.role == "task" and f.ticked]:
        try:
            created.append(core.make_suggested_task(s).Label)
        except core.AnnotationError as exc:
            failed.append({"suggestion": s.describe(), "error": str(exc)})
    doc.recompute()
    return {"fixed_part": fixed, "created": created, "failed": failed,
            "ambiguous": [f.as_dict() for f in fits if f.role == "task" and not f.ticked],
            "liaisons": [f.as_dict() for f in fits if f.role == "liaison"],
            "tasks": [f.as_dict() for f in fits if f.role == "task" and f.ticked]}


def run(model: str, out: str, as_zip: bool, suggest: bool = False) -> dict:
    import FreeCAD

    from arbench_workbench import core

    doc = _open(model)
    try:
        scale = core.scale_summary(doc, model)
        report = _annotate_suggestions(doc) if suggest else None
        extra = {"suggest.json": (json.dumps(report, indent=2, sort_keys=True) + "\n").encode()} if report else None
        content = core.export_package(doc, out, as_zip=as_zip, source_path=model, extra_files=extra)
        problems = [{"severity": p.severity, "object": p.object, "message": p.message} for p in core.validate(doc)]
        return {"ok": True, "error": "", "problems": problems, "name": content["name"], "scale": scale,
                "suggest": report}
    finally:
        FreeCAD.closeDocument(doc.Name)


def main() -> None:
    result_path = os.environ.get("ARBENCH_EXPORT_RESULT", "")
    try:
        result = run(os.environ["ARBENCH_EXPORT_MODEL"], os.environ["ARBENCH_EXPORT_OUT"],
                     os.environ.get("ARBENCH_EXPORT_ZIP", "") == "1", os.environ.get("ARBENCH_EXPORT_SUGGEST", "") == "1")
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
