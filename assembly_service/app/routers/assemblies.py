"""`/v1/assemblies`: upload (idempotent by content), list, read and delete assembly packages."""
from __future__ import annotations

from fastapi import APIRouter, Depends, Query, Request, Response
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from assembly_service.app import records
from assembly_service.app.problems import not_found, responses
from assembly_service.app.schemas import AssemblyDetail, AssemblyPage, detail, summary
from assembly_service.app.services import Services, get_services, get_session
from assembly_service.app.upload import REQUEST_BODY, read_upload
from assembly_service.db.models import AssemblyRow

router = APIRouter(prefix="/v1/assemblies", tags=["assemblies"])
LOCATION = {"Location": {"description": "the assembly's URL", "schema": {"type": "string"}}}


def get_assembly_row(assembly_id: str, session: Session = Depends(get_session)) -> AssemblyRow:
    row = session.get(AssemblyRow, assembly_id)
    if row is None:
        raise not_found("assembly", assembly_id)
    return row


@router.post(
    "", status_code=201, response_model=AssemblyDetail, openapi_extra={"requestBody": REQUEST_BODY},
    responses={201: {"description": "a new assembly", "headers": LOCATION},
               200: {"model": AssemblyDetail, "description": "the same content was uploaded before: that assembly",
                     "headers": LOCATION},
               **responses(400, 401, 413, 415, 422, 500)},
    summary="Upload an assembly package",
)
async def create_assembly(request: Request, response: Response,
                          services: Services = Depends(get_services)) -> dict:
    """Validates the whole package; 201 for a new assembly, 200 when identical content already exists."""
    files = await read_upload(request, services.limits)
    row, created = await run_in_threadpool(records.store_upload, services, files)
    response.status_code = 201 if created else 200
    response.headers["Location"] = f"/v1/assemblies/{row.id}"
    return detail(row)


@router.get("", response_model=AssemblyPage, responses=responses(401, 422, 500), summary="List assemblies")
def list_assemblies(limit: int = Query(20, ge=1, le=100), offset: int = Query(0, ge=0, le=10**9),
                    session: Session = Depends(get_session)) -> dict:
    rows, total = records.page(session, limit, offset)
    nxt = f"/v1/assemblies?limit={limit}&offset={offset + limit}" if offset + limit < total else None
    return {"items": [summary(r) for r in rows], "total": total, "limit": limit, "offset": offset, "next": nxt}


@router.get("/{assembly_id}", response_model=AssemblyDetail, responses=responses(401, 404, 422, 500),
            summary="Read an assembly")
def read_assembly(row: AssemblyRow = Depends(get_assembly_row)) -> dict:
    return detail(row)


@router.delete("/{assembly_id}", status_code=204, responses=responses(401, 404, 422, 500),
               summary="Delete an assembly, its plans, and meshes no other assembly uses")
def delete_assembly(row: AssemblyRow = Depends(get_assembly_row), session: Session = Depends(get_session),
                    services: Services = Depends(get_services)) -> Response:
    records.delete_assembly(services, session, row)
    return Response(status_code=204)
