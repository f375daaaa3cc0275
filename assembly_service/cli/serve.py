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
                                     database_url=args.database_url, api_token=args.token)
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
    uvicorn.run(app, host=settings.host, port=settings.port, log_level=args.log_level)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("serve", help="serve the planner API (uvicorn)",
                       description="Serve the planner HTTP API. Settings come from ARBENCH_* environment variables; "
                                   "flags override them.")
    p.add_argument("--host", default=None, help="bind address (default 127.0.0.1, or ARBENCH_HOST)")
    p.add_argument("--port", type=int, default=None, help="port (default 8000, or ARBENCH_PORT)")
    p.add_argument("--data-dir", default=None, help="meshes and the SQLite file (ARBENCH_DATA_DIR)")
    p.add_argument("--database-url", default=None, help="SQLAlchemy URL, e.g. postgresql+psycopg://... "
                                                        "(ARBENCH_DATABASE_URL)")
    p.add_argument("--token", default=None, help="API token to require (prefer ARBENCH_API_TOKEN: flags show in ps)")
    p.add_argument("--log-level", default="info", choices=["critical", "error", "warning", "info", "debug"])
    p.set_defaults(handler=_run)
