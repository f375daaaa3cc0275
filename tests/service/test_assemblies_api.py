"""Upload, list, read and delete assemblies; the stored rows and files stay consistent."""
from __future__ import annotations

import json

import pytest

from assembly_service.storage import sha256_hex
from tests.service.packages import stack_package, upload


def test_upload_returns_201_with_location_and_stores_meshes_once(client, app, stack):
    resp = upload(client, stack)
    assert resp.status_code == 201, resp.text
    body = resp.json()
    assert resp.headers["location"] == f"/v1/assemblies/{body['id']}"
    assert body["name"] == "stack" and body["parts"] == ["base", "plate", "cap", "peg"]
    assert body["tasks"] == ["place_plate", "place_cap", "insert_peg"]
    assert {m["part"]: m["mesh_sha256"] for m in body["meshes"]} == {
        p: sha256_hex(stack.meshes[f"meshes/{p}.stl"]) for p in ("base", "plate", "cap", "peg")}
    store = app.state.services.store
    assert store.all() == {sha256_hex(d) for d in stack.meshes.values()}
    for sha in store.all():
        assert sha256_hex(store.read(sha)) == sha
    got = client.get(resp.headers["location"])
    assert got.status_code == 200 and got.json()["package"]["tasks"][2]["parameters"]["clearance"] == pytest.approx(1e-4)


def test_identical_content_returns_the_existing_assembly(client, app, stack):
    first = upload(client, stack)
    again = upload(client, stack)
    assert again.status_code == 200 and again.json()["id"] == first.json()["id"]
    assert again.headers["location"] == first.headers["location"]
    # Zipped as a folder, with other whitespace and an unused file: still the same content.
    folder = client.post("/v1/assemblies", content=stack.zip(root="stack/", extra={"stack/README.txt": b"hi"}),
                         headers={"content-type": "application/zip"})
    assert folder.status_code == 200 and folder.json()["id"] == first.json()["id"]
    assert client.get("/v1/assemblies").json()["total"] == 1


def test_meshes_are_deduplicated_across_assemblies(client, app, stack):
    other = stack.copy()
    other.doc["name"] = "stack_two"
    a, b = upload(client, stack), upload(client, other)
    assert a.status_code == b.status_code == 201 and a.json()["id"] != b.json()["id"]
    assert len(app.state.services.store.all()) == 4


def test_multipart_file_field(client, stack):
    resp = client.post("/v1/assemblies", files={"file": ("stack.zip", stack.zip(), "application/zip")})
    assert resp.status_code == 201, resp.text
    assert resp.json()["content_sha256"] == upload(client, stack).json()["content_sha256"]


def test_multipart_json_plus_stl_files(client, stack):
    files = [("assembly", ("assembly.json", json.dumps(stack.doc).encode(), "application/json"))]
    files += [("meshes", (path.split("/")[-1], data, "model/stl")) for path, data in stack.meshes.items()]
    resp = client.post("/v1/assemblies", files=files)
    assert resp.status_code == 201, resp.text
    assert upload(client, stack).json()["id"] == resp.json()["id"]  # the same content as the zip


def test_pagination(client):
    ids = []
    for i in range(5):
        pkg = stack_package(name=f"stack_{i}")
        ids.append(upload(client, pkg).json()["id"])
    first = client.get("/v1/assemblies", params={"limit": 2}).json()
    assert first["total"] == 5 and len(first["items"]) == 2 and first["next"] == "/v1/assemblies?limit=2&offset=2"
    second = client.get(first["next"]).json()
    last = client.get(second["next"]).json()
    assert last["next"] is None and len(last["items"]) == 1
    seen = [a["id"] for page in (first, second, last) for a in page["items"]]
    assert sorted(seen) == sorted(ids) and len(set(seen)) == 5
    assert [a["name"] for page in (first, second, last) for a in page["items"]] == [f"stack_{i}" for i in range(5)]
    beyond = client.get("/v1/assemblies", params={"offset": 10}).json()
    assert beyond["items"] == [] and beyond["total"] == 5 and beyond["next"] is None


@pytest.mark.parametrize("params, pointer", [({"limit": 0}, "/query/limit"), ({"limit": 101}, "/query/limit"),
                                             ({"offset": -1}, "/query/offset"), ({"limit": "x"}, "/query/limit"),
                                             ({"offset": 69517459221245829120}, "/query/offset")])
def test_bad_pagination_is_a_problem_with_a_pointer(client, params, pointer):
    resp = client.get("/v1/assemblies", params=params)
    assert resp.status_code == 422 and resp.headers["content-type"].startswith("application/problem+json")
    assert resp.json()["errors"][0]["pointer"] == pointer


