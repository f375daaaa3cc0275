"""Start-up sweeps mesh files and temporaries a killed upload left; it is safe while another process uploads."""
from __future__ import annotations

import subprocess
import sys
import textwrap

from assembly_service.app import create_app
from assembly_service.settings import Settings
from assembly_service.storage import MeshStore
from tests.service.packages import upload


def _app(settings: Settings):
    return create_app(settings)


def test_start_up_sweeps_orphans_and_temporaries(tmp_path, client, app, settings, stack):
    kept = upload(client, stack).json()
    store: MeshStore = app.state.services.store
    referenced = store.all()
    # What a kill between the mesh write and the commit leaves: a mesh file no row names, and a temporary.
    orphan, _ = store.put(b"solid orphan\nendsolid orphan\n")
    temporary = store.path(orphan).parent / ".tmp-killed.stl"
    temporary.write_bytes(b"half a mesh")
    app.state.services.close()
    again = _app(settings)
    try:
        assert again.state.services.store.all() == referenced and orphan not in referenced
        assert not temporary.exists()
        from fastapi.testclient import TestClient  # noqa: PLC0415

        with TestClient(again, base_url="http://127.0.0.1") as c:
            assert c.get(kept["links"]["precedence_graph"]).status_code == 200  # the kept meshes still serve
    finally:
        again.state.services.close()


WRITER = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from sqlalchemy import create_engine
    from sqlalchemy.orm import Session
    from assembly_service.db.models import MeshRow
    from assembly_service.storage import MeshStore

    store, url = MeshStore(Path(sys.argv[1])), sys.argv[2]
    engine = create_engine(url)
    with store.writing():
        sha, _ = store.put(b"solid mid_upload\\nendsolid mid_upload\\n")
        print(sha, flush=True)
        time.sleep(1.5)  # between the mesh write and the commit, as an upload is
        with Session(engine) as s:
            s.add(MeshRow(sha256=sha, size_bytes=1, triangles=0))
            s.commit()
    engine.dispose()
""")


def test_the_sweep_waits_for_an_upload_in_another_process(tmp_path, settings, database_url):
    first = _app(settings)  # migrates the database
    first.state.services.close()
    writer = subprocess.Popen([sys.executable, "-c", WRITER, str(settings.mesh_dir), settings.resolved_database_url],
                              stdout=subprocess.PIPE, text=True)
    try:
        sha = writer.stdout.readline().strip()
        assert len(sha) == 64 and MeshStore(settings.mesh_dir).exists(sha)
        second = _app(settings)  # sweeps at start-up, while the writer has not committed yet
        second.state.services.close()
        assert writer.wait(timeout=30) == 0
    finally:
        if writer.poll() is None:
            writer.kill()
            writer.wait()
    assert MeshStore(settings.mesh_dir).exists(sha), "the sweep removed a mesh an upload was about to commit"
