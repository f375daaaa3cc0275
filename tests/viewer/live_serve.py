"""`arbench serve` as a user starts it: a subprocess on 127.0.0.1, on free ports, until the test ends."""
from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from assembly_service.app.local_server import free_port, wait_healthy
from tests.service.serve import stop

START_TIMEOUT_S = 120.0


@contextmanager
def arbench_serve(data_dir: Path, **env: str) -> Iterator[str]:
    """Yields the API's base URL; the server's stderr is in data_dir/serve.log."""
    port = free_port()
    environ = {**os.environ, "ARBENCH_VIEWER_PORT": "0", **env}
    data_dir.mkdir(parents=True, exist_ok=True)
    log = (data_dir / "serve.log").open("w")
    proc = subprocess.Popen([sys.executable, "-c", "from assembly_service.cli import main; raise SystemExit(main())",
                             "serve", "--host", "127.0.0.1", "--port", str(port), "--data-dir", str(data_dir),
                             "--log-level", "warning"], env=environ, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while proc.poll() is None and time.monotonic() < deadline:
            try:
                wait_healthy(url, timeout=2.0)
                break
            except TimeoutError:
                continue
        if proc.poll() is not None:
            raise RuntimeError(f"arbench serve exited {proc.returncode}: {(data_dir / 'serve.log').read_text()[-3000:]}")
        yield url
    finally:
        stop(proc)
        log.close()


def viewer_url_in_log(data_dir: Path) -> str | None:
    m = re.search(r"viewer (http://\S+)", (data_dir / "serve.log").read_text())
    return m.group(1) if m else None
