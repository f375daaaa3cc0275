"""The planner served by uvicorn on 127.0.0.1 in a background thread (the demo and the HTTP tests)."""
from __future__ import annotations

import socket
import threading
import time
from contextlib import contextmanager
from typing import Iterator

import httpx
import uvicorn
from fastapi import FastAPI

from assembly_service.app import create_app
from assembly_service.settings import Settings


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_healthy(url: str, timeout: float = 20.0, alive: threading.Thread | None = None) -> None:
    """Poll /healthz until it answers 200 (bounded in time; gives up early if the server thread died)."""
    deadline = time.monotonic() + timeout
    last: Exception | None = None
    while time.monotonic() < deadline:
        if alive is not None and not alive.is_alive():
            raise RuntimeError(f"the planner at {url} stopped while starting")
        try:
            if httpx.get(f"{url}/healthz", timeout=2.0).status_code == 200:
                return
        except httpx.HTTPError as exc:
            last = exc
        time.sleep(0.1)
    raise TimeoutError(f"{url} did not become healthy within {timeout} s: {last}")


@contextmanager
def local_server(settings: Settings, timeout: float = 20.0) -> Iterator[str]:
    """Serve `settings`' app on a free 127.0.0.1 port; yields the base URL and shuts down on exit."""
    with local_service(settings, timeout) as (url, _app):
        yield url


@contextmanager
def local_service(settings: Settings, timeout: float = 20.0, viewer: bool = False) -> Iterator[tuple[str, FastAPI]]:
    """`local_server`, yielding (base URL, app); with `viewer`, the browser viewer is served beside it
    (app.state.viewer, on settings.viewer_port: 0 for a free one)."""
    port = free_port()
    settings = settings.model_copy(update={"host": "127.0.0.1", "port": port})
    app = create_app(settings)
    hub = None
    if viewer:
        from assembly_service.app.viewer import install_viewer  # noqa: PLC0415

        hub = install_viewer(app, settings)
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, name="arbench-planner", daemon=True)
    thread.start()
    url = f"http://127.0.0.1:{port}"
    try:
        wait_healthy(url, timeout, alive=thread)
        yield url, app
    finally:
        server.should_exit = True
        thread.join(timeout=10)
        if hub is not None:
            hub.close()
        app.state.services.close()
