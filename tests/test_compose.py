"""docker-compose.yml cannot run here (no Docker engine), so it and the Dockerfile are checked by parsing them."""
from __future__ import annotations

import re
import shlex

import pytest
import yaml


def load(repo_root):
    return yaml.safe_load((repo_root / "docker-compose.yml").read_text())


def dockerfile_copies(text: str) -> list[str]:
    """The build-context sources of every COPY (not --from=stage copies), JSON or shell form."""
    sources = []
    for line in text.splitlines():
        if not line.startswith("COPY ") or "--from=" in line:
            continue
        args = line[len("COPY "):].strip()
        words = yaml.safe_load(args) if args.startswith("[") else shlex.split(args)
        words = [w for w in words if not w.startswith("--")]
        sources += words[:-1]
    return sources


def test_compose_has_the_api_and_postgres_with_a_volume_and_healthchecks(repo_root):
    doc = load(repo_root)
    services = doc["services"]
    assert set(services) == {"db", "api"}  # executions run in the API process: no worker
    api, db = services["api"], services["db"]
    assert api["build"] == "." and api["command"][:2] == ["arbench", "serve"]
    assert db["image"].startswith("postgres:")
    assert any(v.split(":")[1] == "/var/lib/postgresql/data" for v in db["volumes"])
    assert {v.split(":")[0] for v in db["volumes"] + api["volumes"]} <= set(doc["volumes"])
    assert "pg_isready" in " ".join(db["healthcheck"]["test"])
    assert "/healthz" in " ".join(api["healthcheck"]["test"])
    assert api["depends_on"]["db"]["condition"] == "service_healthy"


def test_compose_configures_the_api_by_environment_against_the_db_service(repo_root):
    api = load(repo_root)["services"]["api"]
    env = api["environment"]
    url = env["ARBENCH_DATABASE_URL"]
    assert url.startswith("postgresql+psycopg://") and "@db:5432/" in url
    db_env = load(repo_root)["services"]["db"]["environment"]
    assert db_env["POSTGRES_DB"] == url.rsplit("/", 1)[1] and f"//{db_env['POSTGRES_USER']}:" in url
    # every ${VAR} has a default or a required-message: nothing silently empty
    for value in list(env.values()) + list(db_env.values()):
        for ref in re.findall(r"\$\{([^}]*)\}", str(value)):
            assert ":-" in ref or ":?" in ref, ref
    # the data folder the service writes is the mounted volume
    assert any(v.endswith(":" + env["ARBENCH_DATA_DIR"]) for v in api["volumes"])


def test_compose_api_binds_beyond_loopback_only_with_a_token_and_publishes_on_loopback(repo_root):
    api = load(repo_root)["services"]["api"]
    assert api["command"][api["command"].index("--host") + 1] == "0.0.0.0"
    assert re.fullmatch(r"\$\{ARBENCH_API_TOKEN:\?.+\}", api["environment"]["ARBENCH_API_TOKEN"])
    published = {p.split(":")[2]: p for p in api["ports"]}
    api_port = api["command"][api["command"].index("--port") + 1]
    viewer_port = api["environment"]["ARBENCH_VIEWER_PORT"]
    assert set(published) == {api_port, viewer_port}
    assert all(p.startswith("127.0.0.1:") for p in api["ports"])  # the viewer has no token of its own
    assert api["environment"]["ARBENCH_VIEWER_URL"].endswith(":" + published[viewer_port].split(":")[1] + "}")


def test_every_setting_compose_passes_is_one_the_service_reads(repo_root):
    from assembly_service.settings import ENV_PREFIX, Settings

    known = {ENV_PREFIX + name.upper() for name in Settings.model_fields}
    env = load(repo_root)["services"]["api"]["environment"]
    assert set(env) <= known, sorted(set(env) - known)


def test_every_file_the_dockerfile_copies_exists(repo_root):
    text = (repo_root / "Dockerfile").read_text()
    sources = dockerfile_copies(text)
    assert {"pyproject.toml", "setup.py", "skills", "assembly_service", "fuzzy", "arbench_workbench"} <= set(sources)
    missing = [s for s in sources if not (repo_root / s).exists()]
    assert not missing, f"the Dockerfile copies files that are not in the repository: {missing}"
    assert "pip install" in text and '"arbench", "serve"' in text
    assert re.search(r"EXPOSE .*\b8000\b.*\b8080\b", text)


@pytest.mark.parametrize("line,expected", [("COPY a b ./", ["a", "b"]), ('COPY ["x y", "z", "/d/"]', ["x y", "z"]),
                                           ("COPY --from=build /wheels /wheels", []),
                                           ("COPY --chown=1000 src ./src", ["src"])])
def test_the_copy_parser_reads_both_forms(line, expected):
    assert dockerfile_copies(line) == expected


def test_dockerfile_builds_the_c_extension_with_a_compiler(repo_root):
    text = (repo_root / "Dockerfile").read_text()
    assert re.search(r"COPY .*\bsetup\.py\b", text), "setup.py (the contact kernel's build) is not copied"
    build = text.split("\nFROM ")[1]  # the first stage (a comment heads the file)
    assert "gcc" in build and "pip wheel" in build
