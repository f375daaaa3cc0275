"""Executions: start one of a plan (202 + Location), read it, control it, stream its records, get its traces.

Also a plan task's machine drawing: `GET /v1/plans/{id}/tasks/{task}/diagram.svg`.
"""
from __future__ import annotations

import asyncio
import json
from enum import Enum
from typing import Any, AsyncIterator, Literal

from fastapi import APIRouter, Body, Depends, Request, Response
from fastapi.responses import StreamingResponse
from pydantic import Field
from sqlalchemy.orm import Session

from assembly_service.app.problems import ProblemError, not_found, responses
from assembly_service.app.routers.plans import get_plan_row
from assembly_service.app.schemas import ApiModel
from assembly_service.app.services import get_session
from assembly_service.app.viewer import show_in_viewer, viewer_url
from assembly_service.db.models import ExecutionRow, PlanRow
from assembly_service.execution import traces
from assembly_service.execution.runs import ExecutionRuns
from assembly_service.planning.plan import load_plan
from skills.composed.draw import draw_svg
from skills.executor import ControlConflict
from skills.scenario import Scenario

router = APIRouter(tags=["executions"])
EVENT_STREAM = "text/event-stream"
FOLLOW_TIMEOUT = 1.0  # s a live stream waits for a record before checking the client is still there


class ExecutionRequest(ApiModel):
    seed: int = Field(default=0, description="the scenario's and the sensors' seed")
    scenario: Scenario | None = Field(default=None, description="the simulator's truth; default: the belief")
    speed: float = Field(default=0.0, ge=0, le=100, description="1 = real time, 5 = five times, 0 = as fast as possible")


class PoseError(ApiModel):
    position_m: float
    angle_rad: float


class TaskResult(ApiModel):
    task: str
    status: str = Field(description="the machine's outcome: succeeded when it reached its final state")
    verified: bool | None = Field(default=None, description="scoring: the released part's pose_error within "
                                  "`tolerance` (assembled); null for an unscored or unfinished task")
    tolerance: PoseError | None = Field(default=None, description="the acceptance pose_error was checked against")
    attempts: list[dict[str, Any]]
    composed_skill: str
    state: str | None
    pose_error: PoseError | None
    final_axial_force_n: float | None
    setpoint_n: float | None
    duration_s: float | None
    tool_change: "TaskResult | None" = Field(default=None, description="the tool change run just before this task "
                                             "(the tool_change machine: its status, state, attempts, duration)")


class ExecutionResource(ApiModel):
    id: str
    plan_id: str
    status: Literal["queued", "running", "paused", "succeeded", "failed", "aborted", "interrupted"]
    seed: int
    speed: float
    tasks: list[TaskResult]
    links: dict[str, str]
    viewer_url: str | None = Field(default=None, description="opens the execution in the browser viewer "
                                                             "(served beside the API by arbench serve)")


class TraceTable(ApiModel):
    columns: list[str]
    rows: list[dict[str, Any]] = Field(description="one per 50 Hz sample: t, task, state, held, gripper_width, q1..q7, "
                                                    "fx..tz (task frame), fz_setpoint")


STRING = {"schema": {"type": "string"}}


class TraceFormat(str, Enum):
    csv = "csv"
    json = "json"


def get_runs(request: Request) -> ExecutionRuns:
    return request.app.state.executions


def get_execution_row(execution_id: str, session: Session = Depends(get_session)) -> ExecutionRow:
    row = session.get(ExecutionRow, execution_id)
    if row is None:
        raise not_found("execution", execution_id)
    return row


def resource(row: ExecutionRow, runs: ExecutionRuns, viewer: str | None = None) -> dict[str, Any]:
    base = f"/v1/executions/{row.id}"
    return {"id": row.id, "plan_id": row.plan_id, "status": row.status, "seed": row.request["seed"],
            "speed": row.request["speed"], "tasks": runs.task_results(row),
            "links": {"self": base, "plan": f"/v1/plans/{row.plan_id}", "events": f"{base}/events",
                      "traces": f"{base}/traces", "force_plot": f"{base}/force-plot.png",
                      **{c: f"{base}/{c}" for c in ("pause", "resume", "step", "abort")}}, "viewer_url": viewer}


@router.post("/v1/plans/{plan_id}/executions", status_code=202, response_model=ExecutionResource,
             responses={202: {"description": "accepted: the execution runs in a worker", "headers": {"Location": {
                 "description": "the execution's URL", "schema": {"type": "string"}}}},
                 **responses(401, 404, 422, 500)}, summary="Execute the plan on the simulated cell")
def start_execution(response: Response, http: Request, request: ExecutionRequest = Body(ExecutionRequest()),
                    plan_row: PlanRow = Depends(get_plan_row), runs: ExecutionRuns = Depends(get_runs)) -> dict:
    if request.scenario is not None:
        with_parts = {p["name"] for p in _package_parts(plan_row)}
        unknown = sorted(set(request.scenario.offsets) - with_parts)
        if unknown:
            raise ProblemError(422, "validation-failed", "Invalid input",
                               f"scenario offsets name parts the assembly does not have: {', '.join(unknown)}",
                               errors=[{"pointer": f"/scenario/offsets/{u}", "detail": "no such part"} for u in unknown])
    row = runs.start(plan_row, request.seed, request.scenario, request.speed)
    response.headers["Location"] = f"/v1/executions/{row.id}"
    show_in_viewer(http, row.id)  # the viewer follows the newest execution
    return resource(row, runs, viewer_url(http, row.id))


