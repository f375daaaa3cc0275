"""`/v1/assemblies/{id}/liaison-graph` and `/precedence-graph`: computed once per assembly, then reused."""
from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Depends, Query, Request, Response
from sqlalchemy.orm import Session

from assembly_service.app import planning_runs
from assembly_service.app.negotiation import MEDIA_TYPES, GraphFormat, choose
from assembly_service.app.problems import responses
from assembly_service.app.routers.assemblies import get_assembly_row
from assembly_service.app.services import Services, get_services, get_session
from assembly_service.db.models import AssemblyRow
from assembly_service.planning import LiaisonGraph, PrecedenceGraph

router = APIRouter(prefix="/v1/assemblies", tags=["graphs"])


def _graph_responses(model: type) -> dict[int | str, dict[str, Any]]:
    return {200: {"description": "the graph as JSON, GraphML or DOT", "content": {
        MEDIA_TYPES[GraphFormat.json]: {"schema": {"$ref": f"#/components/schemas/{model.__name__}"}},
        MEDIA_TYPES[GraphFormat.graphml]: {"schema": {"type": "string"}},
        MEDIA_TYPES[GraphFormat.dot]: {"schema": {"type": "string"}}}},
        **responses(401, 404, 406, 422, 500)}


def _render(graph: LiaisonGraph | PrecedenceGraph, fmt: GraphFormat) -> Response:
    if fmt is GraphFormat.graphml:
        return Response(graph.to_graphml(), media_type=MEDIA_TYPES[fmt])
    if fmt is GraphFormat.dot:
        return Response(graph.to_dot(), media_type=MEDIA_TYPES[fmt])
    return Response(graph.model_dump_json(), media_type=MEDIA_TYPES[fmt])


@router.get("/{assembly_id}/liaison-graph", response_model=LiaisonGraph, responses=_graph_responses(LiaisonGraph),
            summary="Parts as nodes; tasks, and contacts no task covers, as edges")
def liaison(request: Request, row: AssemblyRow = Depends(get_assembly_row), session: Session = Depends(get_session),
            services: Services = Depends(get_services),
            format: GraphFormat | None = Query(None, description="overrides the Accept header")) -> Response:
    fmt = choose(format, request.headers.get("accept"))
    return _render(planning_runs.liaison(services, session, row), fmt)


@router.get("/{assembly_id}/precedence-graph", response_model=PrecedenceGraph,
            responses=_graph_responses(PrecedenceGraph),
            summary="Which tasks must come before which, by virtual disassembly; a cycle is a 422")
def precedence(request: Request, row: AssemblyRow = Depends(get_assembly_row), session: Session = Depends(get_session),
               services: Services = Depends(get_services),
               format: GraphFormat | None = Query(None, description="overrides the Accept header")) -> Response:
    fmt = choose(format, request.headers.get("accept"))
    return _render(planning_runs.precedence(services, session, row), fmt)
