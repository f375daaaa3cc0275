"""The service's executions: each runs in its own worker thread, its records go to a JSON-lines file in the
data folder and its status and task results to its database row.

In-process consumers (the viewer) use `ExecutionRuns.records(eid)` to iterate an execution's records from the
start and then live, and `ExecutionRuns.control(eid, command)` / `set_speed(eid, speed)` to drive it. A row
left queued, running or paused by a service that died is marked `interrupted` when the next one starts.
"""
from __future__ import annotations

import logging
import threading
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from assembly_service.db.models import AssemblyRow, ExecutionRow, PlanRow
from assembly_service.execution.recovery import recovery_policy
from assembly_service.execution.tasks import HOME_Q, execution_tasks
from assembly_service.execution.world import world_model
from assembly_service.package.models import AssemblyPackage
from assembly_service.planning.plan import Plan, load_plan
from skills.executor import (Control, ControlConflict, Executor, JsonLinesSink, RecordStream,
                             read_json_lines)
from skills.executor.control import Command
from skills.scenario import Scenario

log = logging.getLogger("assembly_service")
MAX_ATTEMPTS = 3
LIVE_STATUSES = ("queued", "running", "paused")


@dataclass
class LiveRun:
    id: str
    control: Control
    stream: RecordStream
    thread: threading.Thread
    executor: Executor | None = None


