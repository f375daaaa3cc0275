"""Every way an upload is refused: a problem+json naming the fault, and nothing kept."""
from __future__ import annotations

import io
import stat
import zipfile

import pytest
import trimesh

from tests.service.packages import Package, open_stl, stack_package, stl, upload

PROBLEM = "application/problem+json"


def _assert_nothing_kept(client, app) -> None:
    assert client.get("/v1/assemblies").json()["total"] == 0
    assert app.state.services.store.all() == set()
    assert not list(app.state.services.store.root.rglob(".tmp-*"))


def _problem(resp, status: int, slug: str) -> dict:
    assert resp.status_code == status, resp.text
    assert resp.headers["content-type"].startswith(PROBLEM)
    body = resp.json()
    assert body["type"].endswith("/" + slug) and body["status"] == status and body["title"] and body["detail"]
    return body


def _post_zip(client, data: bytes):
    return client.post("/v1/assemblies", content=data, headers={"content-type": "application/zip"})


def _zip_with(entries: dict[str, bytes] | list[zipfile.ZipInfo], pkg: Package | None = None) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        if pkg is not None:
            zf.writestr("assembly.json", __import__("json").dumps(pkg.doc))
            for path, data in pkg.meshes.items():
                zf.writestr(path, data)
        for item in entries:
            if isinstance(item, tuple):
                zf.writestr(*item)
            else:
                zf.writestr(item, entries[item] if isinstance(entries, dict) else b"")
    return buf.getvalue()


# ------------------------------------------------------------------ the container


def test_not_a_zip(client, app):
    _problem(_post_zip(client, b"PK\x03\x04 definitely not a zip"), 422, "invalid-zip")
    _assert_nothing_kept(client, app)


def test_wrong_media_type(client, app, stack):
    body = _problem(client.post("/v1/assemblies", content=stack.zip(), headers={"content-type": "text/plain"}),
                    415, "unsupported-media-type")
    assert "text/plain" in body["detail"]
    _assert_nothing_kept(client, app)


def test_missing_assembly_json(client, app, stack):
    data = _zip_with({k: v for k, v in stack.meshes.items()})
    body = _problem(_post_zip(client, data), 422, "invalid-zip")
    assert "assembly.json" in body["detail"]


@pytest.mark.parametrize("name, why", [
    ("../evil.stl", "traversal"), ("meshes/../../evil.stl", "traversal"),
    ("/etc/evil.stl", "absolute"), ("C:/evil.stl", "absolute"), ("meshes\\evil.stl", "backslash"),
])
def test_unsafe_entry_names(client, app, stack, name, why):
    data = _zip_with([(name, b"x")], pkg=stack)
    body = _problem(_post_zip(client, data), 422, "unsafe-zip-entry")
    assert body["errors"][0]["entry"] == name
    assert why in body["detail"].lower() or (why == "backslash" and "backslash" in body["detail"])
    _assert_nothing_kept(client, app)


def test_symlink_entry(client, app, stack):
    link = zipfile.ZipInfo("meshes/link.stl")
    link.external_attr = (stat.S_IFLNK | 0o777) << 16
    data = _zip_with([(link, "/etc/passwd")], pkg=stack)
    body = _problem(_post_zip(client, data), 422, "unsafe-zip-entry")
    assert "symbolic link" in body["detail"]
    _assert_nothing_kept(client, app)


def test_zip_bomb_by_ratio(client, app, stack):
    data = _zip_with([("meshes/zeros.stl", b"\0" * (8 * 1024 * 1024))], pkg=stack)
    assert len(data) < 100_000
    body = _problem(_post_zip(client, data), 413, "zip-bomb")
    assert body["errors"][0]["entry"] == "meshes/zeros.stl"
    _assert_nothing_kept(client, app)


@pytest.fixture
def tight(tmp_path, database_url):
    """An app with small limits."""
    from assembly_service.app import create_app  # noqa: PLC0415
    from assembly_service.settings import Settings  # noqa: PLC0415
    from fastapi.testclient import TestClient  # noqa: PLC0415

    settings = Settings(data_dir=tmp_path / "tight", database_url=database_url, max_upload_bytes=20_000,
                        max_files=6, max_triangles_per_mesh=100, max_unpacked_bytes=2_000_000)
    app = create_app(settings)
    with TestClient(app) as c:
        yield c, app
    app.state.services.close()


