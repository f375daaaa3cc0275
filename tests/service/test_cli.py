"""`arbench serve` as a real process on 127.0.0.1, and `arbench plan` as its client."""
from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from assembly_service.cli import main
from assembly_service.app.local_server import free_port
from tests.service.packages import blocked_package, stack_package
from tests.service.serve import ARBENCH, serve_env, serve_process

TOKEN = "cli-test-token"


def _env(tmp_path: Path, **extra: str) -> dict[str, str]:
    return serve_env(tmp_path, **extra)


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """`arbench serve` with a token, as a subprocess; stopped (by its pid) after the module."""
    data = tmp_path_factory.mktemp("serve")
    with serve_process(data, ARBENCH_API_TOKEN=TOKEN) as (url, _proc):
        assert "bearer token required" in (data / "serve.log").read_text()
        yield url


def test_serve_refuses_non_loopback_without_token(tmp_path):
    proc = subprocess.run([*ARBENCH, "serve", "--host", "0.0.0.0", "--port", str(free_port())],
                          env=_env(tmp_path), capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "refusing to serve on non-loopback address '0.0.0.0'" in proc.stderr
    assert not (tmp_path / "arbench.db").exists()  # it stopped before touching anything


def test_plan_prints_sequence_and_skills(server, repo_root, tmp_path):
    package = Path(repo_root) / "cad_samples" / "compressor" / "package"
    proc = subprocess.run([*ARBENCH, "plan", str(package), "--url", server], env=_env(tmp_path, ARBENCH_API_TOKEN=TOKEN),
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "[1/3] uploading package" in proc.stderr and "[3/3] planning" in proc.stderr
    out = proc.stdout
    assert "assembly 'compressor'" in out and "2 feasible sequences" in out
    lines = [ln.strip() for ln in out.splitlines()]
    order = [ln.split()[1] for ln in lines if ln[:2] in ("1.", "2.", "3.")]
    assert order[-1] == "place_lid" and set(order) == {"insert_littlerotor", "insert_bigrotor", "place_lid"}
    assert "skill grasp_and_insert" in out and "skill grasp_and_place" in out and "insertion force" in out


def test_plan_writes_the_plan_file_and_json(server, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("ARBENCH_API_TOKEN", TOKEN)
    folder = tmp_path / "stack"
    stack_package().write(folder)
    target = tmp_path / "out" / "plan.json"
    assert main(["plan", str(folder), "--url", server, "-o", str(target), "--json"]) == 0
    written = json.loads(target.read_text())
    printed = json.loads(capsys.readouterr().out)
    assert written == printed["plan"] and written["sequence"].index("place_plate") < written["sequence"].index("place_cap")
    # A .zip is taken as it is; the same content finds the same assembly.
    archive = tmp_path / "stack.zip"
    archive.write_bytes(stack_package().zip())
    assert main(["plan", str(archive), "--url", server, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["assembly_id"] == printed["assembly_id"]


def test_plan_reports_problems(server, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("ARBENCH_API_TOKEN", TOKEN)
    pkg = stack_package()
    pkg.doc["tasks"][0]["moving_part"] = "ghost"
    pkg.write(tmp_path / "bad")
    assert main(["plan", str(tmp_path / "bad"), "--url", server]) == 1
    err = capsys.readouterr().err
    assert "HTTP 422" in err and "/tasks/0/moving_part" in err and "ghost" in err


def test_plan_without_token_is_refused(server, tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("ARBENCH_API_TOKEN", raising=False)
    stack_package().write(tmp_path / "p")
    assert main(["plan", str(tmp_path / "p"), "--url", server]) == 1
    assert "HTTP 401" in capsys.readouterr().err


def test_plan_bad_arguments(tmp_path, capsys):
    assert main(["plan", str(tmp_path), "--url", "http://127.0.0.1:9"]) == 1
    assert "no assembly.json" in capsys.readouterr().err
    stack_package().write(tmp_path / "p")
    assert main(["plan", str(tmp_path / "p"), "--url", f"http://127.0.0.1:{free_port()}", "--timeout", "5"]) == 1
    assert "cannot reach the planner" in capsys.readouterr().err


def test_plan_reports_a_precedence_cycle(server, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("ARBENCH_API_TOKEN", TOKEN)
    pkg = stack_package(name="cyclic")
    pkg.doc["precedence"] = [{"before": "insert_peg", "after": "place_plate"},
                             {"before": "place_plate", "after": "insert_peg"}]
    pkg.write(tmp_path / "cyclic")
    assert main(["plan", str(tmp_path / "cyclic"), "--url", server]) == 1
    err = capsys.readouterr().err
    assert "HTTP 422 No feasible assembly sequence" in err and "tasks: " in err and "insert_peg" in err


def test_plan_prints_the_direction_of_a_blocked_task(server, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("ARBENCH_API_TOKEN", TOKEN)
    blocked_package().write(tmp_path / "blocked")
    assert main(["plan", str(tmp_path / "blocked"), "--url", server]) == 1
    err = capsys.readouterr().err
    assert "HTTP 422 A task cannot be done" in err and "direction: (0, 0, 1) (assembly frame)" in err
    assert "-0" not in err
