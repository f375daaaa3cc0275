"""The server stays up and responsive under bad input: NaN that crashed FCL, zip bombs, orphans."""
from __future__ import annotations

import json
import struct
import subprocess
import sys
import time
import zipfile

import httpx
import pytest

from assembly_service.db.models import AssemblyRow
from assembly_service.package import loader
from assembly_service.package.errors import PackageError
from assembly_service.package.loader import UploadLimits, central_directory, read_zip
from tests.service.packages import stack_package
from tests.service.serve import rss_bytes, serve_process

ZIP = {"content-type": "application/zip"}


def many_entries_zip(n: int) -> bytes:
    """A zip of `n` empty entries, written directly (zipfile takes minutes for a million).

    Only the central directory is there: opening a zip reads nothing else, and the entries' local
    headers would just add bytes."""
    central = bytearray()
    for i in range(n):
        name = f"{i:07d}".encode()
        central += struct.pack("<4s6H3L5H2L", b"PK\x01\x02", 20, 20, 0, 0, 0, 0, 0, 0, 0, len(name), 0, 0, 0, 0,
                               0, 0) + name
    count = min(n, 0xFFFF)  # a count past 16 bits needs zip64; 0xFFFF says "see the zip64 record"
    eocd64 = struct.pack("<4sQ2H2L4Q", b"PK\x06\x06", 44, 45, 45, 0, 0, n, n, len(central), 0)
    locator = struct.pack("<4sLQL", b"PK\x06\x07", 0, len(central), 1)
    eocd = struct.pack("<4s4H2LH", b"PK\x05\x06", 0, 0, count, count, min(len(central), 0xFFFFFFFF), 0, 0)
    tail = (eocd64 + locator if n >= 0xFFFF else b"") + eocd
    return bytes(central + tail)


def test_the_entry_count_comes_from_the_end_record_before_the_directory_is_parsed(monkeypatch):
    bomb = many_entries_zip(100_000)
    import io  # noqa: PLC0415

    assert central_directory(io.BytesIO(bomb)).entries == 100_000
    assert len(zipfile.ZipFile(io.BytesIO(many_entries_zip(600))).infolist()) == 600  # the builder is a real zip

    def refuse(*_a, **_k):
        raise AssertionError("zipfile parsed the central directory")

    monkeypatch.setattr(loader.zipfile, "ZipFile", refuse)
    with pytest.raises(PackageError) as err:
        read_zip(bomb, UploadLimits())
    assert err.value.status == 413 and err.value.slug == "too-many-files"
    assert "100000 entries" in err.value.detail and "end-of-central-directory" in err.value.detail


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    with serve_process(tmp_path_factory.mktemp("availability")) as running:
        yield running


def _nan_direction_zip() -> bytes:
    pkg = stack_package(name="nan_direction")
    text = json.dumps(pkg.doc).replace('"assembly_direction": [0.0, 0.0, -1.0], "parameters": {"type": "insert"',
                                       '"assembly_direction": [NaN, 0.0, 0.0], "parameters": {"type": "insert"')
    assert "NaN" in text
    import io  # noqa: PLC0415

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("assembly.json", text)
        for path, data in pkg.meshes.items():
            zf.writestr(path, data)
    return buf.getvalue()


def test_nan_direction_is_a_422_and_the_server_survives(server, tmp_path):
    url, proc = server
    with httpx.Client(base_url=url, timeout=60) as http:
        resp = http.post("/v1/assemblies", content=_nan_direction_zip(), headers=ZIP)
        assert resp.status_code == 422, resp.text
        assert resp.json()["errors"][0]["pointer"] == "/tasks/2/assembly_direction/0"
        assert http.get("/v1/assemblies").json()["total"] == 0
        # A row stored before the fix (NaN was accepted then): its graph used to segfault FCL.
        stored = http.post("/v1/assemblies", content=stack_package(name="pre_fix").zip(), headers=ZIP).json()
        from sqlalchemy import create_engine  # noqa: PLC0415
        from sqlalchemy.orm import Session  # noqa: PLC0415

        engine = create_engine(f"sqlite:///{server_data(proc)}/arbench.db")
        with Session(engine) as s:
            row = s.get(AssemblyRow, stored["id"])
            package = json.loads(json.dumps(row.package))
            package["tasks"][2]["assembly_direction"] = [float("nan"), 0.0, 0.0]
            row.package = package
            s.commit()
        engine.dispose()
        for _ in range(2):  # the refusal is answered again, not recomputed into a crash
            graph = http.get(stored["links"]["precedence_graph"])
            assert graph.status_code == 422 and graph.headers["content-type"].startswith("application/problem+json")
            assert "/tasks/2/assembly_direction/0" in graph.text
        assert http.get("/healthz").status_code == 200
    assert proc.poll() is None, "the server process died"


def server_data(proc) -> str:
    return dict(line.split("=", 1) for line in open(f"/proc/{proc.pid}/environ").read().split("\0") if "=" in line)[
        "ARBENCH_DATA_DIR"]


SEND = """
import sys, time, httpx
body = open(sys.argv[2], "rb").read()
start = time.monotonic()
resp = httpx.post(sys.argv[1] + "/v1/assemblies", content=body, headers={"content-type": "application/zip"}, timeout=120)
print(start, time.monotonic(), resp.status_code, resp.json()["type"], flush=True)
"""


def test_healthz_answers_while_a_bomb_is_refused(server, tmp_path):
    """A zip of a million entries (54 MB) used to hold the event loop for 15 s or more before its 413."""
    url, proc = server
    bomb = tmp_path / "bomb.zip"
    bomb.write_bytes(many_entries_zip(1_000_000))
    rss_before = rss_bytes(proc.pid)
    latencies: list[tuple[float, float]] = []
    # The bomb goes from another process, so the client's own work does not slow the /healthz calls here.
    sender = subprocess.Popen([sys.executable, "-c", SEND, url, str(bomb)], stdout=subprocess.PIPE, text=True)
    try:
        with httpx.Client(base_url=url, timeout=30) as http:
            while sender.poll() is None:
                start = time.monotonic()
                assert http.get("/healthz").status_code == 200
                latencies.append((start, time.monotonic() - start))
                time.sleep(0.005)
        out = sender.stdout.read().split()
    finally:
        if sender.poll() is None:
            sender.kill()
        sender.wait()
    sent, answered, status, kind = float(out[0]), float(out[1]), int(out[2]), out[3]
    assert status == 413 and kind.endswith("/too-many-files")
    during = [lat for start, lat in latencies if sent <= start <= answered]
    assert during, "no /healthz request overlapped the bomb"
    assert max(during) < 0.2, f"/healthz took {max(during) * 1000:.0f} ms while the bomb was refused"
    grown = rss_bytes(proc.pid) - rss_before
    assert grown < 32 * 1024 * 1024, f"the server's RSS grew by {grown / 1e6:.0f} MB for a {bomb.stat().st_size / 1e6:.0f} MB bomb"
