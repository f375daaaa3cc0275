"""`arbench demo`: the main job, end to end, on the compressor sample.

1. export the annotated FreeCAD model headless (the workbench, through freecadcmd);
2. print its liaisons;
3. start the planner on 127.0.0.1 (a temporary data folder), upload the package as `arbench plan` does,
   and print the sequence, the selected skills and their fuzzy process parameters;
4. run the plan's tasks in the simulator: grasp, pre-hole, guarded approach, force-controlled insertion
   with the plan's insertion force and dither, and write each insertion's force trace (CSV and PNG).

The composed-skill state machines are a later issue; until then step 4 runs each task's atomic skills
as a fixed chain, stopping at the first failure event.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

from assembly_service.cli.files import write_atomic

REPO_ROOT = Path(__file__).resolve().parents[2]
COMPRESSOR_MODEL = REPO_ROOT / "cad_samples" / "compressor" / "compressor.FCStd"
COMMITTED_PACKAGE = REPO_ROOT / "cad_samples" / "compressor" / "package"


def _step(n: int, text: str) -> None:
    print(f"[{n}/4] {text}", file=sys.stderr, flush=True)


def export_compressor(out: Path, use_freecad: bool) -> Path:
    from assembly_service.cli.export import ExportError, export, summary

    target = out / "package"
    if use_freecad:
        _step(1, f"exporting {COMPRESSOR_MODEL.relative_to(REPO_ROOT)} with FreeCAD (headless) -> {target}")
        try:
            path, package, problems = export(COMPRESSOR_MODEL, target)
        except ExportError as exc:
            raise SystemExit(f"arbench demo: the export failed: {exc}\n"
                             "(install FreeCAD with `apt-get install -y freecad-python3`, or pass --no-export "
                             "to use the committed package)") from None
        for p in problems:
            print(f"  {p['severity']}: {p['object']}: {p['message']}")
    else:
        from assembly_service.cli.export import load_package

        _step(1, f"using the committed package {COMMITTED_PACKAGE.relative_to(REPO_ROOT)} (--no-export)")
        path, package = COMMITTED_PACKAGE, load_package(COMMITTED_PACKAGE)
    print("\n".join(summary(package)))
    return path


def plan_on_local_planner(package_dir: Path, data_dir: Path) -> tuple[dict, dict, dict]:
    from assembly_service.app.local_server import local_server
    from assembly_service.cli.plan import Progress, format_plan, run_plan
    from assembly_service.settings import Settings

    with local_server(Settings.from_env({}, data_dir=data_dir)) as url:
        _step(3, f"planning on the arbench planner at {url}")
        assembly, precedence, plan = run_plan(package_dir, url, None, Progress(3))
    print(format_plan(assembly, precedence, plan), end="")
    for edge in precedence.get("edges", []):
        print(f"  precedence: {edge['before']} before {edge['after']} ({edge['reason']})")
    return assembly, precedence, plan


def execute_inserts(package_dir: Path, plan: dict[str, Any], out: Path) -> list[dict[str, Any]]:
    """Run every insert task of the plan, in plan order, on one simulated cell; returns a summary per task."""
    from skills.atomic import library
    from skills.atomic.sequence import PREGRASP, grasp_specs, insert_specs, run_chain
    from skills.sim.cell import compressor_cell, make_cell_sim

    doc = plan["plan"]
    entries = {e["task"]: e for e in doc["entries"]}
    cell = compressor_cell(package_dir)
    cs = make_cell_sim(cell)
    results = []
    for task_name in doc["sequence"]:
        task = cell.inserts.get(task_name)
        if task is None:
            print(f"  {task_name}: {entries[task_name]['type']} task — not executed yet (needs the composed-skill "
                  "state machines of the next issue)")
            results.append({"task": task_name, "executed": False})
            continue
        process = entries[task_name]["process_parameters"]
        force, dither = float(process["insertion_force"]), float(process["dither_amplitude"])
        grasp = next(f for f in cell.world.frame_owner(task.grasp_frame)[0].frames if f.name == task.grasp_frame)
        release = [library.open_gripper(),
                   library.move_cartesian(*library.grasp_goal(grasp, PREGRASP), symmetric=True, name="retract")]
        chain = run_chain(cs.runner, grasp_specs(cell.world, task.grasp_frame)
                          + insert_specs(task.task_frame, task.hole_frame, task.depth, force, dither) + release)
        for r in chain:
            print(f"  {task_name}: {r.skill:<18} -> {r.event} after {r.t:.2f} s")
        last = chain[-1]
        summary = {"task": task_name, "executed": True, "ok": all(r.ok for r in chain), "event": last.event,
                   "insertion_force_setpoint": force, "dither_amplitude": dither,
                   "skills": [{"skill": r.skill, "event": r.event, "t": r.t} for r in chain]}
        insertion = next((r for r in chain if r.skill == "cylinder_insert"), None)
        if insertion is not None:
            summary |= _write_trace(out, task_name, insertion, force)
        results.append(summary)
    return results


def _write_trace(out: Path, task: str, result, setpoint: float) -> dict[str, Any]:
    """The insertion's force/velocity trace as CSV and a PNG plot (like paper 4, Fig. 7)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from skills.atomic import LOG_COLUMNS

    csv_path, png_path = out / f"{task}_force.csv", out / f"{task}_force.png"
    csv_text = io.StringIO()
    np.savetxt(csv_text, result.log, delimiter=",", header=",".join(LOG_COLUMNS), comments="", fmt="%.6g")
    write_atomic(csv_path, csv_text.getvalue())
    t, fz, vz, depth = (result.column(c) for c in ("t", "fz", "vz", "depth"))
    fig, (ax_f, ax_v) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    ax_f.plot(t, fz, label="measured $F_z$")
    ax_f.axhline(setpoint, color="k", ls="--", lw=1, label=f"setpoint {setpoint:.1f} N")
    ax_f.set_ylabel("force along task z [N]")
    ax_f.legend(loc="best")
    ax_v.plot(t, vz * 1e3, color="tab:green")
    ax_v.set_ylabel("velocity along task z [mm/s]")
    ax_v.set_xlabel("time [s]")
    fig.suptitle(f"{task}: cylinder_insert")
    fig.tight_layout()
    png = io.BytesIO()
    fig.savefig(png, format="png", dpi=110)
    plt.close(fig)
    write_atomic(png_path, png.getvalue())
    print(f"  {task}: depth {depth[-1] * 1e3:.1f} mm, final F_z {fz[-1]:.1f} N; trace in {csv_path.name}, {png_path.name}")
    return {"depth": float(depth[-1]), "final_force_z": float(fz[-1]), "trace_csv": str(csv_path),
            "trace_png": str(png_path)}