class ExecutionRuns:
    def __init__(self, services: Any) -> None:
        self.services = services
        self.dir = Path(services.settings.data_dir) / "executions"
        self.dir.mkdir(parents=True, exist_ok=True)
        self._live: dict[str, LiveRun] = {}
        self._lock = threading.Lock()

    # -- start-up ----------------------------------------------------------------------------------
    def mark_interrupted(self) -> list[str]:
        """Rows a dead service left live become `interrupted` (their logs get the status record too)."""
        done = []
        with self.services.db.transaction() as session:
            for row in session.query(ExecutionRow).filter(ExecutionRow.status.in_(LIVE_STATUSES)).all():
                row.status = "interrupted"
                row.tasks = [{**t, "status": "interrupted"} if t.get("status") in ("pending", "running") else t
                             for t in row.tasks]
                path = self.dir / row.log
                records = read_json_lines(path) if path.exists() else []
                with path.open("a", encoding="utf-8") as f:
                    f.write('{"kind":"status","seq":%d,"status":"interrupted"}\n' % len(records))
                done.append(row.id)
        return done

    # -- starting ----------------------------------------------------------------------------------
    def start(self, plan_row: PlanRow, seed: int, scenario: Scenario | None, speed: float) -> ExecutionRow:
        plan = load_plan(plan_row.plan)
        eid = str(uuid.uuid4())
        request = {"seed": seed, "scenario": None if scenario is None else scenario.model_dump(mode="json"),
                   "speed": speed}
        tasks = [{"task": e.task, "status": "pending", "verified": None, "attempts": [],
                  "composed_skill": e.composed_skill.name,
                  "state": None, "pose_error": None, "final_axial_force_n": None,
                  "setpoint_n": e.process_parameters.insertion_force if e.process_parameters else None,
                  "duration_s": None, "tool_change": None if e.tool_change_skill is None else {
                      "task": f"{e.task}:tool_change", "status": "pending", "attempts": [],
                      "composed_skill": e.tool_change_skill.name, "state": None, "pose_error": None,
                      "final_axial_force_n": None, "setpoint_n": None, "duration_s": None, "tool_change": None}}
                 for e in plan.entries]
        with self.services.db.transaction() as session:
            row = ExecutionRow(id=eid, plan_id=plan_row.id, status="queued", request=request, tasks=tasks,
                               log=f"{eid}.jsonl")
            session.add(row)
        sink = JsonLinesSink(self.dir / f"{eid}.jsonl")
        stream = RecordStream(sink=lambda rec: self._persist(eid, sink, rec))
        stream.status("queued")
        control = Control(speed=speed)
        thread = threading.Thread(target=self._work, name=f"arbench-execution-{eid[:8]}",
                                  args=(eid, plan_row.assembly_id, plan, seed, scenario, control, stream, sink),
                                  daemon=True)
        live = LiveRun(eid, control, stream, thread)
        with self._lock:
            self._live[eid] = live
        thread.start()
        with self.services.db.session() as session:
            return session.get(ExecutionRow, eid)

    def _persist(self, eid: str, sink: JsonLinesSink, rec: dict) -> None:
        sink(rec)
        if rec["kind"] == "status":
            with self.services.db.transaction() as session:
                row = session.get(ExecutionRow, eid)
                if row is not None:
                    row.status = rec["status"]

    def _work(self, eid: str, assembly_id: str, plan: Plan, seed: int, scenario: Scenario | None, control: Control,
              stream: RecordStream, sink: JsonLinesSink) -> None:
        live = self._live[eid]
        try:
            world = self.world(assembly_id, plan)
            pkg = self._package(assembly_id)
            ex = Executor(world, execution_tasks(pkg, plan), HOME_Q, seed=seed, scenario=scenario,
                          recover=recovery_policy(plan), max_attempts=MAX_ATTEMPTS, control=control, stream=stream,
                          context={"execution": eid})
            live.executor = ex
            ex.run()
            self._save_tasks(eid, [o.to_json() for o in ex.plan_outcomes()])
        except Exception as exc:  # the run could not start or crashed: record why, end failed
            log.exception("execution %s failed", eid)
            stream.event(0.0, None, None, "execution_error", {"error": f"{type(exc).__name__}: {exc}"})
            control.finish()
            stream.status("failed")
            stream.close()
        finally:
            sink.close()

    def _package(self, assembly_id: str) -> AssemblyPackage:
        with self.services.db.session() as session:
            return AssemblyPackage.model_validate(session.get(AssemblyRow, assembly_id).package)

    def world(self, assembly_id: str, plan: Plan):
        """The belief world an execution of `plan` runs against (the viewer draws the same one)."""
        with self.services.db.session() as session:
            row = session.get(AssemblyRow, assembly_id)
            pkg = AssemblyPackage.model_validate(row.package)
            paths = {m.part: str(self.services.store.path(m.mesh_sha256)) for m in row.meshes}
        return world_model(pkg, plan.cell, None, mesh_paths=paths)

    def _save_tasks(self, eid: str, tasks: list[dict]) -> None:
        with self.services.db.transaction() as session:
            row = session.get(ExecutionRow, eid)
            row.tasks = tasks

    # -- reading and control -----------------------------------------------------------------------
    def live(self, eid: str) -> LiveRun | None:
        with self._lock:
            return self._live.get(eid)

    def records(self, eid: str, start: int = 0, timeout: float | None = None) -> Iterator[dict]:
        """The execution's records from `start`, then live ones as they come (blocking up to `timeout` s for
        each); a finished or interrupted execution's come from its log file."""
        run = self.live(eid)
        if run is not None:
            yield from run.stream.follow(start, timeout)
            return
        path = self.dir / f"{eid}.jsonl"
        if path.exists():
            yield from read_json_lines(path)[start:]

    def control(self, eid: str, command: Command) -> None:
        run = self.live(eid)
        if run is None or run.stream.closed:
            raise ControlConflict(f"cannot {command}: execution '{eid}' is not running")
        run.control.command(command)

    def set_speed(self, eid: str, speed: float) -> None:
        run = self.live(eid)
        if run is None or run.stream.closed:
            raise ControlConflict(f"cannot set the speed: execution '{eid}' is not running")
        run.control.set_speed(speed)

    def task_results(self, row: ExecutionRow) -> list[dict]:
        """The per-task results: live from the executor while it runs, else the row's."""
        run = self.live(row.id)
        if run is not None and run.executor is not None:
            return [o.to_json() for o in run.executor.plan_outcomes()]
        return row.tasks

    def close(self, timeout: float = 5.0) -> None:
        """Abort what still runs (it ends safe) and wait a little for the workers."""
        with self._lock:
            runs = list(self._live.values())
        for run in runs:
            if not run.stream.closed:
                try:
                    run.control.command("abort")
                except ControlConflict:
                    pass
        for run in runs:
            run.thread.join(timeout)
