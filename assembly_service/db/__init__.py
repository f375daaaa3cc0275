"""Persistence: SQLAlchemy 2 models, engine/session handling and Alembic migrations."""
from assembly_service.db.models import AssemblyMeshRow, AssemblyRow, Base, MeshRow, PlanRow
from assembly_service.db.session import Database

__all__ = ["AssemblyMeshRow", "AssemblyRow", "Base", "Database", "MeshRow", "PlanRow"]
