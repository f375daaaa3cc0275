"""The OpenAPI document: every body schema is a named component; errors are problem+json."""
from __future__ import annotations

from typing import Any, Iterator


def _walk(node: Any, path: str = "") -> Iterator[tuple[str, dict]]:
    if isinstance(node, dict):
        yield path, node
        for k, v in node.items():
            yield from _walk(v, f"{path}/{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _walk(v, f"{path}/{i}")


def test_routes_are_the_designed_ones(client):
    paths = set(client.get("/openapi.json").json()["paths"])
    assert paths == {"/healthz", "/v1/assemblies", "/v1/assemblies/{assembly_id}",
                     "/v1/assemblies/{assembly_id}/liaison-graph", "/v1/assemblies/{assembly_id}/precedence-graph",
                     "/v1/assemblies/{assembly_id}/precedence-graph/events",
                     "/v1/assemblies/{assembly_id}/plans", "/v1/plans/{plan_id}", "/v1/plans/{plan_id}/skills/{task}",
                     "/v1/plans/{plan_id}/tasks/{task}/diagram.svg", "/v1/plans/{plan_id}/executions",
                     "/v1/executions/{execution_id}", "/v1/executions/{execution_id}/events",
                     "/v1/executions/{execution_id}/traces", "/v1/executions/{execution_id}/force-plot.png",
                     *(f"/v1/executions/{{execution_id}}/{c}" for c in ("pause", "resume", "step", "abort"))}


def test_every_body_schema_is_named(client):
    schema = client.get("/openapi.json").json()
    components = schema["components"]["schemas"]
    for path, node in _walk(schema["paths"]):
        if "content" in node:
            for media, body in node["content"].items():
                s = body["schema"]
                assert "$ref" in s or s == {"type": "string"}, f"{path} {media}: inline schema {s}"
                if "$ref" in s:
                    assert s["$ref"].split("/")[-1] in components
        if node.get("type") == "object" and "properties" in node:
            raise AssertionError(f"inline object schema at {path}")
    for name, comp in components.items():
        assert comp.get("title"), f"component {name} has no title"
    ops = [op["operationId"] for item in schema["paths"].values() for op in item.values()]
    assert len(ops) == len(set(ops))


def test_every_error_response_is_problem_json(client):
    schema = client.get("/openapi.json").json()
    for route, item in schema["paths"].items():
        for method, op in item.items():
            errors = {s: r for s, r in op["responses"].items() if s[0] in "45"}
            assert errors, f"{method} {route} documents no errors"
            for status, resp in errors.items():
                assert resp["content"] == {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}
    assert "HTTPValidationError" not in schema["components"]["schemas"]


def test_created_resources_document_their_location(client):
    paths = client.get("/openapi.json").json()["paths"]
    upload = paths["/v1/assemblies"]["post"]["responses"]
    assert "Location" in upload["201"]["headers"] and "Location" in upload["200"]["headers"]
    assert "Location" in paths["/v1/assemblies/{assembly_id}/plans"]["post"]["responses"]["201"]["headers"]
    assert "Location" in paths["/v1/plans/{plan_id}/executions"]["post"]["responses"]["202"]["headers"]
