"""`arbench execute (PLAN.json | --plan-id ID) [--url URL] [--seed N] [--speed S] [--json]`: run a plan through
the API on the simulated cell, with a progress bar, and print each task's result.

With a PLAN.json (as `arbench plan -o` writes it) the package is uploaded (`--package`, default the sample of
the plan's assembly under cad_samples/) and planned with the file's cell and rules; the run goes ahead only if
the planner binds the same machines as the file. With no `--url` it runs on a local planner (a temporary data
folder), like `arbench demo`. The exit code is 0 only when every task succeeded and
its pose error was verified within its tolerance.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import httpx

from assembly_service.cli.plan import ClientError, Progress, run_plan

REPO_ROOT = Path(__file__).resolve().parents[2]


def follow(client: httpx.Client, location: str, total: int, quiet: bool) -> None:
    """Read the execution's SSE stream to its end, drawing a bar of the tasks done and the current state."""
    done, tty = 0, sys.stderr.isatty()
    with client.stream("GET", f"{location}/events", timeout=None) as resp:
        for line in resp.iter_lines():
            if not line.startswith("data: "):
                continue
            rec = json.loads(line[6:])
            if rec["kind"] != "event" or quiet:
                continue
            ev = rec["event"]
            if ev in ("task_succeeded", "task_failed"):
                done += ev == "task_succeeded"
            if ev in ("task_succeeded", "task_failed", "recovery", "aborted"):
                print(("\r" if tty else "") + f"  {rec['task']}: {ev} {_brief(rec['values'])}".ljust(100),
                      file=sys.stderr, flush=True)
            elif ev == "state_entered" and tty:
                width = 30
                filled = int(width * done / max(total, 1))
                print(f"\r  [{'#' * filled}{'.' * (width - filled)}] {done}/{total} {rec['task']}: {rec['state']:<16}"
                      f" t={rec['t']:7.2f} s", end="", file=sys.stderr, flush=True)
    if tty and not quiet:
        print(file=sys.stderr)


def _brief(values: dict[str, Any]) -> str:
    keep = {k: values[k] for k in ("why", "reason", "error_state", "duration_s") if k in values}
    return json.dumps(keep)[:200] if keep else ""


def format_result(body: dict[str, Any]) -> str:
    lines = [f"execution {body['id']}: {body['status']}"]
    for t in body["tasks"]:
        pe = t.get("pose_error") or {}
        pos = f"{pe['position_m'] * 1e3:.3f} mm / {pe['angle_rad'] * 57.29577951:.3f} deg" if pe else "-"
        force = "-" if t.get("final_axial_force_n") is None else f"{t['final_axial_force_n']:.1f} N"
        setp = "" if t.get("setpoint_n") is None else f" (setpoint {t['setpoint_n']:.1f} N)"
        check = {True: "verified", False: "NOT VERIFIED", None: "-"}[t.get("verified")]
        lines.append(f"  {t['task']:<22} {t['status']:<10} {check:<12} {t['composed_skill']:<26} attempts {len(t['attempts'])}"
                     f"  pose error {pos}  force {force}{setp}")
    return "\n".join(lines) + "\n"


def _plan_from_file(path: Path, package: Path | None, url: str, token: str | None, quiet: bool) -> str:
    doc = json.loads(path.read_text())
    doc = doc.get("plan", doc)
    package = package or REPO_ROOT / "cad_samples" / doc["assembly"] / "package"
    if not (package / "assembly.json").exists():
        raise ClientError(f"no package for assembly '{doc['assembly']}' at {package}: pass --package DIR")
    _, _, plan = run_plan(package, url, token, Progress(3, quiet=quiet), request={"cell": doc["cell"],
                                                                                   "rules": doc["rules"]})
    mine = [(e["task"], e.get("composed_skill")) for e in plan["plan"]["entries"]]
    from assembly_service.planning.plan import load_plan  # the file may be a 1.0 plan: migrate it first

    theirs = [(e.task, e.composed_skill.model_dump(mode="json")) for e in load_plan(doc).entries]
    if mine != theirs:
        raise ClientError(f"{path}: the planner binds different machines for this package now; re-plan it "
                          "(arbench plan -o) and execute the new file")
    return plan["id"]


def _run(args: argparse.Namespace) -> int:
    token = args.token or os.environ.get("ARBENCH_API_TOKEN") or None
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    with ExitStack() as stack:
        url = args.url
        if url is None:
            if args.plan_id:
                raise SystemExit("arbench execute: --plan-id needs --url (a plan id names a plan on a running service)")
            from assembly_service.app.local_server import local_server
            from assembly_service.settings import Settings

            data = stack.enter_context(tempfile.TemporaryDirectory(prefix="arbench-execute-"))
            url = stack.enter_context(local_server(Settings.from_env({}, data_dir=Path(data))))
        try:
            plan_id = args.plan_id or _plan_from_file(Path(args.plan), args.package and Path(args.package), url,
                                                      token, args.json)
            client = stack.enter_context(httpx.Client(base_url=url, headers=headers, timeout=60))
            plan = client.get(f"/v1/plans/{plan_id}")
            if plan.status_code != 200:
                raise ClientError(f"plan {plan_id}: {plan.json().get('detail', plan.text)}")
            resp = client.post(f"/v1/plans/{plan_id}/executions", json={"seed": args.seed, "speed": args.speed})
            if resp.status_code != 202:
                raise ClientError(f"the execution was refused: {resp.json().get('detail', resp.text)}")
            location = resp.headers["location"]
            if not args.json:
                print(f"executing plan {plan_id}: {location}", file=sys.stderr)
            follow(client, location, len(plan.json()["plan"]["entries"]), args.json)
            body = client.get(location).json()
        except (ClientError, httpx.HTTPError) as exc:
            print(f"arbench execute: {exc}", file=sys.stderr)
            return 2
    print(json.dumps(body, indent=2) if args.json else format_result(body), end="\n" if args.json else "")
    return 0 if all_assembled(body) else 1


def all_assembled(body: dict[str, Any]) -> bool:
    """Every task's machine succeeded and scoring verified its part within its tolerance."""
    return body["status"] == "succeeded" and all(t["status"] == "succeeded" and t.get("verified") is True
                                                 for t in body["tasks"])


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("execute", help="run a plan on the simulated cell through the API",
                       description="Execute a plan's composed skills on the simulated iiwa, through the API.")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("plan", nargs="?", metavar="PLAN.json", help="a plan document (arbench plan -o)")
    src.add_argument("--plan-id", help="a plan stored on the service at --url")
    p.add_argument("--url", default=None, help="the service (default: a local planner in a temporary folder)")
    p.add_argument("--package", help="the package folder of a PLAN.json (default: cad_samples/<assembly>/package)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--speed", type=float, default=0.0, help="1 = real time, 0 = as fast as possible (default)")
    p.add_argument("--json", action="store_true", help="print the execution resource as JSON")
    p.add_argument("--token", help="API token (default: ARBENCH_API_TOKEN)")
    p.set_defaults(handler=_run)
