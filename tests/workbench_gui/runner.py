"""Run a FreeCAD GUI macro under Xvfb with ARBench installed the way a user installs it.

A fresh HOME is made for the session, `arbench install-workbench` puts the workbench into FreeCAD's
default user Mod folder inside it (asked from FreeCAD itself), and FreeCAD's GUI runs the macro from a
neutral working directory without PYTHONPATH: the only way it can find the workbench is the Mod folder.
"""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

from assembly_service.cli import install_workbench

HERE = Path(__file__).resolve().parent
SESSION_MACRO = HERE / "gui_session.FCMacro"
GUI_TIMEOUT_S = 300


class GuiRunError(RuntimeError):
    pass


def clean_env(home: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PYTHONHOME", "FREECAD_USER_HOME", "XDG_DATA_HOME", "XDG_CONFIG_HOME",
                        "VIRTUAL_ENV")}
    env["HOME"] = str(home)
    env["QTWEBENGINE_CHROMIUM_FLAGS"] = "--no-sandbox"
    env["PATH"] = ":".join(p for p in env.get("PATH", "").split(":") if ".venv" not in p)
    return env


def install_into_home(home: Path, *, copy: bool, freecadcmd: str | None = None) -> Path:
    """Install the workbench into the default Mod folder that FreeCAD reports for this HOME."""
    mod_dir = install_workbench.default_mod_dir(freecadcmd, env=clean_env(home))
    return install_workbench.install(mod_dir, copy=copy)


def run_gui_macro(xvfb_run: str, work: Path, *, macro: Path = SESSION_MACRO, copy: bool = True,
                  screenshot: Path | None = None, model: Path | None = None,
                  freecad_exe: str = "freecad") -> dict:
    """Install ARBench into a fresh HOME under `work`, run `macro` in FreeCAD's GUI, return its report."""
    home = work / "home"
    home.mkdir(parents=True, exist_ok=True)
    installed = install_into_home(home, copy=copy)
    result = work / "gui_result.json"
    env = clean_env(home)
    env["ARBENCH_GUI_RESULT"] = str(result)
    if screenshot is not None:
        env["ARBENCH_GUI_SCREENSHOT"] = str(screenshot)
    if model is not None:
        env["ARBENCH_GUI_MODEL"] = str(model)
    cmd = [xvfb_run, "-a", "-s", "-screen 0 1280x800x24", freecad_exe, str(macro)]
    try:
        proc = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True, timeout=GUI_TIMEOUT_S)
    except subprocess.TimeoutExpired as exc:
        raise GuiRunError("FreeCAD GUI did not finish in {} s; output:\n{}".format(GUI_TIMEOUT_S, exc.stdout)) from exc
    if not result.exists():
        raise GuiRunError("FreeCAD GUI wrote no report (exit {}):\n{}\n{}".format(
            proc.returncode, proc.stdout[-4000:], proc.stderr[-4000:]))
    report = json.loads(result.read_text())
    report["installed_at"] = str(installed)
    report["freecad_output"] = proc.stdout + proc.stderr
    return report


def build_compressor(freecadcmd: str, out_dir: Path, repo_root: Path) -> Path:
    """Build the compressor sample (annotated headless, as its script does) into out_dir; returns the FCStd."""
    env = dict(os.environ, ARBENCH_SAMPLE_OUT=str(out_dir), ARBENCH_SAMPLE_NO_EXPORT="1")
    script = repo_root / "cad_samples" / "compressor" / "generate.py"
    proc = subprocess.run([freecadcmd, str(script)], cwd=out_dir, env=env, capture_output=True, text=True,
                          timeout=GUI_TIMEOUT_S)
    model = out_dir / "compressor.FCStd"
    if not model.is_file():
        raise GuiRunError("the compressor sample was not built (exit {}):\n{}\n{}".format(
            proc.returncode, proc.stdout[-4000:], proc.stderr[-4000:]))
    return model
