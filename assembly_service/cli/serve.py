"""`arbench serve [--host 127.0.0.1] [--port 8000]`: the planner API, run by uvicorn.

Auth: a configured token (ARBENCH_API_TOKEN or --token) is always required; with none, only a
loopback bind is allowed, and then auth is off. A non-loopback bind without a token is refused.
"""
from __future__ import annotations

import argparse
import sys


def _run(args: argparse.Namespace) -> int:
    from pydantic import ValidationError  # noqa: PLC0415

    from assembly_service.settings import InsecureBindError, Settings  # noqa: PLC0415

    try:
        settings = Settings.from_env(host=args.host, port=args.port, data_dir=args.data_dir,
                                     database_url=args.database_url, api_token=args.token,
                                     viewer_port=args.viewer_port, viewer_enabled=False if args.no_viewer else None)
        settings.check_bind()
    except InsecureBindError as exc:
        print(f"arbench serve: {exc}", file=sys.stderr)
        return 2
    except ValidationError as exc:
        print(f"arbench serve: bad setting: {exc}", file=sys.stderr)
        return 2

    import uvicorn  # noqa: PLC0415

    from assembly_service.app import create_app  # noqa: PLC0415

    app = create_app(settings)
    auth = "bearer token required" if settings.auth_required else "no auth (loopback, no token)"
    print(f"arbench serve: http://{settings.host}:{settings.port} ({auth}); database "
          f"{app.state.services.db.backend}, data in {settings.data_dir}", file=sys.stderr, flush=True)
    hub = None
    if settings.viewer_enabled:
        from assembly_service.app.viewer import install_viewer  # noqa: PLC0415

        hub = install_viewer(app, settings)
        print(f"arbench serve: viewer {hub.url} (an execution opens at /viewer/executions/<id>)", file=sys.stderr,
              flush=True)
    try:
        uvicorn.run(app, host=settings.host, port=settings.port, log_level=args.log_level)
    finally:
        if hub is not None:
            hub.close()
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("serve", help="serve the planner API and the browser viewer",
                       description="Serve the planner HTTP API (uvicorn) and, beside it, the browser viewer (viser). "
                                   "Settings come from ARBENCH_* environment variables; "
                                   "flags override them.")
    p.add_argument("--host", default=None, help="bind address (default 127.0.0.1, or ARBENCH_HOST)")
    p.add_argument("--port", type=int, default=None, help="port (default 8000, or ARBENCH_PORT)")
    p.add_argument("--data-dir", default=None, help="meshes and the SQLite file (ARBENCH_DATA_DIR)")
    p.add_argument("--database-url", default=None, help="SQLAlchemy URL, e.g. postgresql+psycopg://... "
                                                        "(ARBENCH_DATABASE_URL)")
    p.add_argument("--token", default=None, help="API token to require (prefer ARBENCH_API_TOKEN: flags show in ps)")
    p.add_argument("--viewer-port", type=int, default=None, help="the browser viewer's port (default 8080, or "
                                                                  "ARBENCH_VIEWER_PORT; 0: a free one)")
    p.add_argument("--no-viewer", action="store_true", help="serve the API only")
    p.add_argument("--log-level", default="info", choices=["critical", "error", "warning", "info", "debug"])
    p.set_defaults(handler=_run)
