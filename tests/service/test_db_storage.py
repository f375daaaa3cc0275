"""The database layer (SQLite WAL + foreign keys, PostgreSQL, Alembic) and the mesh store."""
from __future__ import annotations

import pytest
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import inspect, text
from sqlalchemy.exc import IntegrityError

from assembly_service.db import AssemblyMeshRow, AssemblyRow, Base, Database, MeshRow
from assembly_service.settings import Settings
from assembly_service.storage import MeshStore, sha256_hex


@pytest.fixture
def db(database_url):
    database = Database(database_url)
    database.migrate()
    yield database
    database.dispose()


def test_migrations_create_exactly_the_models(db):
    db.migrate()  # a second run is a no-op
    with db.engine.connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn), Base.metadata)
        assert diff == []
        assert conn.execute(text("SELECT version_num FROM alembic_version")).scalar() == "0002"  # 0002: executions
    assert set(inspect(db.engine).get_table_names()) >= {"assemblies", "meshes", "assembly_meshes", "plans"}


def test_foreign_keys_are_enforced(db):
    with pytest.raises(IntegrityError):
        with db.transaction() as s:
            s.add(AssemblyRow(id="a", content_sha256="0" * 64, name="x", package={}))
            s.flush()
            s.add(AssemblyMeshRow(assembly_id="a", part="p", mesh_sha256="f" * 64))  # no such mesh
    with db.session() as s:
        assert s.get(AssemblyRow, "a") is None  # the whole transaction rolled back


def test_content_identity_is_unique(db):
    with db.transaction() as s:
        s.add(AssemblyRow(id="a", content_sha256="1" * 64, name="x", package={}))
    with pytest.raises(IntegrityError):
        with db.transaction() as s:
            s.add(AssemblyRow(id="b", content_sha256="1" * 64, name="y", package={}))


def test_deleting_an_assembly_cascades_in_the_database(db):
    with db.transaction() as s:
        s.add(MeshRow(sha256="2" * 64, size_bytes=1, triangles=1))
        s.add(AssemblyRow(id="a", content_sha256="3" * 64, name="x", package={}))
        s.flush()
        s.add(AssemblyMeshRow(assembly_id="a", part="p", mesh_sha256="2" * 64))
    with db.engine.begin() as conn:  # below the ORM: the database's own ON DELETE CASCADE
        conn.execute(text("DELETE FROM assemblies WHERE id = 'a'"))
        assert conn.execute(text("SELECT count(*) FROM assembly_meshes")).scalar() == 0


def test_sqlite_default_is_a_wal_file_in_the_data_dir(tmp_path):
    settings = Settings(data_dir=tmp_path / "data")
    db = Database(settings.resolved_database_url)
    db.migrate()
    with db.engine.connect() as conn:
        assert conn.execute(text("PRAGMA journal_mode")).scalar() == "wal"
        assert conn.execute(text("PRAGMA foreign_keys")).scalar() == 1
    db.dispose()
    assert (tmp_path / "data" / "arbench.db").is_file()


def test_mesh_store_is_content_addressed_and_atomic(tmp_path):
    store = MeshStore(tmp_path / "m")
    sha, created = store.put(b"solid a\nendsolid a\n")
    assert sha == sha256_hex(b"solid a\nendsolid a\n") and created
    assert store.put(b"solid a\nendsolid a\n") == (sha, False)
    assert store.path(sha) == tmp_path / "m" / sha[:2] / f"{sha}.stl" and store.read(sha).startswith(b"solid a")
    assert store.all() == {sha}
    assert not list((tmp_path / "m").rglob(".tmp-*"))
    store.remove(sha)
    assert store.all() == set() and not (tmp_path / "m" / sha[:2]).exists()
    with pytest.raises(ValueError):
        store.path("../../etc/passwd")
