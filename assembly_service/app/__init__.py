"""The HTTP planner service: `create_app(settings)` builds the FastAPI app."""
from __future__ import annotations

from contextlib import asynccontextmanager
from typing import Any, AsyncIterator

from fastapi import Depends, FastAPI
from fastapi.openapi.utils import get_openapi

from assembly_service.app import problems, upload
from assembly_service.app.auth import require_token
from assembly_service.app.routers import assemblies, health
from assembly_service.app.services import Services
from assembly_service.settings import Settings

API_VERSION = "1"


def create_app(settings: Settings | None = None) -> FastAPI:
    """The app, with its database migrated (Alembic, at start-up) and its mesh store ready."""
    settings = settings or Settings.from_env()
    settings.check_bind()
    services = Services.start(settings)
    from assembly_service.execution.runs import ExecutionRuns  # noqa: PLC0415  (it imports the planner and skills)

    executions = ExecutionRuns(services)
    executions.mark_interrupted()  # a service that died left them running

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        yield
        executions.close()
        services.close()

    app = FastAPI(title="arbench assembly planner", version=API_VERSION, lifespan=lifespan,
                  description="Assembly packages in; liaison and precedence graphs, sequences and "
                              "composed-skill plans out. Errors are RFC 9457 problem details.")
    app.state.services = services
    app.state.executions = executions
    problems.install(app)
    app.include_router(health.router)
    secured = [Depends(require_token)]
    app.include_router(assemblies.router, dependencies=secured)
    for router in _planning_routers():
        app.include_router(router, dependencies=secured)
    app.openapi = lambda: _openapi(app)  # type: ignore[method-assign]
    return app


def _planning_routers() -> list[Any]:
    from assembly_service.app.routers import events, executions, graphs, plans  # noqa: PLC0415  (the planner)

    return [graphs.router, events.router, plans.router, executions.router]


def _openapi(app: FastAPI) -> dict[str, Any]:
    if app.openapi_schema is None:
        schema = get_openapi(title=app.title, version=app.version, description=app.description, routes=app.routes)
        from assembly_service.app.routers import events  # noqa: PLC0415

        schema.setdefault("components", {}).setdefault("schemas", {}).update({**upload.SCHEMAS, **events.SCHEMAS})
        if not app.state.services.settings.auth_required:
            _without_security(schema)  # this server takes no token, so its schema asks for none
        app.openapi_schema = problems.problem_openapi(schema)
    return app.openapi_schema


def _without_security(schema: dict[str, Any]) -> None:
    for path_item in schema.get("paths", {}).values():
        for op in path_item.values():
            if isinstance(op, dict):
                op.pop("security", None)
                op.get("responses", {}).pop("401", None)
    schema.get("components", {}).pop("securitySchemes", None)
