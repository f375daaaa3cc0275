"""Service test fixtures: the app on a real SQLite file and on a real PostgreSQL database."""
from __future__ import annotations

import uuid
from typing import Iterator

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url

from assembly_service.app import create_app
from assembly_service.settings import Settings
from tests.service.packages import Package, stack_package

TABLES = ("executions", "plans", "assembly_meshes", "assemblies", "meshes")


@pytest.fixture(scope="session")
def postgres_database(postgres_url) -> Iterator[str]:
    """A uniquely named database on the test PostgreSQL server, dropped after the session."""
    server = postgres_url
    name = f"arbench_test_{uuid.uuid4().hex[:12]}"
    admin = create_engine(server, isolation_level="AUTOCOMMIT")
    with admin.connect() as conn:
        conn.execute(text(f'CREATE DATABASE "{name}"'))
    url = make_url(server).set(database=name).render_as_string(hide_password=False)
    try:
        yield url
    finally:
        with admin.connect() as conn:
            conn.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
        admin.dispose()


@pytest.fixture(params=["sqlite", pytest.param("postgresql", marks=pytest.mark.postgres)])
def database_url(request, tmp_path) -> Iterator[str]:
    """A database for one test: a fresh SQLite file, or the session's PostgreSQL database emptied after."""
    if request.param == "sqlite":
        yield f"sqlite:///{tmp_path / 'arbench.db'}"
        return
    url = request.getfixturevalue("postgres_database")
    yield url
    engine = create_engine(url)
    with engine.begin() as conn:
        present = set(conn.execute(text("SELECT tablename FROM pg_tables WHERE schemaname = 'public'")).scalars())
        wanted = [t for t in TABLES if t in present]
        if wanted:
            conn.execute(text(f"TRUNCATE {', '.join(wanted)} CASCADE"))
    engine.dispose()


@pytest.fixture
def settings(tmp_path, database_url) -> Settings:
    return Settings(data_dir=tmp_path / "data", database_url=database_url)


@pytest.fixture
def app(settings):
    app = create_app(settings)
    yield app
    app.state.services.close()


@pytest.fixture
def client(app) -> Iterator[TestClient]:
    with TestClient(app, base_url="http://127.0.0.1") as c:
        yield c



@pytest.fixture
def stack() -> Package:
    return stack_package()
