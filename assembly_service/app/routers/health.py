"""`/healthz`: is the service up, and can it reach its database."""
from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from fastapi import APIRouter, Depends
from sqlalchemy import text

from assembly_service.app.problems import ProblemError, responses
from assembly_service.app.schemas import Health
from assembly_service.app.services import Services, get_services

router = APIRouter(tags=["health"])


def _version() -> str:
    try:
        return version("arbench")
    except PackageNotFoundError:
        return "unknown"


@router.get("/healthz", response_model=Health, responses=responses(500, 503))
def healthz(services: Services = Depends(get_services)) -> Health:
    try:
        with services.db.engine.connect() as conn:
            conn.execute(text("SELECT 1"))
    except Exception as exc:
        raise ProblemError(503, "unavailable", "Service unavailable", f"the database is unreachable: {exc}") from exc
    return Health(status="ok", database=services.db.backend, version=_version())