def test_upload_size_limit(tight):
    client, app = tight
    import os  # noqa: PLC0415
    data = _zip_with([("notes/noise.bin", os.urandom(30_000))], pkg=stack_package())
    body = _problem(_post_zip(client, data), 413, "upload-too-large")
    assert "20000" in body["detail"]
    _assert_nothing_kept(client, app)


def test_too_many_entries(tight):
    client, app = tight
    pkg = stack_package()
    data = _zip_with([(f"notes/{i}.txt", b"n") for i in range(3)], pkg=pkg)
    body = _problem(_post_zip(client, data), 413, "too-many-files")
    assert "at most 6" in body["detail"]


def test_too_many_multipart_files(tight):
    client, app = tight
    files = [("assembly", ("assembly.json", b"{}", "application/json"))]
    files += [("meshes", (f"m{i}.stl", b"x", "model/stl")) for i in range(8)]
    body = _problem(client.post("/v1/assemblies", files=files), 413, "too-many-files")
    assert "6" in body["detail"]
    _assert_nothing_kept(client, app)


def test_malformed_multipart(client, app):
    resp = client.post("/v1/assemblies", content=b"--xyz\r\nnonsense",
                       headers={"content-type": "multipart/form-data; boundary=xyz"})
    assert 400 <= resp.status_code < 500 and resp.headers["content-type"].startswith(PROBLEM)
    _assert_nothing_kept(client, app)


