"""What the routes share: settings, the database, the mesh store and a cache of parsed meshes."""
from __future__ import annotations

import logging
import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Iterator

import trimesh
from fastapi import Request
from sqlalchemy.orm import Session

from assembly_service.db import Database
from assembly_service.package.loader import UploadLimits, parse_stl
from assembly_service.settings import Settings
from assembly_service.storage import MeshStore

log = logging.getLogger("assembly_service")


class MeshCache:
    """Parsed meshes by sha256, least recently used dropped first. Callers must not mutate them."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._items: OrderedDict[str, trimesh.Trimesh] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, sha256: str) -> trimesh.Trimesh | None:
        with self._lock:
            mesh = self._items.get(sha256)
            if mesh is not None:
                self._items.move_to_end(sha256)
            return mesh

    def put(self, sha256: str, mesh: trimesh.Trimesh) -> None:
        if self.size <= 0:
            return
        with self._lock:
            self._items[sha256] = mesh
            self._items.move_to_end(sha256)
            while len(self._items) > self.size:
                self._items.popitem(last=False)

    def drop(self, sha256: str) -> None:
        with self._lock:
            self._items.pop(sha256, None)


@dataclass
class Services:
    settings: Settings
    db: Database
    store: MeshStore
    meshes: MeshCache
    limits: UploadLimits = field(init=False)
    write_lock: threading.Lock = field(init=False, default_factory=threading.Lock)

    def __post_init__(self) -> None:
        self.limits = UploadLimits.from_settings(self.settings)

    @classmethod
    def start(cls, settings: Settings) -> "Services":
        db = Database(settings.resolved_database_url)
        db.migrate()
        services = cls(settings=settings, db=db, store=MeshStore(settings.mesh_dir),
                       meshes=MeshCache(settings.mesh_cache_size))
        from assembly_service.app.records import sweep_orphans  # noqa: PLC0415 (records builds on Services)

        orphans, temporaries = sweep_orphans(services)
        if orphans or temporaries:
            log.warning("swept %d unreferenced mesh file(s) and %d temporary file(s) left by an interrupted upload",
                        len(orphans), temporaries)
        return services

    def mesh(self, sha256: str) -> trimesh.Trimesh:
        cached = self.meshes.get(sha256)
        if cached is None:
            cached = parse_stl(self.store.read(sha256))
            self.meshes.put(sha256, cached)
        return cached

    def close(self) -> None:
        self.db.dispose()


def get_services(request: Request) -> Services:
    return request.app.state.services


def get_session(request: Request) -> Iterator[Session]:
    """One session per request; routes that write commit it once, at the end (one transaction)."""
    session = get_services(request).db.session()
    try:
        yield session
    except BaseException:
        session.rollback()
        raise
    finally:
        session.close()
