"""`arbench demo`: the main job, end to end, on the compressor sample.

1. export the annotated FreeCAD model headless (the workbench, through freecadcmd);
2. print its liaisons;
3. start the planner on 127.0.0.1 (a temporary data folder), upload the package as `arbench plan` does,
   and print the sequence, the selected skills and their fuzzy process parameters;
4. execute the plan through the API: the executor runs each task's composed-skill machine (the plan's,
   bound with the fuzzy force and dither) on the simulated iiwa, every task including place_lid, and the
   traces (CSV), the force plot (PNG, like paper 4's Fig. 7) and the event log are written to the out folder.

The browser viewer is served beside the planner and its URL printed before the execution starts (at 1x, to
be watched; `--headless` runs it as fast as possible); the demo then keeps serving until interrupted, or
exits at once with `--exit`. The exit code is 0 only when every task succeeded and its pose error was verified
within its tolerance, as for `arbench execute`.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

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


def plan_and_execute(package_dir: Path, url: str, out: Path, speed: float) -> tuple[dict, dict, dict, dict]:
    """Plan on the local planner at `url`, then execute the plan's machines through its API (every task,
    place_lid too); the traces (CSV) and the force plot (PNG) are saved in `out`."""
    import httpx

    from assembly_service.cli.execute import follow, format_result
    from assembly_service.cli.plan import Progress, format_plan, run_plan

    _step(3, f"planning on the arbench planner at {url}")
    assembly, precedence, plan = run_plan(package_dir, url, None, Progress(3))
    print(format_plan(assembly, precedence, plan), end="")
    for edge in precedence.get("edges", []):
        print(f"  precedence: {edge['before']} before {edge['after']} ({edge['reason']})")
    _step(4, "executing the plan's composed skills in the simulator (KUKA LBR iiwa 14, gripper, F/T, contact)")
    with httpx.Client(base_url=url, timeout=60) as client:
        resp = client.post(f"/v1/plans/{plan['id']}/executions", json={"seed": 0, "speed": speed})
        location = resp.headers["location"]
        print(f"  watch it in the browser viewer: {resp.json()['viewer_url']}", flush=True)
        follow(client, location, len(plan["plan"]["entries"]), quiet=False)
        execution = client.get(location).json()
        write_atomic(out / "traces.csv", client.get(f"{location}/traces", params={"format": "csv"}).text)
        write_atomic(out / "force_plot.png", client.get(f"{location}/force-plot.png").content)
        events = [json.loads(line[6:]) for line in client.get(f"{location}/events").text.splitlines()
                  if line.startswith("data: ")]
    write_atomic(out / "events.jsonl", "".join(json.dumps(r) + "\n" for r in events if r["kind"] != "sample"))
    print(format_result(execution), end="")
    print(f"  traces in {out / 'traces.csv'}, force plot in {out / 'force_plot.png'}, events in {out / 'events.jsonl'}")
    return assembly, precedence, plan, execution


def run_demo(out: Path, use_freecad: bool = True, headless: bool = False, keep_serving: bool = False,
             on_result: Callable[[dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """The whole job; `on_result` gets the result document while the planner and viewer still serve,
    before `keep_serving` waits for Ctrl-C."""
    from assembly_service.app.local_server import local_service
    from assembly_service.settings import Settings

    out.mkdir(parents=True, exist_ok=True)
    package_dir = export_compressor(out, use_freecad)
    _step(2, "starting the planner and the browser viewer on 127.0.0.1 (temporary data folder)")
    with tempfile.TemporaryDirectory(prefix="arbench-demo-") as data_dir, \
            local_service(Settings.from_env({}, data_dir=Path(data_dir), viewer_port=os.environ.get("ARBENCH_VIEWER_PORT")),
                          viewer=True) as (url, app):
        assembly, precedence, plan, execution = plan_and_execute(package_dir, url, out, 0.0 if headless else 1.0)
        result = {"package": str(package_dir), "sequence": plan["plan"]["sequence"],
                  "precedence": precedence.get("edges", []), "status": execution["status"],
                  "execution": execution["tasks"], "viewer_url": execution["viewer_url"],
                  "traces_csv": str(out / "traces.csv"), "force_plot_png": str(out / "force_plot.png"),
                  "events": str(out / "events.jsonl")}
        write_atomic(out / "demo.json", json.dumps(result, indent=2) + "\n")
        if on_result is not None:
            on_result(result)
        if keep_serving:
            print(f"serving the planner at {url} and the viewer at {app.state.viewer.url} "
                  f"(this run: {execution['viewer_url']}); Ctrl-C to stop", file=sys.stderr, flush=True)
            try:
                while True:
                    time.sleep(3600)
            except KeyboardInterrupt:
                pass
    return result


def _run(args: argparse.Namespace) -> int:
    # With --json, stdout carries only the JSON document; the human-readable report goes to stderr.
    stdout = sys.stdout

    def report(result: dict[str, Any]) -> None:
        if args.json:
            print(json.dumps(result, indent=2), file=stdout, flush=True)
        failed = [r["task"] for r in result["execution"] if r["status"] != "succeeded"]
        unverified = [r["task"] for r in result["execution"] if r["status"] == "succeeded" and r.get("verified") is not True]
        if failed:
            print(f"arbench demo: execution failed for {', '.join(failed)}", file=sys.stderr)
        if unverified:
            print(f"arbench demo: not assembled within tolerance: {', '.join(unverified)}", file=sys.stderr)
        if not failed and not unverified:
            print(f"done: results in {args.out}; viewer {result['viewer_url']}", file=sys.stderr, flush=True)

    with contextlib.redirect_stdout(sys.stderr) if args.json else contextlib.nullcontext():
        result = run_demo(Path(args.out), use_freecad=not args.no_export, headless=args.headless,
                          keep_serving=not args.exit, on_result=report)
    return exit_code(result)


def exit_code(result: dict[str, Any]) -> int:
    """0 only when every task succeeded and scoring verified its part within its tolerance (as `arbench execute`)."""
    from assembly_service.cli.execute import all_assembled

    return 0 if all_assembled({"status": result["status"], "tasks": result["execution"]}) else 1


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="the main job, end to end, on the compressor sample",
                       description="Export the compressor sample with FreeCAD, plan it on a local planner, and "
                                   "execute the plan's composed skills in the simulator.")
    p.add_argument("--out", default="out/demo", help="folder for the package, traces and demo.json (default out/demo)")
    p.add_argument("--no-export", action="store_true", help="use the committed package instead of exporting with FreeCAD")
    p.add_argument("--json", action="store_true", help="print the result as JSON (with the viewer_url)")
    p.add_argument("--headless", action="store_true", help="nobody watches: execute as fast as possible "
                                                           "(default 1x, to follow in the viewer)")
    p.add_argument("--exit", action="store_true", help="exit when done instead of serving the viewer until Ctrl-C")
    p.set_defaults(handler=_run)
