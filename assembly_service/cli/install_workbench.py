"""`arbench install-workbench [--mod-dir DIR] [--copy]`: put the ARBench workbench into FreeCAD's Mod folder.

FreeCAD loads every folder in its user `Mod/` directory at start-up. Where that directory is depends on
the FreeCAD version and platform:

- 0.20, 0.21 and 1.0 on Linux: `$XDG_DATA_HOME/FreeCAD/Mod` (default `~/.local/share/FreeCAD/Mod`);
  before 0.20 it was `~/.FreeCAD/Mod`.
- 1.1 and later keep one user folder per minor version: `~/.local/share/FreeCAD/v1-1/Mod`.
- macOS: `~/Library/Application Support/FreeCAD[/vX-Y]/Mod`; Windows: `%APPDATA%\\FreeCAD[\\vX-Y]\\Mod`.
- `FREECAD_USER_HOME` replaces the whole user-data folder.

The reliable answer is FreeCAD's own `FreeCAD.getUserAppDataDir()`, so this command asks the installed
`freecadcmd` first and falls back to the rules above only when it cannot.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

WORKBENCH_DIR_NAME = "ARBench"
WORKBENCH_SOURCE = Path(__file__).resolve().parents[2] / "arbench_workbench"
_FREECADCMD_NAMES = ("freecadcmd", "FreeCADCmd", "freecadcmd-daily")
_COPY_IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache")
_PROBE = "import FreeCAD; print('ARBENCH_UAD=' + FreeCAD.getUserAppDataDir())"


class InstallError(RuntimeError):
    """The workbench could not be installed; the message says why."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("install-workbench", help="link (or copy) the ARBench workbench into FreeCAD's user Mod folder")
    p.add_argument("--mod-dir", type=Path, default=None,
                   help="FreeCAD's Mod folder (default: asked from freecadcmd, e.g. ~/.local/share/FreeCAD/Mod)")
    p.add_argument("--copy", action="store_true", help="copy the files instead of making a symbolic link")
    p.add_argument("--freecadcmd", default=None, help="the freecadcmd executable to ask for the Mod folder")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(handler=_handle)


def _handle(args: argparse.Namespace) -> int:
    try:
        if args.mod_dir is not None:
            mod_dir, found_by = args.mod_dir, "--mod-dir"
        else:
            mod_dir, found_by = locate_mod_dir(args.freecadcmd)
        target = install(mod_dir, copy=args.copy)
    except InstallError as exc:
        print(f"arbench install-workbench: {exc}", file=sys.stderr)
        return 1
    mode = "copy" if args.copy else "link"
    if args.json:
        print(json.dumps({"target": str(target), "mode": mode, "mod_dir": str(mod_dir), "mod_dir_from": found_by,
                          "source": str(WORKBENCH_SOURCE)}))
        return 0
    print(f"ARBench workbench {'copied to' if args.copy else 'linked at'} {target}")
    print(f"(Mod folder from {found_by})")
    print("Restart FreeCAD and pick 'ARBench' in the workbench selector.")
    return 0


def install(mod_dir: Path, *, copy: bool = False, source: Path = WORKBENCH_SOURCE) -> Path:
    """Link or copy `source` to `mod_dir/ARBench`, replacing an earlier install there; returns the target."""
    source = source.resolve()
    if not (source / "InitGui.py").is_file():
        raise InstallError(f"no workbench at {source} (InitGui.py is missing)")
    mod_dir = mod_dir.expanduser()
    mod_dir.mkdir(parents=True, exist_ok=True)
    target = mod_dir / WORKBENCH_DIR_NAME
    if not copy and target.is_symlink() and target.resolve() == source:
        return target  # already linked here
    if target.exists() and not target.is_symlink() and not (target / "InitGui.py").is_file():
        raise InstallError(f"{target} exists and is not an ARBench install; move it away first")
    # Build the new install beside the old one, then swap it in, so a failure leaves the old one intact.
    staging = Path(tempfile.mkdtemp(prefix=".arbench-install-", dir=mod_dir))
    try:
        new = staging / WORKBENCH_DIR_NAME
        if copy:
            shutil.copytree(source, new, ignore=_COPY_IGNORE)
        else:
            new.symlink_to(source, target_is_directory=True)
        _remove(target)
        os.replace(new, target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return target


def _remove(path: Path) -> None:
    if path.is_symlink() or path.is_file():
        path.unlink()
    elif path.is_dir():
        shutil.rmtree(path)


def default_mod_dir(freecadcmd: str | None = None, *, env: dict[str, str] | None = None) -> Path:
    """FreeCAD's user Mod folder (for the environment `env`, default ours)."""
    return locate_mod_dir(freecadcmd, env=env)[0]


def locate_mod_dir(freecadcmd: str | None = None, *, env: dict[str, str] | None = None) -> tuple[Path, str]:
    """(Mod folder, how it was found): asked from freecadcmd, else derived from the platform's rules."""
    exe = freecadcmd or next((found for n in _FREECADCMD_NAMES if (found := shutil.which(n))), None)
    if exe is not None:
        asked = _ask_freecad(exe, env)
        if asked is not None:
            return asked, exe
    return fallback_mod_dir(version=None, env=env), "the platform's default (no freecadcmd answered)"


def _ask_freecad(exe: str, env: dict[str, str] | None) -> Path | None:
    try:
        out = subprocess.run([exe, "-c", _PROBE], capture_output=True, text=True, timeout=60, check=False,
                             env=env, cwd=tempfile.gettempdir()).stdout
    except (OSError, subprocess.TimeoutExpired):
        return None
    match = re.search(r"^ARBENCH_UAD=(.+)$", out, re.MULTILINE)
    return Path(match.group(1).strip()) / "Mod" if match else None


def fallback_mod_dir(version: tuple[int, int] | None, *, env: dict[str, str] | None = None,
                     platform: str = sys.platform) -> Path:
    """The user Mod folder by FreeCAD's documented rules, for a FreeCAD `version` (major, minor) or unknown."""
    env = dict(os.environ) if env is None else env
    home = Path(env.get("HOME") or Path.home())
    if env.get("FREECAD_USER_HOME"):
        base = Path(env["FREECAD_USER_HOME"])
    elif platform.startswith("win"):
        base = Path(env.get("APPDATA") or home / "AppData" / "Roaming") / "FreeCAD"
    elif platform == "darwin":
        base = home / "Library" / "Application Support" / "FreeCAD"
    else:
        base = Path(env.get("XDG_DATA_HOME") or home / ".local" / "share") / "FreeCAD"
    if version is not None and version >= (1, 1):
        base = base / f"v{version[0]}-{version[1]}"
    return base / "Mod"
