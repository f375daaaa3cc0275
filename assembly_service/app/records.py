"""Storing and removing assemblies: the database rows and the mesh files, kept consistent.

A new assembly is written in one transaction; mesh files go to the store just before it commits.
If anything fails, the transaction rolls back and every mesh file this upload created that no
committed row refers to is removed again, so a failed upload leaves no row and no file.
Writes and deletes hold one in-process lock, so two requests of this process never race over the
same mesh file; across processes on one data directory, the mesh store's file lock orders writers
and sweepers (see `MeshStore`).
"""
from __future__ import annotations

import uuid

from sqlalchemy import func, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from assembly_service.app.services import Services
from assembly_service.db.models import AssemblyMeshRow, AssemblyRow, MeshRow
from assembly_service.package.loader import LoadedPackage, PackageFiles, content_digest, load_package, parse_document


def find_by_content(session: Session, content_sha256: str) -> AssemblyRow | None:
    return session.scalars(select(AssemblyRow).where(AssemblyRow.content_sha256 == content_sha256)).first()


def store_upload(services: Services, files: PackageFiles) -> tuple[AssemblyRow, bool]:
    """The assembly for this content: (row, True) when new, (existing row, False) when already stored."""
    digest = content_digest(parse_document(files.assembly_json), files.meshes)
    with services.db.session() as s:
        existing = find_by_content(s, digest)
        if existing is not None:
            return existing, False
    loaded = load_package(files, services.limits)  # raises PackageError before anything is written
    with services.write_lock:
        return _insert(services, loaded)


def _insert(services: Services, loaded: LoadedPackage) -> tuple[AssemblyRow, bool]:
    with services.db.session() as s:
        existing = find_by_content(s, loaded.content_sha256)  # stored while this upload was validated
        if existing is not None:
            return existing, False
    created_files: list[str] = []
    try:
        with services.store.writing(), services.db.transaction() as s:
            row = AssemblyRow(id=str(uuid.uuid4()), content_sha256=loaded.content_sha256, name=loaded.package.name,
                              package=loaded.package.model_dump(mode="json"))
            s.add(row)
            for mesh in {m.sha256: m for m in loaded.meshes.values()}.values():
                if s.get(MeshRow, mesh.sha256) is None:
                    s.add(MeshRow(sha256=mesh.sha256, size_bytes=len(mesh.data), triangles=mesh.triangles))
            for part, mesh in loaded.meshes.items():
                row.meshes.append(AssemblyMeshRow(part=part, mesh_sha256=mesh.sha256))
            s.flush()
            for mesh in {m.sha256: m for m in loaded.meshes.values()}.values():
                if not services.store.exists(mesh.sha256):
                    created_files.append(mesh.sha256)  # before writing: a put that fails midway is covered
                services.store.put(mesh.data)
    except BaseException as exc:
        _remove_unreferenced(services, created_files)
        if isinstance(exc, IntegrityError):  # committed meanwhile by another process: answer with that one
            with services.db.session() as s:
                existing = find_by_content(s, loaded.content_sha256)
                if existing is not None:
                    return existing, False
        raise
    for mesh in loaded.meshes.values():
        services.meshes.put(mesh.sha256, mesh.mesh)
    return row, True


def _remove_unreferenced(services: Services, shas: list[str]) -> None:
    if not shas:
        return
    with services.store.sweeping():  # no other process is between writing a file and committing its row
        with services.db.session() as s:
            kept = set(s.scalars(select(MeshRow.sha256).where(MeshRow.sha256.in_(shas))))
        for sha in set(shas) - kept:
            services.store.remove(sha)
            services.meshes.drop(sha)


def sweep_orphans(services: Services) -> tuple[list[str], int]:
    """Start-up: remove mesh files no row refers to, and temporaries, left by a process killed mid-upload.

    Returns (the digests removed, how many temporaries were removed)."""
    def referenced() -> set[str]:
        with services.db.session() as s:
            return set(s.scalars(select(MeshRow.sha256)))

    orphans, temporaries = services.store.sweep(referenced)
    for sha in orphans:
        services.meshes.drop(sha)
    return orphans, len(temporaries)


def delete_assembly(services: Services, session: Session, row: AssemblyRow) -> None:
    """Delete the assembly, its plans, and the meshes no other assembly uses (rows, then files)."""
    with services.write_lock:
        _delete(services, session, row)


def _delete(services: Services, session: Session, row: AssemblyRow) -> None:
    shas = {m.mesh_sha256 for m in row.meshes}
    session.delete(row)
    session.flush()
    still_used = set(session.scalars(
        select(AssemblyMeshRow.mesh_sha256).where(AssemblyMeshRow.mesh_sha256.in_(shas)).distinct()))
    orphans = shas - still_used
    for sha in orphans:
        mesh = session.get(MeshRow, sha)
        if mesh is not None:
            session.delete(mesh)
    session.commit()
    # Files go only after the commit: a crash in between leaves an unused file (swept at start-up),
    # never a dangling row; and only those that no upload committed meanwhile refers to.
    _remove_unreferenced(services, sorted(orphans))


def page(session: Session, limit: int, offset: int) -> tuple[list[AssemblyRow], int]:
    total = session.scalar(select(func.count()).select_from(AssemblyRow)) or 0
    rows = session.scalars(select(AssemblyRow).order_by(AssemblyRow.created_at, AssemblyRow.id)
                           .limit(limit).offset(offset)).all()
    return list(rows), int(total)
