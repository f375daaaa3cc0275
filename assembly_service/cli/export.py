"""`arbench export MODEL.(FCStd|step|stp) -o DIR [--suggest] [--zip] [--json]`: export a model headless.

It runs FreeCAD without a GUI (freecadcmd) on `arbench_workbench/headless_export.py`, which imports a
STEP file (or opens the FreeCAD model), with --suggest annotates the unambiguous suggested tasks, and
writes the package into a temporary folder; the package's `assembly.json` is then validated with the
pydantic models, and only a valid package is moved to DIR (or DIR.zip).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from pydantic import ValidationError

from assembly_service.package.models import AssemblyPackage

SCRIPT = Path(__file__).resolve().parents[2] / "arbench_workbench" / "headless_export.py"
TIMEOUT_S = 900
MODEL_SUFFIXES = (".fcstd", ".step", ".stp")


class ExportError(Exception):
    """The export failed; the message says why."""


def find_freecadcmd() -> str:
    exe = os.environ.get("ARBENCH_FREECADCMD") or shutil.which("freecadcmd") or shutil.which("FreeCADCmd")
    if not exe:
        raise ExportError("freecadcmd not found: install FreeCAD (apt-get install -y freecad-python3) "
                          "or set ARBENCH_FREECADCMD")
    return exe


def load_package(path: Path) -> AssemblyPackage:
    """Read and validate assembly.json from a package folder or zip."""
    if path.suffix == ".zip":
        with zipfile.ZipFile(path) as z:
            raw = z.read("assembly.json")
    else:
        raw = (path / "assembly.json").read_bytes()
    return AssemblyPackage.model_validate(json.loads(raw))


def _install(tmp_target: Path, final: Path) -> None:
    """Move the validated package into place, replacing an older package there."""
    if final.is_dir():
        if any(final.iterdir()) and not (final / "assembly.json").is_file():
            raise ExportError(f"'{final}' exists and is not an assembly package; refusing to replace it")
        old = Path(tempfile.mkdtemp(prefix=".arbench-old-", dir=final.parent))
        os.replace(final, old / "package")
        os.replace(tmp_target, final)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp_target, final)


def export(model: Path, out: Path, *, as_zip: bool = False) -> tuple[Path, AssemblyPackage, list[dict]]:
    """Export `model` to `out`; returns (package path, validated package, validation problems (warnings))."""
    path, package, result = export_with_report(model, out, as_zip=as_zip)
    return path, package, result["problems"]


def export_with_report(model: Path, out: Path, *, as_zip: bool = False, suggest: bool = False
                       ) -> tuple[Path, AssemblyPackage, dict]:
    """Export `model` to `out`; returns (package path, validated package, the exporter's result: "problems"
    (warnings), "scale" (size and units), "suggest" (the suggestion report, with --suggest))."""
    model = model.resolve()
    if not model.is_file():
        raise ExportError(f"model '{model}' does not exist")
    if model.suffix.lower() not in MODEL_SUFFIXES:
        raise ExportError(f"model '{model}' is not a FreeCAD (.FCStd) or STEP (.step, .stp) file")
    final = out.resolve()
    if as_zip and final.suffix != ".zip":
        final = final.with_name(final.name + ".zip")
    final.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".arbench-export-", dir=final.parent) as tmp:
        target = Path(tmp) / ("package.zip" if as_zip else "package")
        result_path = Path(tmp) / "result.json"
        env = dict(os.environ, ARBENCH_EXPORT_MODEL=str(model), ARBENCH_EXPORT_OUT=str(target),
                   ARBENCH_EXPORT_ZIP="1" if as_zip else "0", ARBENCH_EXPORT_SUGGEST="1" if suggest else "0",
                   ARBENCH_EXPORT_RESULT=str(result_path))
        # run the script by path: `freecadcmd SCRIPT` would import it by module name from sys.path, where
        # a copy installed in FreeCAD's Mod folder comes first
        code = f"import runpy; runpy.run_path({str(SCRIPT)!r}, run_name='headless_export')"
        proc = subprocess.run([find_freecadcmd(), "-c", code], env=env, capture_output=True, text=True,
                              timeout=TIMEOUT_S, cwd=tmp)
        if not result_path.is_file():
            tail = (proc.stdout + proc.stderr)[-2000:]
            raise ExportError(f"FreeCAD exited (code {proc.returncode}) without a result:\n{tail}")
        result = json.loads(result_path.read_text())
        if not result["ok"]:
            raise ExportError(result["error"])
        try:
            package = load_package(target)
        except ValidationError as exc:
            raise ExportError(f"the exported assembly.json is not valid: {exc}") from exc
        if target.is_dir():
            os.chmod(target, 0o755)
        _install(target, final)
    return final, package, result


def summary(package: AssemblyPackage) -> list[str]:
    """Human-readable lines: the parts and the liaisons (one per task)."""
    lines = [f"assembly '{package.name}': {len(package.parts)} parts, {len(package.frames)} frames, "
             f"{len(package.tasks)} tasks; mesh chord error <= {package.tessellation.linear_deflection * 1e3:.4f} mm"]
    for p in package.parts:
        mass = f", {p.mass:.3f} kg" if p.mass is not None else ""
        lines.append(f"  part {p.name}{' (fixed)' if p.fixed else ''}{mass}")
    for t in package.tasks:
        par = t.parameters
        if par.type == "insert":
            detail = (f"peg {par.peg_diameter * 1e3:.2f} mm in hole {par.hole_diameter * 1e3:.2f} mm, clearance "
                      f"{par.clearance * 1e3:.3f} mm, length {par.insertion_length * 1e3:.1f} mm")
        elif par.type == "place":
            detail = f"contact area {par.contact_area * 1e6:.0f} mm^2"
            if par.lateral_clearance is not None:
                detail += f", guided with clearance {par.lateral_clearance * 1e3:.3f} mm"
        else:
            detail = (f"M{par.nominal_diameter * 1e3:g}x{par.pitch * 1e3:g}, engagement "
                      f"{par.engagement_length * 1e3:.1f} mm")
        lines.append(f"  liaison {t.name}: {t.moving_part} -> {t.fixed_part} ({t.type}: {detail})")
    for pr in package.precedence:
        lines.append(f"  precedence {pr.before} before {pr.after}")
    return lines


def scale_lines(scale: dict | None) -> list[str]:
    if not scale:
        return []
    smallest = scale.get("smallest_cylinder_mm")
    line = (f"  size: {scale['extent_mm']:.1f} mm across, file unit {scale['file_unit']}"
            + (f", smallest peg or hole {smallest:.2f} mm" if smallest else ""))
    return [line] + ([f"  warning: {scale['warning']}"] if scale.get("warning") else [])


def suggest_lines(report: dict | None) -> list[str]:
    if not report:
        return []
    lines = [f"  suggest: {len(report['created'])} tasks made, {len(report['ambiguous'])} ambiguous left for you, "
             f"{len(report['liaisons'])} other contacts as liaisons (suggest.json)"]
    if report.get("fixed_part"):
        lines.append(f"  fixed part: {report['fixed_part']}")
    lines += [f"  ambiguous: {a['description']}" for a in report["ambiguous"]]
    lines += [f"  not made: {f['suggestion']}: {f['error']}" for f in report["failed"]]
    return lines


def handle(args: argparse.Namespace) -> int:
    try:
        path, package, result = export_with_report(Path(args.model), Path(args.output), as_zip=args.zip,
                                                   suggest=args.suggest)
    except (ExportError, subprocess.TimeoutExpired) as exc:
        if args.json:
            print(json.dumps({"ok": False, "error": str(exc)}))
        else:
            print(f"arbench export: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps({"ok": True, "package": str(path), "name": package.name, "parts": len(package.parts),
                          "part_names": [p.name for p in package.parts],
                          "frames": len(package.frames), "tasks": [t.name for t in package.tasks],
                          "problems": result["problems"], "scale": result.get("scale"),
                          "suggest": result.get("suggest")}, indent=2))
    else:
        print(f"wrote {path}")
        for p in result["problems"]:
            print(f"  {p['severity']}: {p['object']}: {p['message']}")
        print("\n".join(summary(package) + scale_lines(result.get("scale")) + suggest_lines(result.get("suggest"))))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("export", help="export MODEL.(FCStd|step|stp) -o DIR (headless FreeCAD export)")
    p.add_argument("model", help="the FreeCAD model (.FCStd) or a STEP assembly (.step, .stp)")
    p.add_argument("--suggest", action="store_true",
                   help="annotate the unambiguous suggested Insert tasks; the rest goes into suggest.json")
    p.add_argument("-o", "--output", required=True, help="package folder to write (or zip with --zip)")
    p.add_argument("--zip", action="store_true", help="write DIR.zip instead of a folder")
    p.add_argument("--json", action="store_true", help="print a JSON result")
    p.set_defaults(handler=handle)
