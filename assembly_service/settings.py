"""The service's one settings object, read from ARBENCH_* environment variables."""
from __future__ import annotations

import ipaddress
import os
from pathlib import Path
from typing import Mapping

from pydantic import BaseModel, ConfigDict, Field

ENV_PREFIX = "ARBENCH_"
DEFAULT_DATA_DIR = Path.home() / ".local" / "share" / "arbench"


class Settings(BaseModel):
    """Everything the service is configured with. `from_env()` reads ARBENCH_<FIELD> for each field."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    data_dir: Path = Field(default=DEFAULT_DATA_DIR, description="meshes and the default SQLite file live here")
    database_url: str | None = Field(
        default=None, description="SQLAlchemy URL; default: a SQLite file arbench.db in data_dir"
    )
    api_token: str | None = Field(default=None, description="bearer token; when set, every /v1 request needs it")
    host: str = Field(default="127.0.0.1", description="address the server binds to (decides whether auth is on)")
    port: int = Field(default=8000, ge=0, le=65535)
    max_upload_bytes: int = Field(default=200 * 1024 * 1024, gt=0, description="largest request body accepted")
    max_files: int = Field(default=512, gt=0, description="most entries in an uploaded zip / files in a multipart")
    max_unpacked_bytes: int = Field(default=1024 * 1024 * 1024, gt=0, description="total uncompressed zip size")
    max_compression_ratio: float = Field(default=200.0, gt=1, description="per-entry uncompressed/compressed limit")
    max_triangles_per_mesh: int = Field(default=2_000_000, gt=0)
    max_triangles_total: int = Field(default=10_000_000, gt=0)
    max_part_extent: float = Field(default=10.0, gt=0, description="largest plausible part size in m (catches mm)")
    mesh_cache_size: int = Field(default=256, ge=0, description="parsed meshes kept in memory for planning")
    viewer_enabled: bool = Field(default=True, description="serve the browser viewer beside the API (arbench serve)")
    viewer_port: int = Field(default=8080, ge=0, le=65535, description="the viewer's port (0: a free one)")
    viewer_url: str | None = Field(default=None, description="the viewer address handed out as viewer_url "
                                                             "(default http://<host>:<viewer port>/)")

    @classmethod
    def from_env(cls, environ: Mapping[str, str] | None = None, **overrides: object) -> "Settings":
        """Settings from ARBENCH_* variables; keyword overrides (e.g. from CLI flags) win."""
        env = os.environ if environ is None else environ
        values: dict[str, object] = {}
        for name in cls.model_fields:
            raw = env.get(ENV_PREFIX + name.upper())
            if raw not in (None, ""):
                values[name] = raw
        values.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**values)

    @property
    def resolved_database_url(self) -> str:
        return self.database_url or f"sqlite:///{(self.data_dir / 'arbench.db').as_posix()}"

    @property
    def mesh_dir(self) -> Path:
        return self.data_dir / "meshes"

    @property
    def loopback(self) -> bool:
        return is_loopback(self.host)

    @property
    def auth_required(self) -> bool:
        """A configured token is always required; with none, only a loopback bind is allowed (auth off)."""
        return self.api_token is not None or not self.loopback

    def check_bind(self) -> None:
        """Refuse a non-loopback bind without a token."""
        if not self.loopback and not self.api_token:
            raise InsecureBindError(
                f"refusing to serve on non-loopback address '{self.host}' without an API token: "
                f"set ARBENCH_API_TOKEN (or bind to 127.0.0.1)"
            )


class InsecureBindError(RuntimeError):
    """The service would be reachable from other hosts with no authentication."""


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False  # a hostname other than localhost could resolve anywhere
