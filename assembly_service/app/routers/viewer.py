"""`/viewer/executions/{id}`: show an execution in the viewer (every client) and send the browser there.

Outside /v1 and without the bearer token, since a browser opening a link sends none; it reveals nothing
but a redirect, and the viewer's own port is published on loopback only (docker-compose.yml)."""
from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import RedirectResponse

from assembly_service.app.problems import ProblemError, not_found, responses

router = APIRouter(tags=["viewer"])


@router.get("/viewer/executions/{execution_id}", status_code=303, response_class=RedirectResponse,
            responses={303: {"description": "to the viewer, now showing the execution"}, **responses(404, 500)},
            summary="Open an execution in the browser viewer")
def open_in_viewer(execution_id: str, request: Request) -> RedirectResponse:
    hub = getattr(request.app.state, "viewer", None)
    if hub is None:
        raise ProblemError(404, "not-found", "Not found", "this service runs without the viewer")
    try:
        hub.show(execution_id)
    except KeyError:
        raise not_found("execution", execution_id) from None
    return RedirectResponse(hub.url, status_code=303)
