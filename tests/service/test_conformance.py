"""HTTP conformance: 405 with Allow, malformed bodies as documented problems, lying zip headers, duplicates."""
from __future__ import annotations

import io
import json
import math
import re
import struct
import zipfile

from tests.service.packages import blocked_package, stack_package, upload

PROBLEM = "application/problem+json"
NEGATIVE_ZERO = re.compile(r"(?<![\w.-])-0(?![.\deE])")  # "-0" alone, as in "(-0, -0, 1)"; not "-0.5", not in ids


def _routes(client) -> dict[str, set[str]]:
    paths = client.get("/openapi.json").json()["paths"]
    return {path: {m.upper() for m in item} for path, item in paths.items()}


def test_405_lists_every_method_of_the_path(client, stack):
    assembly = upload(client, stack).json()
    concrete = {"{assembly_id}": assembly["id"], "{plan_id}": "p", "{task}": "t"}
    for path, methods in _routes(client).items():
        url = re.sub(r"\{[a-z_]+\}", lambda m: concrete.get(m.group(0), "unknown"), path)
        wrong = next(m for m in ("PUT", "PATCH", "POST", "DELETE") if m not in methods)
        resp = client.request(wrong, url)
        assert resp.status_code == 405, (wrong, url, resp.text)
        assert resp.headers["content-type"].startswith(PROBLEM)
        assert set(resp.headers["allow"].split(", ")) == methods, (url, resp.headers["allow"])
        for method in methods:  # every method Allow names is answered (not 405)
            assert client.request(method, url).status_code != 405, (method, url)


def test_malformed_json_on_plans_is_the_documented_422(client, stack):
    assembly = upload(client, stack).json()
    resp = client.post(assembly["links"]["plans"], content=b'{"cell": ', headers={"content-type": "application/json"})
    assert resp.status_code == 422 and resp.headers["content-type"].startswith(PROBLEM)
    body = resp.json()
    assert body["type"].endswith("/invalid-json") and body["errors"][0]["pointer"] == "/body"
    documented = client.get("/openapi.json").json()["paths"]["/v1/assemblies/{assembly_id}/plans"]["post"]["responses"]
    assert "422" in documented


def _understate(data: bytes, entry: str) -> bytes:
    """The zip with `entry`'s uncompressed size in its central directory (and local header) halved."""
    data = bytearray(data)
    for sig, size_at, name_len_at, name_at in ((b"PK\x01\x02", 24, 28, 46), (b"PK\x03\x04", 22, 26, 30)):
        i = data.find(sig)
        while i >= 0:
            (n,) = struct.unpack_from("<H", data, i + name_len_at)
            if bytes(data[i + name_at:i + name_at + n]) == entry.encode():
                (size,) = struct.unpack_from("<L", data, i + size_at)
                struct.pack_into("<L", data, i + size_at, size // 2)
            i = data.find(sig, i + 1)
    return bytes(data)


def test_understated_entry_size_is_the_documented_413(client, app, stack):
    resp = client.post("/v1/assemblies", content=_understate(stack.zip(), "meshes/base.stl"),
                       headers={"content-type": "application/zip"})
    assert resp.status_code == 413, resp.text
    body = resp.json()
    assert body["type"].endswith("/zip-bomb") and body["errors"][0]["entry"] == "meshes/base.stl"
    assert "more than" in body["detail"]
    assert client.get("/v1/assemblies").json()["total"] == 0


def test_corrupt_entry_is_a_422_not_a_bomb(client, stack):
    data = bytearray(stack.zip())
    i = data.find(b"PK\x01\x02")
    struct.pack_into("<L", data, i + 16, 0x12345678)  # the first entry's CRC-32
    resp = client.post("/v1/assemblies", content=bytes(data), headers={"content-type": "application/zip"})
    assert resp.status_code == 422 and resp.json()["type"].endswith("/invalid-zip"), resp.text


def test_duplicate_multipart_file_names_are_refused(client, stack):
    files = [("assembly", ("assembly.json", json.dumps(stack.doc), "application/json"))]
    files += [("meshes", (p.split("/")[-1], d, "model/stl")) for p, d in stack.meshes.items()]
    files.append(("meshes", ("base.stl", stack.meshes["meshes/peg.stl"], "model/stl")))
    resp = client.post("/v1/assemblies", files=files)
    assert resp.status_code == 422, resp.text
    body = resp.json()
    assert body["type"].endswith("/duplicate-file") and body["errors"][0]["entry"] == "base.stl"
    twice = [("file", ("a.zip", stack.zip(), "application/zip")), ("file", ("b.zip", stack.zip(), "application/zip"))]
    resp = client.post("/v1/assemblies", files=twice)
    assert resp.status_code == 422 and resp.json()["type"].endswith("/duplicate-file"), resp.text
    assert client.get("/v1/assemblies").json()["total"] == 0


def test_deep_json_is_invalid_json(client):
    deep = '{"a": ' + "[" * 1000 + "]" * 1000 + "}"
    assert len(deep) < 2100
    for doc in (deep, json.dumps({**stack_package().doc, "name": "x"})[:-1] + ', "extra": ' + "[" * 999 + "]" * 999 + "}"):
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as zf:
            zf.writestr("assembly.json", doc)
        resp = client.post("/v1/assemblies", content=buf.getvalue(), headers={"content-type": "application/zip"})
        assert resp.status_code == 422, resp.text
        assert resp.json()["type"].endswith("/invalid-json") and "deep" in resp.json()["detail"]
    resp = client.post("/v1/assemblies", content=stack_package().zip(), headers={"content-type": "application/zip"})
    plan = client.post(resp.json()["links"]["plans"], content=("[" * 100_000).encode(),
                       headers={"content-type": "application/json"})
    assert plan.status_code == 422 and plan.headers["content-type"].startswith(PROBLEM), plan.text


def _negative_zeros(value, path="") -> list[str]:
    if isinstance(value, float) and value == 0.0 and math.copysign(1.0, value) < 0:
        return [path]
    if isinstance(value, dict):
        return [p for k, v in value.items() for p in _negative_zeros(v, f"{path}/{k}")]
    if isinstance(value, list):
        return [p for i, v in enumerate(value) for p in _negative_zeros(v, f"{path}/{i}")]
    return []


def test_no_negative_zero_in_directions(client):
    blocked = upload(client, blocked_package()).json()
    resp = client.get(blocked["links"]["precedence_graph"])
    assert resp.status_code == 422
    assert resp.json()["direction"] == [0.0, 0.0, 1.0]
    texts = [resp.json()["detail"], *(e["detail"] for e in resp.json()["errors"])]
    assert not _negative_zeros(resp.json()) and not any(NEGATIVE_ZERO.search(t) for t in texts), texts
    fine = upload(client, stack_package(name="fine")).json()
    for link in (fine["links"]["precedence_graph"], fine["links"]["liaison_graph"]):
        graph = client.get(link)
        assert graph.status_code == 200 and not _negative_zeros(json.loads(graph.text)), link
        dot = client.get(link, params={"format": "dot"}).text
        assert not NEGATIVE_ZERO.search(dot.replace(fine["id"], "")), dot
