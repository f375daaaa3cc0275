"""`arbench serve` as a real process on 127.0.0.1: a crash in it cannot take the test run down."""
from __future__ import annotations

import os
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from assembly_service.app.local_server import free_port, wait_healthy

# The `arbench` console script's entry point, run by this interpreter (works without the script on PATH).
ARBENCH = [sys.executable, "-c", "import sys; from assembly_service.cli import main; sys.exit(main())"]


def serve_env(data_dir: Path, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("ARBENCH_")}
    return {**env, "ARBENCH_DATA_DIR": str(data_dir), "ARBENCH_VIEWER_PORT": "0", **extra}  # the viewer on a free port


@contextmanager
def serve_process(data_dir: Path, **env: str) -> Iterator[tuple[str, subprocess.Popen]]:
    """Yields (base URL, process); the process is stopped by its pid afterwards."""
    data_dir.mkdir(parents=True, exist_ok=True)
    port = free_port()
    log = open(data_dir / "serve.log", "w")  # a file, not a pipe: a full pipe would stall the server
    proc = subprocess.Popen([*ARBENCH, "serve", "--port", str(port), "--log-level", "warning"],
                            env=serve_env(data_dir, **env), stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    try:
        wait_healthy(url, timeout=60)
        yield url, proc
    finally:
        stop(proc)
        log.close()


def stop(proc: subprocess.Popen, grace_s: float = 20.0) -> None:
    """SIGTERM (uvicorn's graceful shutdown), then SIGKILL if it has not exited after `grace_s`."""
    proc.terminate()
    try:
        proc.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=5)


def rss_bytes(pid: int) -> int:
    """Resident set size of a process (Linux /proc)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    raise RuntimeError(f"no VmRSS for pid {pid}")
