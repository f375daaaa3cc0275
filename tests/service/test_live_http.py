"""Real HTTP through uvicorn on 127.0.0.1, and a schemathesis run against the live OpenAPI schema."""
from __future__ import annotations

import subprocess
import sys

import httpx
import pytest

from assembly_service.app.local_server import local_server as live_server
from assembly_service.settings import Settings
from tests.service.packages import stack_package
from tests.service.serve import serve_process


@pytest.fixture(scope="module")
def live_url(tmp_path_factory):
    data = tmp_path_factory.mktemp("live")
    with live_server(Settings(data_dir=data)) as url:
        yield url


def test_upload_and_read_over_real_http(live_url):
    pkg = stack_package(name="over_http")
    with httpx.Client(base_url=live_url, timeout=30) as http:
        resp = http.post("/v1/assemblies", content=pkg.zip(), headers={"content-type": "application/zip"})
        assert resp.status_code == 201 and resp.headers["location"].startswith("/v1/assemblies/")
        got = http.get(resp.headers["location"]).json()
        assert got["name"] == "over_http"
        graph = http.get(got["links"]["precedence_graph"], params={"format": "dot"})
        assert graph.headers["content-type"].startswith("text/vnd.graphviz")
        assert '"place_plate" -> "place_cap"' in graph.text
        bad = http.post("/v1/assemblies", content=b"not a zip", headers={"content-type": "application/zip"})
        assert bad.status_code == 422 and bad.headers["content-type"].startswith("application/problem+json")
        assert http.delete(resp.headers["location"]).status_code == 204


SEEDS = (1, 2, 3)
EXAMPLES_PER_OPERATION = 200
TOKEN = "schemathesis-token"
# The upload body is a zip and the plan body a cell: a schema-valid one can still be refused for what it
# holds (not a package, an unreachable cell), which is why 413/415/422 count as answers to valid data there.
# Executions are started for unknown plans only: a real one runs a whole simulation per case; and one plan
# request in ten is for the real assembly (each of those runs the planner with a generated cell).
CONFIG = """
[dictionaries.assembly]
values = ["{assembly}"]
[dictionaries.victim]
values = ["{victim}"]
[dictionaries.plan]
values = ["{plan}"]
[dictionaries.unknown]
values = ["00000000-0000-0000-0000-000000000000"]
[dictionaries.task]
values = ["place_cap", "insert_peg"]

[parameters]
"path.assembly_id" = {{ dictionary = "assembly", probability = 0.5 }}
"path.plan_id" = {{ dictionary = "plan", probability = 0.5 }}
"path.task" = {{ dictionary = "task", probability = 0.5 }}

[[operations]]
include-name = "DELETE /v1/assemblies/{{assembly_id}}"
parameters = {{ "path.assembly_id" = {{ dictionary = "victim", probability = 0.5 }} }}

[[operations]]
include-name = "POST /v1/plans/{{plan_id}}/executions"
parameters = {{ "path.plan_id" = {{ dictionary = "unknown", probability = 1.0 }} }}

[[operations]]
include-name = "POST /v1/assemblies"
checks.positive_data_acceptance.expected-statuses = [200, 201, 401, 413, 415, 422]

[[operations]]
include-name = "POST /v1/assemblies/{{assembly_id}}/plans"
parameters = {{ "path.assembly_id" = {{ dictionary = "assembly", probability = 0.1 }} }}
checks.positive_data_acceptance.expected-statuses = [201, 401, 404, 422]
"""


def _known_ids(http: httpx.Client) -> dict[str, str]:
    """Rows for the id-taking routes to find (half of their cases use them), and one for DELETE to remove."""
    ids = {}
    for key in ("assembly", "victim"):
        resp = http.post("/v1/assemblies", content=stack_package(name=f"schemathesis_{key}").zip(),
                         headers={"content-type": "application/zip"})
        resp.raise_for_status()
        ids[key] = resp.json()["id"]
    plan = http.post(f"/v1/assemblies/{ids['assembly']}/plans")
    plan.raise_for_status()
    return {**ids, "plan": plan.json()["id"]}


@pytest.mark.timeout(1500)  # about 3 min on two idle cores; a loaded machine needs more than the default 600 s
def test_schemathesis_with_every_check_finds_nothing(tmp_path):
    """The schemathesis CLI, every check, 200 examples per operation, three seeds, against `arbench serve`
    on 127.0.0.1 with a fresh SQLite file and a token."""
    with serve_process(tmp_path / "data", ARBENCH_API_TOKEN=TOKEN) as (url, proc):
        with httpx.Client(base_url=url, timeout=60, headers={"authorization": f"Bearer {TOKEN}"}) as http:
            ids = _known_ids(http)
        config = tmp_path / "schemathesis.toml"
        config.write_text(CONFIG.format(**ids))
        # the response-time check is bounded by the request timeout, not by schemathesis' 10 s default, which a
        # loaded machine misses: tests check behaviour, not timings
        runs = {seed: subprocess.Popen(  # the seeds run side by side: the server is what they share
            [sys.executable, "-m", "schemathesis.cli", "--config-file", str(config), "run", f"{url}/openapi.json",
             "--checks", "all", "--max-examples", str(EXAMPLES_PER_OPERATION), "--seed", str(seed),
             "-H", f"Authorization: Bearer {TOKEN}", "--generation-database", "none", "--no-color",
             "--request-timeout", "60", "--max-response-time", "60"],
            stdout=open(tmp_path / f"seed-{seed}.log", "w"), stderr=subprocess.STDOUT, cwd=tmp_path)
            for seed in SEEDS}
        try:
            codes = {seed: run.wait(timeout=1400) for seed, run in runs.items()}
        finally:
            for run in runs.values():
                if run.poll() is None:
                    run.kill()
                    run.wait()
        for seed, code in codes.items():
            out = (tmp_path / f"seed-{seed}.log").read_text()
            assert code == 0, f"seed {seed}:\n{out[-8000:]}"
            assert f"Seed: {seed}" in out and "Test cases:" in out, out[-3000:]
        assert proc.poll() is None
