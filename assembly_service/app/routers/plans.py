"""Plans: `POST /v1/assemblies/{id}/plans`, `GET /v1/plans/{id}`, and one task's skill spec as a download."""
from __future__ import annotations

import json
import uuid

from fastapi import APIRouter, Body, Depends, Response
from sqlalchemy import select
from sqlalchemy.orm import Session

from assembly_service.app import planning_runs
from assembly_service.app.problems import ProblemError, not_found, responses
from assembly_service.app.routers.assemblies import get_assembly_row
from assembly_service.app.schemas import PlanList, PlanRequest, PlanResource, plan_resource, plan_summary
from assembly_service.app.services import Services, get_services, get_session
from assembly_service.db.models import AssemblyRow, PlanRow
from assembly_service.planning import PlanEntry

router = APIRouter(tags=["plans"])


def get_plan_row(plan_id: str, session: Session = Depends(get_session)) -> PlanRow:
    row = session.get(PlanRow, plan_id)
    if row is None:
        raise not_found("plan", plan_id)
    return row


@router.post("/v1/assemblies/{assembly_id}/plans", status_code=201, response_model=PlanResource,
             responses={201: {"description": "the new plan", "headers": {"Location": {
                 "description": "the plan's URL", "schema": {"type": "string"}}}},
                 **responses(401, 404, 422, 500)}, summary="Plan the assembly: sequence, skills, parameters")
def create_plan(response: Response, request: PlanRequest = Body(PlanRequest()),
                row: AssemblyRow = Depends(get_assembly_row), session: Session = Depends(get_session),
                services: Services = Depends(get_services)) -> dict:
    plan = planning_runs.plan(services, session, row, request.cell, request.rules)
    plan_row = PlanRow(id=str(uuid.uuid4()), assembly_id=row.id, request=request.model_dump(mode="json"),
                       plan=plan.model_dump(mode="json"))
    session.add(plan_row)
    session.commit()
    response.headers["Location"] = f"/v1/plans/{plan_row.id}"
    return plan_resource(plan_row)


@router.get("/v1/assemblies/{assembly_id}/plans", response_model=PlanList, responses=responses(401, 404, 422, 500),
            summary="The plans made for this assembly, oldest first")
def list_plans(row: AssemblyRow = Depends(get_assembly_row), session: Session = Depends(get_session)) -> dict:
    # only the columns a summary shows: the stored plans are large, and parsing each of them made the list slow
    rows = session.execute(select(PlanRow.id, PlanRow.assembly_id, PlanRow.created_at,
                                  PlanRow.plan["sequence"].label("sequence"))
                           .where(PlanRow.assembly_id == row.id).order_by(PlanRow.created_at, PlanRow.id)).all()
    return {"items": [plan_summary(r) for r in rows], "total": len(rows)}


@router.get("/v1/plans/{plan_id}", response_model=PlanResource, responses=responses(401, 404, 422, 500),
            summary="Read a plan")
def read_plan(row: PlanRow = Depends(get_plan_row)) -> dict:
    return plan_resource(row)


@router.get("/v1/plans/{plan_id}/skills/{task}", response_model=PlanEntry, responses=responses(401, 404, 422, 500),
            summary="One task's composed skill with its full parameters, as a JSON download")
def download_skill(task: str, row: PlanRow = Depends(get_plan_row)) -> Response:
    entry = next((e for e in row.plan.get("entries", []) if e["task"] == task), None)
    if entry is None:
        raise ProblemError(404, "not-found", "Not found", f"plan '{row.id}' has no task '{task}'", plan_id=row.id,
                           task=task, tasks=[e["task"] for e in row.plan.get("entries", [])])
    return Response(json.dumps(entry, indent=2), media_type="application/json",
                    headers={"Content-Disposition": f'attachment; filename="{task}.skill.json"'})
