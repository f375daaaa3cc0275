"""Bearer auth: off on loopback without a token, required whenever a token is set; no open non-loopback bind."""
from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from assembly_service.app import create_app
from assembly_service.settings import InsecureBindError, Settings, is_loopback
from tests.service.packages import upload


@pytest.fixture
def token_client(tmp_path, database_url):
    app = create_app(Settings(data_dir=tmp_path / "d", database_url=database_url, api_token="s3cret-token"))
    with TestClient(app) as c:
        yield c
    app.state.services.close()


def test_loopback_without_token_needs_no_auth(client, stack):
    assert client.get("/v1/assemblies").status_code == 200
    assert upload(client, stack).status_code == 201


@pytest.mark.parametrize("headers", [{}, {"authorization": "Bearer wrong"}, {"authorization": "Basic czNjcmV0"},
                                     {"authorization": "Bearer s3cret-token-but-longer"}])
def test_token_is_required_when_configured(token_client, stack, headers):
    for resp in (token_client.get("/v1/assemblies", headers=headers),
                 token_client.post("/v1/assemblies", content=stack.zip(),
                                   headers={"content-type": "application/zip", **headers}),
                 token_client.get("/v1/assemblies/x/precedence-graph", headers=headers)):
        assert resp.status_code == 401, resp.text
        assert resp.headers["content-type"].startswith("application/problem+json")
        assert resp.headers["www-authenticate"].startswith("Bearer")
        assert resp.json()["type"].endswith("/unauthorized")
    assert token_client.get("/v1/assemblies", headers={"authorization": "Bearer s3cret-token"}).json()["total"] == 0


def test_right_token_works_for_every_route(token_client, stack):
    auth = {"authorization": "Bearer s3cret-token"}
    resp = token_client.post("/v1/assemblies", content=stack.zip(), headers={"content-type": "application/zip", **auth})
    assert resp.status_code == 201
    assert token_client.get(resp.headers["location"], headers=auth).status_code == 200
    assert token_client.get(resp.headers["location"]).status_code == 401
    assert token_client.delete(resp.headers["location"], headers=auth).status_code == 204


def test_health_and_openapi_stay_open(token_client):
    assert token_client.get("/healthz").status_code == 200
    schema = token_client.get("/openapi.json").json()
    assert schema["components"]["securitySchemes"]["HTTPBearer"]["scheme"] == "bearer"
    assert all(op.get("security") for path, item in schema["paths"].items() if path.startswith("/v1")
               for op in item.values())


def test_a_server_without_a_token_asks_for_none_in_its_schema(client):
    schema = client.get("/openapi.json").json()
    assert "securitySchemes" not in schema.get("components", {})
    assert not any("security" in op or "401" in op["responses"] for item in schema["paths"].values()
                   for op in item.values())


@pytest.mark.parametrize("host", ["0.0.0.0", "192.168.1.20", "::", "example.org"])
def test_non_loopback_without_token_is_refused(tmp_path, host):
    settings = Settings(data_dir=tmp_path, host=host)
    assert settings.auth_required
    with pytest.raises(InsecureBindError, match="ARBENCH_API_TOKEN"):
        settings.check_bind()
    with pytest.raises(InsecureBindError):
        create_app(settings)


def test_non_loopback_with_token_requires_it(tmp_path, database_url):
    app = create_app(Settings(data_dir=tmp_path, database_url=database_url, host="0.0.0.0", api_token="t"))
    with TestClient(app) as c:
        assert c.get("/v1/assemblies").status_code == 401
        assert c.get("/v1/assemblies", headers={"authorization": "Bearer t"}).status_code == 200
    app.state.services.close()


@pytest.mark.parametrize("host, loop", [("127.0.0.1", True), ("127.0.0.2", True), ("::1", True), ("[::1]", True),
                                        ("localhost", True), ("0.0.0.0", False), ("10.0.0.1", False),
                                        ("myhost", False)])
def test_loopback_detection(host, loop):
    assert is_loopback(host) is loop


def test_settings_from_env(tmp_path):
    env = {"ARBENCH_DATA_DIR": str(tmp_path), "ARBENCH_API_TOKEN": "abc", "ARBENCH_MAX_UPLOAD_BYTES": "1234",
           "ARBENCH_DATABASE_URL": "postgresql+psycopg://u:p@127.0.0.1/db", "ARBENCH_PORT": "9000"}
    s = Settings.from_env(env, port=9100)
    assert (s.data_dir, s.api_token, s.max_upload_bytes, s.port) == (tmp_path, "abc", 1234, 9100)
    assert s.resolved_database_url == "postgresql+psycopg://u:p@127.0.0.1/db"
    default = Settings.from_env({"ARBENCH_DATA_DIR": str(tmp_path)})
    assert default.resolved_database_url == f"sqlite:///{tmp_path}/arbench.db" and not default.auth_required
    with pytest.raises(ValueError, match="max_upload_bytes"):
        Settings.from_env({"ARBENCH_MAX_UPLOAD_BYTES": "lots"})
