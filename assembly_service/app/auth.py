"""Bearer-token authentication for /v1: off on a loopback bind with no token, required otherwise."""
from __future__ import annotations

import secrets

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from assembly_service.app.problems import ProblemError

bearer = HTTPBearer(auto_error=False, description="the service's API token (ARBENCH_API_TOKEN)")


def require_token(request: Request, credentials: HTTPAuthorizationCredentials | None = Depends(bearer)) -> None:
    settings = request.app.state.services.settings
    if not settings.auth_required:
        return
    challenge = {"WWW-Authenticate": 'Bearer realm="arbench"'}
    if credentials is None:
        raise ProblemError(401, "unauthorized", "Unauthorized",
                           "this service needs an API token: send 'Authorization: Bearer <token>'", headers=challenge)
    expected = settings.api_token or ""
    if not expected or not secrets.compare_digest(credentials.credentials.encode(), expected.encode()):
        raise ProblemError(401, "unauthorized", "Unauthorized", "the bearer token is not valid", headers=challenge)
