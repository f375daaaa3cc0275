"""`GET /v1/assemblies/{id}/precedence-graph/events`: the precedence computation's progress as SSE.

Events: `progress` ({fraction, message}) while the virtual disassembly runs, then one `done`
({href, edges, feasible_sequences}) or one `problem` (RFC 9457 problem details). An assembly whose
graph is already stored answers `done` at once.
"""
from __future__ import annotations

import asyncio
import json
import logging
from typing import Any, AsyncIterator

from fastapi import APIRouter, Depends, Request
from fastapi.responses import StreamingResponse

from assembly_service.app import planning_runs
from assembly_service.app.problems import PROBLEM_BASE, ProblemError, not_found, responses
from assembly_service.app.services import Services, get_services
from assembly_service.db.models import AssemblyRow

router = APIRouter(prefix="/v1/assemblies", tags=["graphs"])
log = logging.getLogger("assembly_service")
EVENT_STREAM = "text/event-stream"
SCHEMAS = {
    "ServerSentEvent": {
        "title": "ServerSentEvent", "type": "object", "required": ["event", "data"],
        "description": "one event of the stream; `data` is JSON: {fraction, message} for progress, "
                       "{href, edges, feasible_sequences} for done, RFC 9457 problem details for problem",
        "properties": {"event": {"type": "string", "enum": ["progress", "done", "problem"]},
                       "data": {"type": "string", "contentMediaType": "application/json"}},
    },
}


def sse(event: str, data: dict[str, Any]) -> str:
    return f"event: {event}\ndata: {json.dumps(data)}\n\n"


def _compute(services: Services, assembly_id: str, path: str, report) -> tuple[str, dict[str, Any]]:
    try:
        with services.db.session() as session:
            row = session.get(AssemblyRow, assembly_id)
            if row is None:
                raise not_found("assembly", assembly_id)
            graph = planning_runs.precedence(services, session, row, progress=report)
        return "done", {"href": f"/v1/assemblies/{assembly_id}/precedence-graph", "edges": len(graph.edges),
                        "feasible_sequences": graph.feasible_sequences}
    except ProblemError as exc:
        return "problem", exc.body(path)
    except Exception as exc:  # the stream has started: report the failure in it
        log.exception("precedence computation failed for %s", assembly_id)
        return "problem", {"type": PROBLEM_BASE + "internal-error", "title": "Internal server error", "status": 500,
                           "detail": f"the precedence computation failed ({type(exc).__name__})", "instance": path,
                           "errors": []}


@router.get("/{assembly_id}/precedence-graph/events", response_class=StreamingResponse,
            responses={200: {"description": "progress events, then `done` or `problem`",
                             "content": {EVENT_STREAM: {"schema": {"$ref": "#/components/schemas/ServerSentEvent"}}}},
                       **responses(401, 404, 422, 500)},
            summary="Compute the precedence graph, streaming its progress (server-sent events)")
async def precedence_events(assembly_id: str, request: Request,
                            services: Services = Depends(get_services)) -> StreamingResponse:
    with services.db.session() as session:
        if session.get(AssemblyRow, assembly_id) is None:
            raise not_found("assembly", assembly_id)
    loop = asyncio.get_running_loop()
    queue: asyncio.Queue[tuple[str, dict[str, Any]]] = asyncio.Queue()
    path = request.url.path

    def report(fraction: float, message: str) -> None:
        loop.call_soon_threadsafe(queue.put_nowait, ("progress", {"fraction": round(fraction, 4), "message": message}))

    def work() -> None:
        result = _compute(services, assembly_id, path, report)
        loop.call_soon_threadsafe(queue.put_nowait, result)

    async def stream() -> AsyncIterator[str]:
        job = loop.run_in_executor(None, work)
        while True:
            event, data = await queue.get()
            yield sse(event, data)
            if event != "progress":
                break
        await job

    return StreamingResponse(stream(), media_type=EVENT_STREAM, headers={"Cache-Control": "no-store"})
