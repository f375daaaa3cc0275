"""The assembly package format (assembly.json + meshes/*.stl)."""
from assembly_service.package.models import ASSEMBLY_FRAME, SCHEMA_VERSION, AssemblyPackage

__all__ = ["ASSEMBLY_FRAME", "SCHEMA_VERSION", "AssemblyPackage"]
