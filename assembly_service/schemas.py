"""JSON Schemas generated from this layer's formats (see `arbench schemas`)."""
from pydantic import BaseModel

from assembly_service.package.models import AssemblyPackage

SCHEMAS: dict[str, type[BaseModel]] = {
    "assembly.schema.json": AssemblyPackage,
}
