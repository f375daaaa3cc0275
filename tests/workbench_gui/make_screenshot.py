"""Regenerate docs/workbench.png: the ARBench workbench in FreeCAD with the compressor and its frames.

    .venv/bin/python -m tests.workbench_gui.make_screenshot

Builds the compressor sample into a temporary folder, installs the workbench into a temporary HOME,
opens the model in FreeCAD's GUI under Xvfb and saves the screenshot.
"""
from __future__ import annotations

import os
import shutil
import sys
import tempfile
from pathlib import Path

from tests.conftest import REPO_ROOT
from tests.workbench_gui.runner import build_compressor, run_gui_macro

TARGET = REPO_ROOT / "docs" / "workbench.png"


def main() -> int:
    xvfb_run, freecadcmd, freecad = (shutil.which(n) for n in ("xvfb-run", "freecadcmd", "freecad"))
    if not (xvfb_run and freecadcmd and freecad):
        print("needs xvfb-run, freecadcmd and freecad on PATH", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="arbench-shot-") as tmp:
        work = Path(tmp)
        model = build_compressor(freecadcmd, work, REPO_ROOT)
        shot = work / "workbench.png"
        report = run_gui_macro(xvfb_run, work, screenshot=shot, model=model, freecad_exe=freecad)
        if report["errors"] or not shot.is_file():
            print(report["errors"], file=sys.stderr)
            return 1
        TARGET.parent.mkdir(parents=True, exist_ok=True)
        staged = TARGET.with_suffix(".png.tmp")
        shutil.copyfile(shot, staged)
        os.replace(staged, TARGET)
    print("wrote {} ({} annotations drawn)".format(TARGET, len(report["steps"]["open_model"]["annotations"])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