def run_demo(out: Path, use_freecad: bool = True) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    package_dir = export_compressor(out, use_freecad)
    _step(2, "starting the planner (temporary data folder)")
    with tempfile.TemporaryDirectory(prefix="arbench-demo-") as data_dir:
        assembly, precedence, plan = plan_on_local_planner(package_dir, Path(data_dir))
    _step(4, "executing the plan in the simulator (KUKA LBR iiwa 14, gripper, F/T sensor, contact)")
    executed = execute_inserts(package_dir, plan, out)
    result = {"package": str(package_dir), "sequence": plan["plan"]["sequence"],
              "precedence": precedence.get("edges", []), "execution": executed}
    write_atomic(out / "demo.json", json.dumps(result, indent=2) + "\n")
    return result


def _run(args: argparse.Namespace) -> int:
    # With --json, stdout carries only the JSON document; the human-readable report goes to stderr.
    with contextlib.redirect_stdout(sys.stderr) if args.json else contextlib.nullcontext():
        result = run_demo(Path(args.out), use_freecad=not args.no_export)
    if args.json:
        print(json.dumps(result, indent=2))
    failed = [r["task"] for r in result["execution"] if r.get("executed") and not r.get("ok")]
    if failed:
        print(f"arbench demo: execution failed for {', '.join(failed)}", file=sys.stderr)
        return 1
    print(f"done: results in {args.out}", file=sys.stderr)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="the main job, end to end, on the compressor sample",
                       description="Export the compressor sample with FreeCAD, plan it on a local planner, and "
                                   "execute its insertions in the simulator.")
    p.add_argument("--out", default="out/demo", help="folder for the package, traces and demo.json (default out/demo)")
    p.add_argument("--no-export", action="store_true", help="use the committed package instead of exporting with FreeCAD")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(handler=_run)
