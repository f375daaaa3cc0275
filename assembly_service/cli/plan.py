"""`arbench plan PACKAGE [--url URL] [--cell CELL.yaml] [-o PLAN.json] [--json]`: a client of the planner API.

It zips a package folder (or takes a .zip), uploads it, asks for the precedence graph and a plan,
and prints the sequence with the selected skills, or writes the plan to a file. The robot cell is `--cell`, else
a `cell.yaml` beside the package folder (a sample's own cell, e.g. cad_samples/belt_drive/cell.yaml), else the
planner's default (the compressor cell).
"""
from __future__ import annotations

import argparse
import io
import json
import os
import sys
import zipfile
from pathlib import Path
from typing import Any, Callable, Iterator

from assembly_service.cli.files import write_atomic

DEFAULT_URL = "http://127.0.0.1:8000"
CHUNK = 256 * 1024
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)  # fixed: the same folder zips to the same bytes


class ClientError(Exception):
    """The request failed; the message is what the user should read."""


def zip_package(path: Path) -> bytes:
    """The package as zip bytes: a .zip as it is, or a folder with assembly.json and meshes/."""
    if path.is_file():
        if not zipfile.is_zipfile(path):
            raise ClientError(f"{path} is not a zip file or a package folder")
        return path.read_bytes()
    if not (path / "assembly.json").is_file():
        raise ClientError(f"{path} has no assembly.json: pass a package folder (assembly.json + meshes/) or a .zip")
    files = [path / "assembly.json", *sorted((path / "meshes").glob("*.stl"))]
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for f in files:
            info = zipfile.ZipInfo(f.relative_to(path).as_posix(), date_time=_ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            zf.writestr(info, f.read_bytes())
    return buf.getvalue()


class Progress:
    """Step lines on stderr; a byte bar for the upload when stderr is a terminal."""

    def __init__(self, steps: int, quiet: bool = False) -> None:
        self.steps, self.n, self.quiet = steps, 0, quiet
        self.tty = sys.stderr.isatty()

    def step(self, text: str) -> None:
        self.n += 1
        if not self.quiet:
            print(f"[{self.n}/{self.steps}] {text}", file=sys.stderr, flush=True)

    def fraction(self, value: float, message: str) -> None:
        if self.quiet or not self.tty:
            return
        width = 30
        filled = int(width * min(max(value, 0.0), 1.0))
        end = "\n" if value >= 1.0 else ""
        print(f"\r      [{'#' * filled}{'.' * (width - filled)}] {value * 100:5.1f}% {message[:60]:<60}",
              end=end, file=sys.stderr, flush=True)

    def bytes(self, done: int, total: int) -> None:
        if self.quiet or not self.tty:
            return
        width = 30
        filled = int(width * done / max(total, 1))
        end = "\n" if done >= total else ""
        print(f"\r      [{'#' * filled}{'.' * (width - filled)}] {done / 1e6:6.2f}/{total / 1e6:.2f} MB",
              end=end, file=sys.stderr, flush=True)


def _chunks(data: bytes, report: Callable[[int, int], None]) -> Iterator[bytes]:
    for start in range(0, len(data), CHUNK):
        chunk = data[start:start + CHUNK]
        yield chunk
        report(start + len(chunk), len(data))


class Api:
    def __init__(self, url: str, token: str | None, timeout: float) -> None:
        import httpx  # noqa: PLC0415

        headers = {"authorization": f"Bearer {token}"} if token else {}
        self._http = httpx.Client(base_url=url.rstrip("/"), headers=headers, timeout=timeout)
        self._httpx = httpx

    def call(self, method: str, path: str, **kw: Any) -> Any:
        try:
            resp = self._http.request(method, path, **kw)
        except self._httpx.HTTPError as exc:
            raise ClientError(f"cannot reach the planner at {self._http.base_url}: {exc} "
                              f"(is `arbench serve` running? pass --url)") from None
        if resp.status_code >= 400:
            raise ClientError(describe_problem(resp))
        return resp

    def follow_events(self, path: str, report: Callable[[float, str], None]) -> None:
        """Read a server-sent event stream until `done`; a `problem` event becomes a ClientError."""
        event = None
        try:
            with self._http.stream("GET", path) as resp:
                if resp.status_code >= 400:
                    resp.read()
                    raise ClientError(describe_problem(resp))
                for line in resp.iter_lines():
                    if line.startswith("event:"):
                        event = line.split(":", 1)[1].strip()
                    elif line.startswith("data:"):
                        data = json.loads(line.split(":", 1)[1])
                        if event == "progress":
                            report(float(data["fraction"]), str(data["message"]))
                        elif event == "problem":
                            raise ClientError(_problem_text(int(data.get("status", 422)), data))
                        elif event == "done":
                            return
        except self._httpx.HTTPError as exc:
            raise ClientError(f"lost the planner at {self._http.base_url}: {exc}") from None
        raise ClientError(f"the event stream {path} ended without a result")

    def close(self) -> None:
        self._http.close()


def describe_problem(resp: Any) -> str:
    try:
        p = resp.json()
    except ValueError:
        return f"HTTP {resp.status_code}: {resp.text[:500]}"
    return _problem_text(resp.status_code, p)


def _problem_text(status: int, p: dict[str, Any]) -> str:
    lines = [f"HTTP {status} {p.get('title', '')}: {p.get('detail', '')}"]
    for e in p.get("errors", [])[:20]:
        where = e.get("pointer") or e.get("entry") or ""
        lines.append(f"  - {where + ': ' if where else ''}{e.get('detail', '')}")
    for key in ("tasks", "parts"):
        if p.get(key):
            lines.append(f"  {key}: {', '.join(p[key])}")
    if isinstance(p.get("direction"), list):
        lines.append(f"  direction: {format_direction(p['direction'])} (assembly frame)")
    return "\n".join(lines)


def format_direction(v: list[Any]) -> str:
    """A direction as text, e.g. '(0, 0, 1)'; + 0.0 turns a -0 into 0."""
    return "(" + ", ".join(f"{float(c) + 0.0:g}" if isinstance(c, (int, float)) else str(c) for c in v) + ")"


def run_plan(package: Path, url: str, token: str | None, progress: Progress, timeout: float = 300.0,
             request: dict[str, Any] | None = None) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """Upload, precedence, plan: returns (assembly, precedence graph, plan resource)."""
    data = zip_package(package)
    api = Api(url, token, timeout)
    try:
        progress.step(f"uploading {package.name} ({len(data) / 1e6:.2f} MB) to {url}")
        resp = api.call("POST", "/v1/assemblies", content=_chunks(data, progress.bytes),
                        headers={"content-type": "application/zip", "content-length": str(len(data))})
        assembly = resp.json()
        progress.step(f"precedence graph of '{assembly['name']}' ({len(assembly['tasks'])} tasks, "
                      f"virtual disassembly)")
        api.follow_events(assembly["links"]["precedence_graph"] + "/events", progress.fraction)
        precedence = api.call("GET", assembly["links"]["precedence_graph"]).json()
        progress.step("planning: sequence, skills, parameters")
        plan = api.call("POST", assembly["links"]["plans"], json=request or {}).json()
        return assembly, precedence, plan
    finally:
        api.close()


def format_plan(assembly: dict[str, Any], precedence: dict[str, Any], plan: dict[str, Any]) -> str:
    """The human-readable summary: the order of tasks and the skill chosen for each, with why."""
    doc = plan["plan"]
    exact = "" if precedence.get("feasible_sequences_exact", True) else " (estimated)"
    lines = [f"assembly '{assembly['name']}' ({assembly['id']}): {len(assembly['parts'])} parts, "
             f"{len(assembly['tasks'])} tasks, {len(precedence.get('edges', []))} precedence edges, "
             f"{doc.get('feasible_sequences')} feasible sequences{exact}",
             f"plan {plan['id']} (GET {plan['links']['self']})", "sequence:"]
    entries = {e["task"]: e for e in doc.get("entries", [])}
    width = max((len(t) for t in doc.get("sequence", [])), default=4)
    for i, task in enumerate(doc.get("sequence", []), 1):
        e = entries.get(task, {})
        change = " [tool change]" if e.get("tool_change") else ""
        lines.append(f"  {i}. {task:<{width}}  {e.get('type', '?'):<6} {e.get('moving_part', '?')} -> "
                     f"{e.get('fixed_part', '?')}  skill {e.get('skill', '?')}{change}")
        reason = (e.get("selection") or {}).get("reason")
        if reason:
            lines.append(f"     why: {reason}")
        process = e.get("process_parameters")
        if process:
            units = {"insertion_force": "N", "dither_amplitude": "N m"}
            shown = [f"{k.replace('_', ' ')} {process[k]:.4g} {u}" for k, u in units.items()
                     if isinstance(process.get(k), (int, float))]
            if shown:
                lines.append(f"     process ({process.get('source', 'fuzzy')}): " + ", ".join(shown))
    for w in doc.get("warnings", []):
        lines.append(f"warning: {w}")
    return "\n".join(lines) + "\n"


CELL_FILE = "cell.yaml"  # a sample's own robot cell, beside its package folder


def cell_request(package: Path, cell: Path | None) -> dict[str, Any]:
    """The plan request's `cell`: the given file, else the package folder's sibling cell.yaml, else none."""
    if cell is None:
        beside = package.resolve().parent / CELL_FILE
        if not (package.is_dir() and beside.is_file()):
            return {}
        cell = beside
    import yaml

    try:
        doc = yaml.safe_load(cell.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ClientError(f"cell file '{cell}': {exc}") from None
    if not isinstance(doc, dict):
        raise ClientError(f"cell file '{cell}': not a cell document (a YAML mapping)")
    return {"cell": doc}


def _run(args: argparse.Namespace) -> int:
    token = args.token or os.environ.get("ARBENCH_API_TOKEN") or None
    progress = Progress(3, quiet=args.json and args.output is None)
    try:
        request = cell_request(Path(args.package), args.cell and Path(args.cell))
        assembly, precedence, plan = run_plan(Path(args.package), args.url, token, progress, request=request,
                                              timeout=args.timeout)
    except ClientError as exc:
        print(f"arbench plan: {exc}", file=sys.stderr)
        return 1
    if args.output:
        write_atomic(Path(args.output), json.dumps(plan["plan"], indent=2) + "\n")
        print(f"plan {plan['id']} written to {args.output}", file=sys.stderr)
    if args.json:
        print(json.dumps(plan, indent=2))
    elif not args.output:
        print(format_plan(assembly, precedence, plan), end="")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="upload a package to the planner API and plan it",
                       description="Upload an assembly package (folder or .zip), then print the planned sequence "
                                   "and skills, or write the plan with -o.")
    p.add_argument("package", metavar="PACKAGE", help="package folder (assembly.json + meshes/) or .zip")
    p.add_argument("--url", default=os.environ.get("ARBENCH_URL", DEFAULT_URL),
                   help=f"planner base URL (default {DEFAULT_URL}, or ARBENCH_URL)")
    p.add_argument("--cell", metavar="CELL.yaml", help=f"the robot cell (default: {CELL_FILE} beside the package "
                   "folder if there is one, else the planner's compressor cell)")
    p.add_argument("-o", "--output", metavar="PLAN.json", help="write the plan document to this file")
    p.add_argument("--json", action="store_true", help="print the plan resource as JSON")
    p.add_argument("--token", help="API token (default: ARBENCH_API_TOKEN)")
    p.add_argument("--timeout", type=float, default=300.0, help="seconds per request")
    p.set_defaults(handler=_run)