def test_delete_removes_rows_and_unshared_mesh_files(client, app, stack):
    other = stack.copy()
    other.doc["name"] = "other"
    import trimesh  # noqa: PLC0415
    from tests.service.packages import stl  # noqa: PLC0415
    cap = trimesh.creation.box((0.05, 0.05, 0.01))
    cap.vertices[:, 0] *= 0.9  # a different cap mesh, same bounds within tolerance
    other.meshes["meshes/cap.stl"] = stl(cap)
    other.part("cap")["volume"] = float(cap.volume)
    other.part("cap")["bounding_box"] = {"min": cap.bounds[0].tolist(), "max": cap.bounds[1].tolist()}
    a = upload(client, stack).json()
    b = upload(client, other).json()
    store = app.state.services.store
    assert len(store.all()) == 5
    assert client.delete(f"/v1/assemblies/{b['id']}").status_code == 204
    assert store.all() == {sha256_hex(d) for d in stack.meshes.values()}  # the shared meshes stay
    gone = client.get(f"/v1/assemblies/{b['id']}")
    assert gone.status_code == 404 and gone.headers["content-type"].startswith("application/problem+json")
    assert b["id"] in gone.json()["detail"]
    assert client.delete(f"/v1/assemblies/{b['id']}").status_code == 404
    assert client.delete(f"/v1/assemblies/{a['id']}").status_code == 204
    assert store.all() == set() and client.get("/v1/assemblies").json()["total"] == 0
    # Deleted content can be uploaded again, as a new assembly.
    again = upload(client, stack)
    assert again.status_code == 201 and again.json()["id"] != a["id"]


def test_a_failure_while_storing_leaves_no_row_and_no_file(client, app, stack, monkeypatch):
    store = app.state.services.store
    first = upload(client, stack)  # its meshes are on disk and must survive the failed upload below
    kept = store.all()
    other = stack.copy()
    other.doc["name"] = "other"
    import trimesh  # noqa: PLC0415
    from tests.service.packages import stl  # noqa: PLC0415
    peg = trimesh.creation.cylinder(radius=0.005, height=0.03, sections=48)
    other.meshes["meshes/peg.stl"] = stl(peg)
    other.part("peg")["volume"] = float(peg.volume)
    real_put, calls = store.put, []

    def failing_put(data: bytes):
        calls.append(real_put(data))
        if len(calls) == 4:  # after the new peg file was written
            raise OSError("disk full")
        return calls[-1]

    monkeypatch.setattr(store, "put", failing_put)
    from fastapi.testclient import TestClient  # noqa: PLC0415
    with TestClient(app, raise_server_exceptions=False) as quiet:
        resp = upload(quiet, other)
    assert resp.status_code == 500 and resp.headers["content-type"].startswith("application/problem+json")
    assert any(created for _, created in calls)  # the failed upload did write a new file before failing
    assert store.all() == kept
    listing = client.get("/v1/assemblies").json()
    assert [a["id"] for a in listing["items"]] == [first.json()["id"]]


def test_unknown_routes_and_methods_are_problems(client):
    for resp, status in ((client.get("/v1/nothing"), 404), (client.put("/v1/assemblies"), 405),
                         (client.patch("/v1/assemblies/x"), 405), (client.get("/v1/assemblies/unknown"), 404)):
        assert resp.status_code == status
        assert resp.headers["content-type"].startswith("application/problem+json")
        body = resp.json()
        assert body["status"] == status and body["type"].startswith("https://") and body["detail"]


def test_healthz(client, database_url):
    body = client.get("/healthz").json()
    assert body["status"] == "ok" and body["database"] == database_url.split(":")[0].split("+")[0]


def test_concurrent_uploads_of_shared_meshes(app, stack):
    """Identical and mesh-sharing packages uploaded at once: one assembly per content, no error, no stray file."""
    from concurrent.futures import ThreadPoolExecutor  # noqa: PLC0415

    from fastapi.testclient import TestClient  # noqa: PLC0415

    packages = []
    for i in range(6):
        pkg = stack.copy()
        pkg.doc["name"] = f"stack_{i % 3}"  # three contents, each uploaded twice; all share the meshes
        packages.append(pkg)
    with TestClient(app) as c:
        with ThreadPoolExecutor(max_workers=6) as pool:
            results = list(pool.map(lambda p: upload(c, p), packages))
        assert sorted(r.status_code for r in results) == [200, 200, 200, 201, 201, 201]
        by_name = {}
        for r in results:
            by_name.setdefault(r.json()["name"], set()).add(r.json()["id"])
        assert all(len(ids) == 1 for ids in by_name.values()) and len(by_name) == 3
        assert c.get("/v1/assemblies").json()["total"] == 3
    assert app.state.services.store.all() == {sha256_hex(d) for d in stack.meshes.values()}