def test_unpacked_total_limit(tight):
    client, app = tight
    import os  # noqa: PLC0415
    data = _zip_with([("notes/noise.bin", os.urandom(2_100_000 // 2)), ("notes/noise2.bin", os.urandom(1_050_000))],
                     pkg=stack_package())
    resp = _post_zip(client, data)
    assert resp.status_code == 413 and resp.headers["content-type"].startswith(PROBLEM)


def test_triangle_limit(tight):
    client, app = tight
    body = _problem(upload(client, stack_package()), 413, "invalid-mesh")  # the peg has 128 triangles
    assert body["errors"][0]["part"] == "peg" and body["errors"][0]["pointer"] == "/parts/3/mesh"
    _assert_nothing_kept(client, app)


def test_multipart_without_file(client, app):
    body = _problem(client.post("/v1/assemblies", files={"other": ("x.bin", b"1")}), 422, "missing-field")
    assert "file" in body["detail"]


# ------------------------------------------------------------------ assembly.json


def test_invalid_json(client, app, stack):
    data = _zip_with({"assembly.json": b"{\"name\": \"x\",}"} | stack.meshes)
    body = _problem(_post_zip(client, data), 422, "invalid-json")
    assert "line 1" in body["detail"]


@pytest.mark.parametrize("mutate, pointer", [
    (lambda d: d["parts"][1]["placement"].__setitem__("wxyz", [1, 1, 0, 0]), "/parts/1/placement/wxyz"),
    (lambda d: d["parts"][0].pop("volume"), "/parts/0/volume"),
    (lambda d: d["tasks"][2]["parameters"].__setitem__("clearance", 0.5), "/tasks/2/parameters"),
    (lambda d: d["tasks"][0].__setitem__("assembly_direction", [0, 0, -2]), "/tasks/0"),
    (lambda d: d.__setitem__("schema_version", "9.9"), "/schema_version"),
    (lambda d: d["frames"][0].__setitem__("colour", "red"), "/frames/0/colour"),
])
def test_schema_errors_carry_json_pointers(client, app, stack, mutate, pointer):
    mutate(stack.doc)
    body = _problem(upload(client, stack), 422, "schema-validation")
    assert pointer in [e["pointer"] for e in body["errors"]], body
    assert pointer in body["detail"]
    _assert_nothing_kept(client, app)


@pytest.mark.parametrize("mutate, pointer, named", [
    (lambda d: d["tasks"][0].__setitem__("moving_part", "ghost"), "/tasks/0/moving_part", "ghost"),
    (lambda d: d["tasks"][1].__setitem__("fixed_frame", "nowhere"), "/tasks/1/fixed_frame", "nowhere"),
    (lambda d: d["tasks"][1].__setitem__("grasp_frame", "plate_grasp"), "/tasks/1/grasp_frame", "plate_grasp"),
    (lambda d: (d["frames"][0].__setitem__("part", "ghost"), d["frames"][0]["pose"].__setitem__("relative_to", "ghost")),
     "/frames/0/part", "ghost"),
    (lambda d: d["precedence"].append({"before": "place_plate", "after": "nope"}), "/precedence/0/after", "nope"),
    (lambda d: d["parts"][2].__setitem__("name", "plate"), "/parts/2/name", "plate"),
])
def test_reference_errors_name_the_element(client, app, stack, mutate, pointer, named):
    mutate(stack.doc)
    body = _problem(upload(client, stack), 422, "invalid-reference")
    hits = [e for e in body["errors"] if e["pointer"] == pointer]
    assert hits and named in hits[0]["detail"], body
    _assert_nothing_kept(client, app)


# ------------------------------------------------------------------ meshes


def _mesh_problem(client, pkg) -> dict:
    return _problem(upload(client, pkg), 422, "invalid-mesh")


def test_mesh_missing_from_zip(client, app, stack):
    del stack.meshes["meshes/cap.stl"]
    body = _mesh_problem(client, stack)
    assert body["errors"][0] == {"pointer": "/parts/2/mesh", "part": "cap",
                                 "detail": "part 'cap': mesh file 'meshes/cap.stl' is not in the package"}
    _assert_nothing_kept(client, app)


@pytest.mark.parametrize("garbage", [b"", b"not an stl at all", b"\x00" * 200, b"solid x\nendsolid x\n"])
def test_mesh_that_does_not_load(client, app, stack, garbage):
    stack.meshes["meshes/plate.stl"] = garbage
    body = _mesh_problem(client, stack)
    assert body["errors"][0]["part"] == "plate" and body["errors"][0]["pointer"] == "/parts/1/mesh"
    _assert_nothing_kept(client, app)


def test_truncated_binary_stl(client, app, stack):
    stack.meshes["meshes/plate.stl"] = stack.meshes["meshes/plate.stl"][:-7]
    body = _mesh_problem(client, stack)
    assert "truncated" in body["errors"][0]["detail"]


def test_open_mesh_refused_where_a_task_needs_volume(client, app, stack):
    stack.meshes["meshes/peg.stl"] = open_stl(stack.meshes["meshes/peg.stl"])
    body = _mesh_problem(client, stack)
    assert body["errors"][0]["part"] == "peg" and "watertight" in body["errors"][0]["detail"]
    _assert_nothing_kept(client, app)


def test_open_mesh_accepted_where_no_task_needs_volume(client, app, stack):
    stack.meshes["meshes/cap.stl"] = open_stl(stack.meshes["meshes/cap.stl"])
    assert upload(client, stack).status_code == 201


def test_mesh_in_millimetres(client, app, stack):
    mm = trimesh.creation.box((100.0, 100.0, 10.0))  # the plate, exported in mm
    stack.meshes["meshes/plate.stl"] = stl(mm)
    body = _mesh_problem(client, stack)
    assert body["errors"][0]["part"] == "plate" and "in mm" in body["errors"][0]["detail"]


def test_mesh_that_does_not_match_its_bounding_box(client, app, stack):
    stack.meshes["meshes/cap.stl"] = stl(trimesh.creation.box((0.05, 0.05, 0.02)))
    body = _mesh_problem(client, stack)
    assert body["errors"][0]["pointer"] == "/parts/2/bounding_box"


def test_mesh_volume_must_match_the_declared_one(client, app, stack):
    stack.part("peg")["volume"] *= 3
    body = _mesh_problem(client, stack)
    assert body["errors"][0]["pointer"] == "/parts/3/volume" and "m^3" in body["errors"][0]["detail"]


def test_mesh_sha256_must_match(client, app, stack):
    stack.part("base")["mesh_sha256"] = "a" * 64
    body = _mesh_problem(client, stack)
    assert body["errors"][0]["pointer"] == "/parts/0/mesh_sha256"


def test_all_mesh_problems_are_reported_together(client, app, stack):
    del stack.meshes["meshes/cap.stl"]
    stack.meshes["meshes/plate.stl"] = b"junk"
    body = _mesh_problem(client, stack)
    assert {e["part"] for e in body["errors"]} == {"cap", "plate"}
