"""docker-compose.yml cannot run here (no Docker engine), so it is checked by parsing it."""
from __future__ import annotations

import re

import yaml


def load(repo_root):
    return yaml.safe_load((repo_root / "docker-compose.yml").read_text())


def test_compose_runs_the_service_against_postgres(repo_root):
    services = load(repo_root)["services"]
    assert {"db", "service"} <= set(services)
    svc, db = services["service"], services["db"]
    assert svc["command"][:2] == ["arbench", "serve"]
    url = svc["environment"]["ARBENCH_DATABASE_URL"]
    assert url.startswith("postgresql+psycopg://") and "@db:5432/" in url
    assert svc["depends_on"]["db"]["condition"] == "service_healthy"
    assert "healthcheck" in db and "/healthz" in " ".join(svc["healthcheck"]["test"])


def test_compose_service_binds_beyond_loopback_only_with_a_token(repo_root):
    svc = load(repo_root)["services"]["service"]
    assert "0.0.0.0" in svc["command"]
    assert re.fullmatch(r"\$\{ARBENCH_API_TOKEN:\?.+\}", svc["environment"]["ARBENCH_API_TOKEN"])
    assert all(p.startswith("127.0.0.1:") for p in svc["ports"])


def test_dockerfile_installs_the_project_and_every_layer(repo_root):
    text = (repo_root / "Dockerfile").read_text()
    for layer in ("arbench_workbench", "assembly_service", "fuzzy", "skills"):
        assert f"COPY {layer} " in text
    assert "pip install" in text and '"arbench", "serve"' in text


def test_dockerfile_builds_the_c_extension_with_a_compiler(repo_root):
    text = (repo_root / "Dockerfile").read_text()
    assert re.search(r"COPY .*\bsetup\.py\b", text), "setup.py (the contact kernel's build) is not copied"
    build = text.split("\nFROM ")[1]  # the first stage (a comment heads the file)
    assert "gcc" in build and "pip wheel" in build
