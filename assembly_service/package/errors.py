"""Why an uploaded package was refused. Each error becomes one RFC 9457 problem response."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

PROBLEM_BASE = "https://arbench.dev/problems/"


@dataclass(frozen=True)
class ErrorItem:
    """One thing wrong, at a JSON pointer into assembly.json (or naming the zip entry / part at fault)."""

    pointer: str
    detail: str
    part: str | None = None
    entry: str | None = None

    def as_dict(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if v is not None}


@dataclass
class PackageError(Exception):
    """A refused upload: `slug` names the problem type, `status` the HTTP status."""

    slug: str
    title: str
    detail: str
    status: int = 422
    errors: list[ErrorItem] = field(default_factory=list)

    def __post_init__(self) -> None:
        super().__init__(self.detail)

    @property
    def type(self) -> str:
        return PROBLEM_BASE + self.slug


def too_large(detail: str) -> PackageError:
    return PackageError("upload-too-large", "Upload too large", detail, status=413)


def unsupported_media_type(detail: str) -> PackageError:
    return PackageError("unsupported-media-type", "Unsupported media type", detail, status=415)


def bad_zip(detail: str, entry: str | None = None) -> PackageError:
    items = [ErrorItem(pointer="", detail=detail, entry=entry)] if entry else []
    return PackageError("invalid-zip", "Invalid zip archive", detail, errors=items)


def unsafe_entry(entry: str, why: str) -> PackageError:
    detail = f"zip entry '{entry}': {why}"
    return PackageError("unsafe-zip-entry", "Unsafe zip entry", detail, errors=[ErrorItem("", detail, entry=entry)])


def zip_bomb(entry: str, detail: str) -> PackageError:
    return PackageError("zip-bomb", "Zip entry expands too much", detail, status=413,
                        errors=[ErrorItem("", detail, entry=entry)])


def duplicate_file(entry: str, detail: str) -> PackageError:
    return PackageError("duplicate-file", "A file is uploaded twice", detail, errors=[ErrorItem("", detail, entry=entry)])


def too_many_files(detail: str) -> PackageError:
    return PackageError("too-many-files", "Too many files", detail, status=413)


def invalid_json(detail: str) -> PackageError:
    return PackageError("invalid-json", "assembly.json is not valid JSON", detail, errors=[ErrorItem("", detail)])


def schema_errors(items: list[ErrorItem]) -> PackageError:
    return _many("schema-validation", "assembly.json does not match the schema", items)


def reference_errors(items: list[ErrorItem]) -> PackageError:
    return _many("invalid-reference", "assembly.json refers to something that does not exist", items)


def mesh_errors(items: list[ErrorItem], status: int = 422) -> PackageError:
    return _many("invalid-mesh", "A mesh is missing or unusable", items, status=status)


def _many(slug: str, title: str, items: list[ErrorItem], status: int = 422) -> PackageError:
    head = items[0]
    where = f" at {head.pointer}" if head.pointer else ""
    more = f" (and {len(items) - 1} more)" if len(items) > 1 else ""
    return PackageError(slug, title, f"{head.detail}{where}{more}", status=status, errors=items)
