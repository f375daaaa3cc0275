"""The tables: assemblies, the content-addressed meshes they use, their plans, and the plans' executions."""
from __future__ import annotations

from datetime import datetime, timezone
from typing import Any

from sqlalchemy import JSON, BigInteger, DateTime, ForeignKey, Integer, String, TypeDecorator, UniqueConstraint
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship


def utcnow() -> datetime:
    return datetime.now(timezone.utc)


class UTCDateTime(TypeDecorator):
    """A timezone-aware UTC timestamp on every backend (SQLite stores no zone, so it is put back on read)."""

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_bind_param(self, value: datetime | None, dialect: Any) -> datetime | None:
        if value is not None and value.tzinfo is None:
            raise ValueError("naive datetime: store UTC-aware timestamps")
        return value.astimezone(timezone.utc) if value is not None else None

    def process_result_value(self, value: datetime | None, dialect: Any) -> datetime | None:
        if value is None:
            return None
        return value.replace(tzinfo=timezone.utc) if value.tzinfo is None else value.astimezone(timezone.utc)


class Base(DeclarativeBase):
    type_annotation_map = {dict[str, Any]: JSON, list[Any]: JSON}


class MeshRow(Base):
    """One stored STL file, named by the sha256 of its bytes; shared by every assembly that uses it."""

    __tablename__ = "meshes"

    sha256: Mapped[str] = mapped_column(String(64), primary_key=True)
    size_bytes: Mapped[int] = mapped_column(BigInteger)
    triangles: Mapped[int] = mapped_column(Integer)


class AssemblyRow(Base):
    __tablename__ = "assemblies"

    id: Mapped[str] = mapped_column(String(36), primary_key=True)
    content_sha256: Mapped[str] = mapped_column(String(64), unique=True, index=True)
    name: Mapped[str] = mapped_column(String(128))
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow, index=True)
    package: Mapped[dict[str, Any]] = mapped_column(JSON)
    # Computed once per assembly and reused: the graphs never change for the same content.
    liaison: Mapped[dict[str, Any] | None] = mapped_column(JSON, default=None)
    precedence: Mapped[dict[str, Any] | None] = mapped_column(JSON, default=None)
    precedence_problem: Mapped[dict[str, Any] | None] = mapped_column(JSON, default=None)

    meshes: Mapped[list["AssemblyMeshRow"]] = relationship(
        back_populates="assembly", cascade="all, delete-orphan", passive_deletes=True, lazy="selectin"
    )
    plans: Mapped[list["PlanRow"]] = relationship(
        back_populates="assembly", cascade="all, delete-orphan", passive_deletes=True
    )


class AssemblyMeshRow(Base):
    """Which mesh each part of an assembly uses."""

    __tablename__ = "assembly_meshes"
    __table_args__ = (UniqueConstraint("assembly_id", "part"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    assembly_id: Mapped[str] = mapped_column(ForeignKey("assemblies.id", ondelete="CASCADE"), index=True)
    part: Mapped[str] = mapped_column(String(128))
    mesh_sha256: Mapped[str] = mapped_column(ForeignKey("meshes.sha256", ondelete="RESTRICT"), index=True)

    assembly: Mapped[AssemblyRow] = relationship(back_populates="meshes")


class PlanRow(Base):
    __tablename__ = "plans"

    id: Mapped[str] = mapped_column(String(36), primary_key=True)
    assembly_id: Mapped[str] = mapped_column(ForeignKey("assemblies.id", ondelete="CASCADE"), index=True)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    request: Mapped[dict[str, Any]] = mapped_column(JSON)
    plan: Mapped[dict[str, Any]] = mapped_column(JSON)

    assembly: Mapped[AssemblyRow] = relationship(back_populates="plans")


class ExecutionRow(Base):
    """One execution of a plan; its records are JSON lines in the data folder (`log`, relative to it)."""

    __tablename__ = "executions"

    id: Mapped[str] = mapped_column(String(36), primary_key=True)
    plan_id: Mapped[str] = mapped_column(ForeignKey("plans.id", ondelete="CASCADE"), index=True)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow)
    status: Mapped[str] = mapped_column(String(16), index=True)
    request: Mapped[dict[str, Any]] = mapped_column(JSON)
    tasks: Mapped[list[Any]] = mapped_column(JSON)
    log: Mapped[str] = mapped_column(String(256))