def _package_parts(plan_row: PlanRow) -> list[dict]:
    return plan_row.assembly.package.get("parts", [])


@router.get("/v1/executions/{execution_id}", response_model=ExecutionResource, responses=responses(401, 404, 422, 500),
            summary="An execution's status and per-task results")
def read_execution(http: Request, row: ExecutionRow = Depends(get_execution_row),
                   runs: ExecutionRuns = Depends(get_runs)) -> dict:
    return resource(row, runs, viewer_url(http, row.id))


def _control(command: str):
    def route(execution_id: str, session: Session = Depends(get_session), runs: ExecutionRuns = Depends(get_runs)):
        row = get_execution_row(execution_id, session)
        try:
            runs.control(execution_id, command)
        except ControlConflict as exc:
            session.refresh(row)
            raise ProblemError(409, "state-conflict", "Conflict with the execution's state", str(exc),
                               execution_id=execution_id, status_now=row.status) from None
        session.refresh(row)
        return resource(row, runs)
    route.__name__ = f"{command}_execution"
    return route


for _command in ("pause", "resume", "step", "abort"):
    router.add_api_route(f"/v1/executions/{{execution_id}}/{_command}", _control(_command), methods=["POST"],
                         response_model=ExecutionResource, responses=responses(401, 404, 409, 422, 500),
                         summary=f"{_command.capitalize()} the execution (409 when its state does not allow it)")


@router.get("/v1/executions/{execution_id}/events", response_class=StreamingResponse,
            responses={200: {"description": "every record from the start, then live ones: event, sample, status",
                             "content": {EVENT_STREAM: {"schema": {"type": "string"}}}}, **responses(401, 404, 500)},
            summary="The execution's records as server-sent events, replayed from the start")
async def execution_events(request: Request, row: ExecutionRow = Depends(get_execution_row),
                           runs: ExecutionRuns = Depends(get_runs)) -> StreamingResponse:
    eid = row.id

    async def stream() -> AsyncIterator[str]:
        seq = 0
        while True:
            batch = await asyncio.to_thread(_next_batch, runs, eid, seq)
            for rec in batch:
                yield f"id: {rec['seq']}\nevent: {rec['kind']}\ndata: {json.dumps(rec, separators=(',', ':'))}\n\n"
            seq += len(batch)
            ended = any(r["kind"] == "status" and r["status"] in ("succeeded", "failed", "aborted", "interrupted")
                        for r in batch)
            live = runs.live(eid)
            if ended or (not batch and (live is None or live.stream.closed)) or await request.is_disconnected():
                break

    return StreamingResponse(stream(), media_type=EVENT_STREAM, headers={"Cache-Control": "no-store"})


def _next_batch(runs: ExecutionRuns, eid: str, seq: int, limit: int = 500) -> list[dict]:
    out = []
    for rec in runs.records(eid, seq, timeout=FOLLOW_TIMEOUT):
        out.append(rec)
        if len(out) >= limit:
            break
    return out


@router.get("/v1/executions/{execution_id}/traces", response_class=Response, responses={200: {"model": TraceTable, "content": {"text/csv": STRING}},
                                                               **responses(401, 404, 422, 500)},
            summary="Joint and F/T traces at 50 Hz of sim time, as CSV or JSON")
def execution_traces(format: TraceFormat = TraceFormat.csv, row: ExecutionRow = Depends(get_execution_row),
                     runs: ExecutionRuns = Depends(get_runs)) -> Response:
    table = traces.rows(list(runs.records(row.id, 0, timeout=0)))
    if format is TraceFormat.json:
        return Response(json.dumps({"columns": traces.COLUMNS, "rows": table}), media_type="application/json")
    return Response(traces.to_csv(table), media_type="text/csv")


@router.get("/v1/executions/{execution_id}/force-plot.png", response_class=Response, responses={200: {"content": {"image/png": STRING}},
                                                                       **responses(401, 404, 500)},
            summary="Force along the task axis and insertion velocity of each insertion (paper 4, Fig. 7)")
def force_plot(row: ExecutionRow = Depends(get_execution_row), runs: ExecutionRuns = Depends(get_runs)) -> Response:
    return Response(traces.force_plot_png(list(runs.records(row.id, 0, timeout=0))), media_type="image/png")


@router.get("/v1/plans/{plan_id}/tasks/{task}/diagram.svg", response_class=Response, responses={200: {"content": {"image/svg+xml": STRING}},
                                                                      **responses(401, 404, 500)},
            summary="The task's composed-skill state machine, drawn")
def diagram(task: str, plan_row: PlanRow = Depends(get_plan_row)) -> Response:
    plan = load_plan(plan_row.plan)
    entry = next((e for e in plan.entries if e.task == task), None)
    if entry is None:
        raise ProblemError(404, "not-found", "Not found", f"plan '{plan_row.id}' has no task '{task}'",
                           plan_id=plan_row.id, task=task, tasks=[e.task for e in plan.entries])
    return Response(draw_svg(entry.composed_skill, f"{task}: {entry.composed_skill.name}"), media_type="image/svg+xml")
