"""RFC 9457 problem details: every 4xx/5xx the service sends is `application/problem+json`."""
from __future__ import annotations

import logging
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel, ConfigDict, Field
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import Match

from assembly_service.package.errors import PROBLEM_BASE, PackageError

PROBLEM_JSON = "application/problem+json"
log = logging.getLogger("assembly_service")


class ProblemItem(BaseModel):
    """One thing wrong: where (a JSON pointer, and the part or zip entry when there is one) and what."""

    model_config = ConfigDict(extra="allow")
    pointer: str = Field(description="JSON pointer into the request document ('' for the whole of it)")
    detail: str
    part: str | None = None
    entry: str | None = None


class Problem(BaseModel):
    """RFC 9457 problem details, with `errors` listing every fault found."""

    model_config = ConfigDict(extra="allow", json_schema_extra={"additionalProperties": True})
    type: str = Field(description="URI naming the kind of problem")
    title: str
    status: int = Field(ge=400, le=599)
    detail: str
    instance: str | None = Field(default=None, description="the request path")
    errors: list[ProblemItem] = []


class ProblemError(Exception):
    """Raise from a route to answer with a problem; `extra` adds extension members (e.g. tasks, parts)."""

    def __init__(self, status: int, slug: str, title: str, detail: str,
                 errors: list[dict[str, Any]] | None = None, headers: dict[str, str] | None = None,
                 **extra: Any) -> None:
        super().__init__(detail)
        self.status, self.slug, self.title, self.detail = status, slug, title, detail
        self.errors = errors or []
        self.headers = headers
        self.extra = extra

    def body(self, instance: str | None) -> dict[str, Any]:
        return {"type": PROBLEM_BASE + self.slug, "title": self.title, "status": self.status,
                "detail": self.detail, "instance": instance, "errors": self.errors, **self.extra}


def problem_response(body: dict[str, Any], headers: dict[str, str] | None = None) -> JSONResponse:
    return JSONResponse(body, status_code=body["status"], media_type=PROBLEM_JSON, headers=headers)


def not_found(kind: str, ident: str) -> ProblemError:
    return ProblemError(404, "not-found", "Not found", f"no {kind} with id '{ident}'", **{kind.replace(" ", "_") + "_id": ident})


_HTTP_SLUGS = {400: ("bad-request", "Bad request"), 401: ("unauthorized", "Unauthorized"),
               403: ("forbidden", "Forbidden"), 404: ("not-found", "Not found"),
               405: ("method-not-allowed", "Method not allowed"), 406: ("not-acceptable", "Not acceptable"),
               413: ("upload-too-large", "Upload too large"), 415: ("unsupported-media-type", "Unsupported media type")}


async def _problem_error(request: Request, exc: ProblemError) -> JSONResponse:
    return problem_response(exc.body(request.url.path), exc.headers)


async def _package_error(request: Request, exc: PackageError) -> JSONResponse:
    return problem_response({"type": exc.type, "title": exc.title, "status": exc.status, "detail": exc.detail,
                             "instance": request.url.path, "errors": [e.as_dict() for e in exc.errors]})


# FastAPI's words for a JSON body that json.loads could not finish (e.g. nested too deeply: a RecursionError).
_FASTAPI_BODY_ERROR = "There was an error parsing the body"


async def _http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
    if exc.status_code == 400 and exc.detail == _FASTAPI_BODY_ERROR:
        return problem_response(_malformed_body(request, {"ctx": {"error": "it does not parse, or nests too deeply"}}))
    slug, title = _HTTP_SLUGS.get(exc.status_code, ("http-error", "HTTP error"))
    detail = exc.detail if isinstance(exc.detail, str) else title
    if exc.status_code == 404 and detail == "Not Found":
        detail = f"no route matches {request.url.path}"
    headers = dict(getattr(exc, "headers", None) or {})
    if exc.status_code == 405:
        allowed = allowed_methods(request)
        headers["Allow"] = ", ".join(allowed)
        detail = f"{request.method} is not allowed on {request.url.path}; allowed: {', '.join(allowed)}"
    body = {"type": PROBLEM_BASE + slug, "title": title, "status": exc.status_code, "detail": detail,
            "instance": request.url.path, "errors": []}
    return problem_response(body, headers or None)


