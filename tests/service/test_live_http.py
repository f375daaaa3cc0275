"""Real HTTP through uvicorn on 127.0.0.1, and a schemathesis run against the live OpenAPI schema."""
from __future__ import annotations

import httpx
import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from assembly_service.settings import Settings
from assembly_service.app.local_server import local_server as live_server
from tests.service.packages import stack_package


@pytest.fixture(scope="module")
def live_url(tmp_path_factory):
    data = tmp_path_factory.mktemp("live")
    with live_server(Settings(data_dir=data)) as url:
        yield url


def _known_ids(url: str) -> dict[str, str]:
    """An assembly and a plan to find, so the id-taking routes see real rows as well as unknown ids."""
    resp = httpx.post(f"{url}/v1/assemblies", content=stack_package(name="for_schemathesis").zip(),
                      headers={"content-type": "application/zip"}, timeout=30)
    resp.raise_for_status()
    assembly = resp.json()["id"]
    plan = httpx.post(f"{url}/v1/assemblies/{assembly}/plans", timeout=30)
    plan.raise_for_status()
    return {"assembly_id": assembly, "plan_id": plan.json()["id"], "task": "place_cap"}


def test_upload_and_read_over_real_http(live_url):
    pkg = stack_package(name="over_http")
    with httpx.Client(base_url=live_url, timeout=30) as http:
        resp = http.post("/v1/assemblies", content=pkg.zip(), headers={"content-type": "application/zip"})
        assert resp.status_code == 201 and resp.headers["location"].startswith("/v1/assemblies/")
        got = http.get(resp.headers["location"]).json()
        assert got["name"] == "over_http"
        graph = http.get(got["links"]["precedence_graph"], params={"format": "dot"})
        assert graph.headers["content-type"].startswith("text/vnd.graphviz")
        assert '"place_plate" -> "place_cap"' in graph.text
        bad = http.post("/v1/assemblies", content=b"not a zip", headers={"content-type": "application/zip"})
        assert bad.status_code == 422 and bad.headers["content-type"].startswith("application/problem+json")
        assert http.delete(resp.headers["location"]).status_code == 204


CHECKS = [schemathesis.checks.not_a_server_error, schemathesis.checks.status_code_conformance,
          schemathesis.checks.content_type_conformance, schemathesis.checks.response_schema_conformance,
          schemathesis.checks.response_headers_conformance]
EXAMPLES_PER_OPERATION = 10


def test_api_conforms_to_its_live_schema(live_url):
    """Schemathesis against /openapi.json as served: no 5xx, every response matches the schema."""
    # The lazy pytest integration of schemathesis breaks on pytest 9, so each operation gets its own
    # bounded hypothesis run here.
    schema = schemathesis.openapi.from_url(f"{live_url}/openapi.json")
    operations = [result.ok() for result in schema.get_all_operations()]
    assert {f"{op.method.upper()} {op.path}" for op in operations} >= {
        "POST /v1/assemblies", "GET /v1/assemblies", "GET /v1/assemblies/{assembly_id}",
        "DELETE /v1/assemblies/{assembly_id}", "GET /v1/assemblies/{assembly_id}/precedence-graph", "GET /healthz"}
    known = _known_ids(live_url)
    calls: list[str] = []
    # DELETE last, so it cannot remove the known assembly before the other routes read it.
    for op in sorted(operations, key=lambda o: o.method.lower() == "delete"):
        @given(case=op.as_strategy(), use_known=st.booleans())
        @settings(max_examples=EXAMPLES_PER_OPERATION, deadline=None, derandomize=True,
                  suppress_health_check=list(HealthCheck), database=None)
        def exercise(case, use_known: bool) -> None:
            if use_known and case.path_parameters:
                case.path_parameters.update({k: v for k, v in known.items() if k in case.path_parameters})
            response = case.call_and_validate(checks=CHECKS, timeout=30)
            calls.append(f"{op.method.upper()} {op.path} -> {response.status_code}")

        exercise()
    assert "GET /v1/plans/{plan_id}/skills/{task} -> 200" in calls and "GET /v1/plans/{plan_id} -> 200" in calls
    statuses = {c.rsplit(" ", 1)[-1] for c in calls}
    assert "200" in statuses and "404" in statuses and "422" in statuses, sorted(set(calls))
    assert len(calls) >= len(operations)