HTTP_METHODS = ("GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS")


def allowed_methods(request: Request) -> list[str]:
    """Every method some route of the app answers on this path (Starlette names only the first route's).

    Each method is tried against the app's routes, so routers added later are covered too."""
    routes = request.app.router.routes
    return [m for m in HTTP_METHODS
            if any(route.matches({**request.scope, "method": m})[0] == Match.FULL for route in routes)]


async def _validation_error(request: Request, exc: RequestValidationError) -> JSONResponse:
    malformed = [e for e in exc.errors() if e.get("type") == "json_invalid"]
    if malformed:
        return problem_response(_malformed_body(request, malformed[0]))
    items = []
    for e in exc.errors():
        loc = list(e.get("loc", ()))
        pointer = "".join("/" + str(p).replace("~", "~0").replace("/", "~1") for p in loc)
        items.append({"pointer": pointer, "detail": str(e.get("msg", "invalid"))})
    head = items[0] if items else {"pointer": "", "detail": "invalid request"}
    body = {"type": PROBLEM_BASE + "request-validation", "title": "Invalid request", "status": 422,
            "detail": f"{head['detail']} at {head['pointer'] or '/'}", "instance": request.url.path, "errors": items}
    return problem_response(body)


def _malformed_body(request: Request, error: dict[str, Any]) -> dict[str, Any]:
    """The `invalid-json` problem for a request body that does not parse (FastAPI gives the offset)."""
    ctx = error.get("ctx") or {}
    where = f" ({ctx['error']})" if ctx.get("error") else ""
    detail = f"the request body is not valid JSON{where}"
    return {"type": PROBLEM_BASE + "invalid-json", "title": "The request body is not valid JSON", "status": 422,
            "detail": detail, "instance": request.url.path, "errors": [{"pointer": "/body", "detail": detail}]}


async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
    log.exception("unhandled error on %s %s", request.method, request.url.path)
    body = {"type": PROBLEM_BASE + "internal-error", "title": "Internal server error", "status": 500,
            "detail": f"the server failed while handling this request ({type(exc).__name__})",
            "instance": request.url.path, "errors": []}
    return problem_response(body)


def install(app: FastAPI) -> None:
    app.add_exception_handler(ProblemError, _problem_error)
    app.add_exception_handler(PackageError, _package_error)
    app.add_exception_handler(StarletteHTTPException, _http_error)
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(Exception, _unexpected)


def responses(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI `responses` entries for the error statuses a route can answer with (see `problem_openapi`)."""
    described = {400: "Bad request", 401: "Missing or wrong bearer token", 404: "Not found",
                 406: "Not acceptable", 413: "Too large", 415: "Unsupported media type",
                 422: "Invalid input", 500: "Internal error"}
    return {s: {"model": Problem, "description": described.get(s, "Error")} for s in statuses}


def problem_openapi(schema: dict[str, Any]) -> dict[str, Any]:
    """Every 4xx/5xx response in the document as `application/problem+json` of `Problem`."""
    ref = {"$ref": "#/components/schemas/Problem"}
    for path_item in schema.get("paths", {}).values():
        for op in path_item.values():
            if not isinstance(op, dict) or "responses" not in op:
                continue
            for status, resp in op["responses"].items():
                if str(status)[0] in "45":
                    resp["content"] = {PROBLEM_JSON: {"schema": ref}}
    comps = schema.get("components", {}).get("schemas", {})
    for unused in ("HTTPValidationError", "ValidationError"):
        comps.pop(unused, None)
    return schema
