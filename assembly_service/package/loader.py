"""Parse and check an uploaded assembly package, before anything of it is stored.

The pipeline is: the request body (a zip, or multipart) -> `PackageFiles` (assembly.json and STL
bytes, with the zip traps refused) -> `AssemblyPackage` (schema and references, with JSON pointers)
-> meshes (load with trimesh, triangle limits, watertight where a task needs a volume, plausibly
in meters). Every refusal is a `PackageError` that names the entry, field or part at fault.
"""
from __future__ import annotations

import copy
import hashlib
import io
import json
import posixpath
import stat
import struct
import zipfile
import zlib
from dataclasses import dataclass, field
from typing import Any, BinaryIO, Iterable, Mapping

import numpy as np
import trimesh
from pydantic import ValidationError
from trimesh.exchange.stl import load_stl

from assembly_service.package import errors as E
from assembly_service.package.errors import ErrorItem, PackageError
from assembly_service.package.models import ASSEMBLY_FRAME, AssemblyPackage, hole_side_problems
from assembly_service.package.scale import (
    declared_size_problems,
    estimate_chord_error,
    oversize_hint,
    unit_hint,
    winding_problem,
)

ASSEMBLY_JSON = "assembly.json"
# Parts of these task types need a closed volume: the peg/hole and thread checks measure inside them.
VOLUME_TASK_TYPES = ("insert", "screw")
VOLUME_TOLERANCE = 0.15  # relative; tessellation shrinks curved solids a little
BBOX_TOLERANCE = 0.02  # relative to the part's largest extent
DEFAULT_CHORD_ERROR = 1e-5  # m, for a package of flat faces only, which says nothing about its tessellation


@dataclass(frozen=True)
class UploadLimits:
    max_upload_bytes: int = 200 * 1024 * 1024
    max_files: int = 512
    max_unpacked_bytes: int = 1024 * 1024 * 1024
    max_compression_ratio: float = 200.0
    max_triangles_per_mesh: int = 2_000_000
    max_triangles_total: int = 10_000_000
    max_part_extent: float = 10.0

    @classmethod
    def from_settings(cls, settings: Any) -> "UploadLimits":
        return cls(**{name: getattr(settings, name) for name in cls.__dataclass_fields__})


@dataclass
class PackageFiles:
    """The files of a package that matter: assembly.json and the STLs under meshes/."""

    assembly_json: bytes
    meshes: dict[str, bytes] = field(default_factory=dict)


@dataclass(frozen=True)
class LoadedMesh:
    part: str
    path: str
    data: bytes
    sha256: str
    mesh: trimesh.Trimesh

    @property
    def triangles(self) -> int:
        return int(len(self.mesh.faces))


@dataclass(frozen=True)
class LoadedPackage:
    package: AssemblyPackage
    document: dict[str, Any]
    meshes: dict[str, LoadedMesh]
    content_sha256: str
    warnings: list[str] = field(default_factory=list)

    @property
    def trimeshes(self) -> dict[str, trimesh.Trimesh]:
        return {part: m.mesh for part, m in self.meshes.items()}


# ---------------------------------------------------------------- reading the container


def read_zip(source: bytes | BinaryIO, limits: UploadLimits) -> PackageFiles:
    """The package inside a zip; refuses traversal, absolute paths, symlinks and zip bombs.

    `source` is the zip's bytes or a seekable binary file (a spooled upload). The entry count and
    the central directory's size come from the end-of-central-directory record first, so a zip
    with a million entries is refused before `zipfile` builds an object for each of them.
    """
    fh = io.BytesIO(source) if isinstance(source, (bytes, bytearray)) else source
    _check_directory_size(fh, limits)
    try:
        archive = zipfile.ZipFile(fh)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, ValueError, OSError, EOFError) as exc:
        raise E.bad_zip(f"the upload is not a zip archive: {exc}") from None
    with archive:
        infos = archive.infolist()
        if len(infos) > limits.max_files:
            raise E.too_many_files(f"the zip has {len(infos)} entries; at most {limits.max_files} are allowed")
        files = [i for i in infos if not i.is_dir()]
        for info in infos:
            _check_entry(info, limits)
        total = sum(i.file_size for i in files)
        if total > limits.max_unpacked_bytes:
            raise E.zip_bomb("*", f"the zip expands to {total} bytes; at most {limits.max_unpacked_bytes} are allowed")
        prefix = _common_root(i.filename for i in files)
        wanted: dict[str, zipfile.ZipInfo] = {}
        for info in files:
            name = info.filename[len(prefix):]
            if name == ASSEMBLY_JSON or (name.startswith("meshes/") and name.lower().endswith(".stl")):
                if name in wanted:
                    raise E.bad_zip(f"zip entry '{info.filename}' appears twice", entry=info.filename)
                wanted[name] = info
        if ASSEMBLY_JSON not in wanted:
            raise E.bad_zip(f"the zip has no {ASSEMBLY_JSON} (at its root or in one top-level folder)")
        contents = {name: _read_entry(archive, info) for name, info in wanted.items()}
    doc = contents.pop(ASSEMBLY_JSON)
    return PackageFiles(assembly_json=doc, meshes=contents)


@dataclass(frozen=True)
class CentralDirectory:
    """What the end-of-central-directory record (or its zip64 twin) declares."""

    entries: int
    size: int


_EOCD = struct.Struct("<4s4H2LH")
_EOCD64_LOCATOR = struct.Struct("<4sLQL")
_EOCD64 = struct.Struct("<4sQ2H2L4Q")
_MAX_COMMENT = 0xFFFF
# Room per entry in the central directory: its fixed 46 bytes plus a generous name, extra field and comment.
_DIRECTORY_BYTES_PER_ENTRY = 1024


def central_directory(fh: BinaryIO) -> CentralDirectory | None:
    """The entry count and directory size the zip declares at its end; None when there is no such record."""
    fh.seek(0, io.SEEK_END)
    end = fh.tell()
    start = max(0, end - _EOCD.size - _MAX_COMMENT)
    fh.seek(start)
    tail = fh.read(end - start)
    at = tail.rfind(b"PK\x05\x06")
    if at < 0 or at + _EOCD.size > len(tail):
        return None
    _, _, _, _, entries, size, _, _ = _EOCD.unpack_from(tail, at)
    if entries != 0xFFFF and size != 0xFFFFFFFF:
        return CentralDirectory(entries, size)
    locator_at = at - _EOCD64_LOCATOR.size
    if locator_at < 0 or tail[locator_at:locator_at + 4] != b"PK\x06\x07":
        return None
    _, _, offset, _ = _EOCD64_LOCATOR.unpack_from(tail, locator_at)
    for candidate in (offset, start + locator_at - _EOCD64.size):  # as written, or right before the locator
        if 0 <= candidate <= end - _EOCD64.size:
            fh.seek(candidate)
            record = fh.read(_EOCD64.size)
            if record[:4] == b"PK\x06\x06":
                fields = _EOCD64.unpack(record)
                return CentralDirectory(fields[7], fields[8])
    return None


def _check_directory_size(fh: BinaryIO, limits: UploadLimits) -> None:
    declared = central_directory(fh)
    fh.seek(0)
    if declared is None:
        return  # not a zip: zipfile says why
    if declared.entries > limits.max_files:
        raise E.too_many_files(f"the zip declares {declared.entries} entries in its end-of-central-directory "
                               f"record; at most {limits.max_files} are allowed")
    if declared.size > limits.max_files * _DIRECTORY_BYTES_PER_ENTRY:
        raise E.too_many_files(f"the zip's central directory is {declared.size} bytes; {limits.max_files} entries "
                               f"need at most {limits.max_files * _DIRECTORY_BYTES_PER_ENTRY}")


def _check_entry(info: zipfile.ZipInfo, limits: UploadLimits) -> None:
    name = info.filename
    if "\\" in name or "\0" in name:
        raise E.unsafe_entry(name, "backslashes and NUL are not allowed in entry names")
    if name.startswith("/") or (len(name) > 1 and name[1] == ":"):
        raise E.unsafe_entry(name, "absolute paths are not allowed")
    if any(part == ".." for part in name.split("/")):
        raise E.unsafe_entry(name, "path traversal ('..') is not allowed")
    mode = info.external_attr >> 16
    if stat.S_ISLNK(mode):
        raise E.unsafe_entry(name, "symbolic links are not allowed")
    if info.flag_bits & 0x1:
        raise E.unsafe_entry(name, "encrypted entries are not supported")
    if not info.is_dir() and info.file_size > 0:
        ratio = info.file_size / max(info.compress_size, 1)
        if ratio > limits.max_compression_ratio:
            raise E.zip_bomb(name, f"zip entry '{name}' expands {ratio:.0f}x; at most "
                                   f"{limits.max_compression_ratio:g}x is allowed")


def _read_entry(archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> bytes:
    """The entry's bytes. At most the declared size + 1 is inflated, so a lying header costs nothing:
    more data than declared is a zip bomb (413); less, or a wrong CRC, is a corrupt zip (422)."""
    probe = copy.copy(info)
    probe.file_size = info.file_size + 1
    del probe.CRC  # zipfile checks the CRC when the entry ends; it is checked here, after the size
    try:
        with archive.open(probe) as fh:
            data = fh.read(info.file_size + 1)
    except (zipfile.BadZipFile, NotImplementedError, OSError, EOFError, zlib.error) as exc:
        raise E.bad_zip(f"zip entry '{info.filename}' cannot be read: {exc}", entry=info.filename) from None
    if len(data) > info.file_size:
        raise E.zip_bomb(info.filename, f"zip entry '{info.filename}' holds more than the {info.file_size} bytes "
                                        f"its header declares")
    if len(data) < info.file_size:
        raise E.bad_zip(f"zip entry '{info.filename}' holds {len(data)} bytes, fewer than the {info.file_size} "
                        f"its header declares", entry=info.filename)
    if zlib.crc32(data) != info.CRC:
        raise E.bad_zip(f"zip entry '{info.filename}' is corrupt (CRC-32 mismatch)", entry=info.filename)
    return data


def _common_root(names: Iterable[str]) -> str:
    """'pkg/' when every file sits in one top-level folder 'pkg' (a zipped package folder), else ''."""
    names = list(names)
    if not names or any(n == ASSEMBLY_JSON for n in names):
        return ""
    tops = {n.split("/", 1)[0] for n in names}
    if len(tops) == 1 and all("/" in n for n in names):
        return tops.pop() + "/"
    return ""


def files_from_parts(assembly_json: bytes, stl_files: Mapping[str, bytes], limits: UploadLimits) -> PackageFiles:
    """The package from separately uploaded parts: assembly.json plus STLs named by file name."""
    if len(stl_files) + 1 > limits.max_files:
        raise E.too_many_files(f"{len(stl_files) + 1} files uploaded; at most {limits.max_files} are allowed")
    meshes: dict[str, bytes] = {}
    for filename, data in stl_files.items():
        base = posixpath.basename(filename.replace("\\", "/"))
        if not base.lower().endswith(".stl"):
            raise E.bad_zip(f"uploaded file '{filename}' is not an .stl", entry=filename)
        if f"meshes/{base}" in meshes:
            raise E.duplicate_file(filename, f"two uploaded files are both named '{base}'; each mesh file may come once")
        meshes[f"meshes/{base}"] = data
    return PackageFiles(assembly_json=assembly_json, meshes=meshes)


# ---------------------------------------------------------------- assembly.json


MAX_JSON_DEPTH = 32  # assembly.json needs about 6 levels; deeper documents are refused before validation


def parse_document(raw: bytes) -> dict[str, Any]:
    try:
        doc = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise E.invalid_json(f"{ASSEMBLY_JSON} is not UTF-8: {exc}") from None
    except json.JSONDecodeError as exc:
        raise E.invalid_json(f"{ASSEMBLY_JSON}: {exc.msg} at line {exc.lineno} column {exc.colno}") from None
    except RecursionError:
        raise E.invalid_json(f"{ASSEMBLY_JSON} is nested too deeply; at most {MAX_JSON_DEPTH} levels are "
                             f"allowed") from None
    if not isinstance(doc, dict):
        raise E.invalid_json(f"{ASSEMBLY_JSON} must hold a JSON object, not {type(doc).__name__}")
    depth = json_depth(doc)
    if depth > MAX_JSON_DEPTH:
        raise E.invalid_json(f"{ASSEMBLY_JSON} is nested {depth} levels deep; at most {MAX_JSON_DEPTH} are allowed")
    return doc


def json_depth(value: Any) -> int:
    """How deeply arrays and objects nest in a parsed JSON value (iteratively: no recursion limit)."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        node, depth = stack.pop()
        children = node.values() if isinstance(node, dict) else node if isinstance(node, list) else None
        if children is None:
            continue
        deepest = max(deepest, depth)
        stack.extend((c, depth + 1) for c in children if isinstance(c, (dict, list)))
    return deepest


def json_pointer(loc: Iterable[Any]) -> str:
    return "".join("/" + str(p).replace("~", "~0").replace("/", "~1") for p in loc)


def validate_document(doc: dict[str, Any]) -> AssemblyPackage:
    """Schema, then references; each error carries the JSON pointer of the field at fault."""
    try:
        return AssemblyPackage.model_validate(doc)
    except ValidationError as exc:
        field_errors = [e for e in exc.errors() if e["loc"]]
        if field_errors:
            raise E.schema_errors([_schema_item(e) for e in field_errors]) from None
        # Only the whole-document check failed: find every broken reference, with its pointer.
        items = reference_problems(doc) or [ErrorItem("", e["msg"]) for e in exc.errors()]
        raise E.reference_errors(items) from None


def _schema_item(e: Mapping[str, Any]) -> ErrorItem:
    loc = [p for p in e["loc"] if not (isinstance(p, str) and p in ("insert", "place", "screw"))]
    msg = str(e["msg"]).removeprefix("Value error, ")
    if str(e.get("type", "")).startswith("string_") and isinstance(e.get("input"), str):
        msg = f"{msg}; got {e['input']!r}"  # repr: a trailing space or a tab shows
    return ErrorItem(pointer=json_pointer(loc), detail=msg)


def reference_problems(doc: Mapping[str, Any]) -> list[ErrorItem]:
    """Broken references between parts, frames, tasks and precedences (on a schema-valid document)."""
    out: list[ErrorItem] = []
    parts = doc.get("parts", [])
    frames = doc.get("frames", [])
    tasks = doc.get("tasks", [])
    part_names = {p["name"] for p in parts}
    frame_by_name = {f["name"]: f for f in frames}
    for kind, items in (("part", parts), ("frame", frames), ("task", tasks)):
        seen: set[str] = set()
        for i, item in enumerate(items):
            if item["name"] in seen:
                out.append(ErrorItem(f"/{kind}s/{i}/name", f"duplicate {kind} name '{item['name']}'"))
            seen.add(item["name"])
    for i, p in enumerate(parts):
        if p["placement"]["relative_to"] != ASSEMBLY_FRAME:
            out.append(ErrorItem(f"/parts/{i}/placement/relative_to",
                                 f"part '{p['name']}': placement must be relative_to '{ASSEMBLY_FRAME}'", part=p["name"]))
        sym = p.get("symmetry")
        if sym is not None:
            f = frame_by_name.get(sym["frame"])
            if f is None or f["part"] != p["name"]:
                out.append(ErrorItem(f"/parts/{i}/symmetry/frame",
                                     f"part '{p['name']}': symmetry frame '{sym['frame']}' is not a frame of this part",
                                     part=p["name"]))
    for i, f in enumerate(frames):
        if f["part"] not in part_names:
            out.append(ErrorItem(f"/frames/{i}/part", f"frame '{f['name']}': unknown part '{f['part']}'"))
    for i, t in enumerate(tasks):
        for role in ("moving_part", "fixed_part"):
            if t[role] not in part_names:
                out.append(ErrorItem(f"/tasks/{i}/{role}", f"task '{t['name']}': {role} '{t[role]}' is not a part"))
        for role, owner_role in (("moving_frame", "moving_part"), ("fixed_frame", "fixed_part"),
                                 ("task_frame", "moving_part"), ("grasp_frame", "moving_part")):
            fname = t.get(role)
            if fname is None:
                continue
            f = frame_by_name.get(fname)
            if f is None:
                out.append(ErrorItem(f"/tasks/{i}/{role}", f"task '{t['name']}': {role} '{fname}' is not a frame"))
            elif f["part"] != t[owner_role]:
                out.append(ErrorItem(f"/tasks/{i}/{role}", f"task '{t['name']}': {role} '{fname}' belongs to "
                                                          f"'{f['part']}', not '{t[owner_role]}'"))
        holes = {f["name"]: (f.get("primitive") or {}).get("hole") for f in frames}
        for role, msg in hole_side_problems(t["name"], t["type"], t.get("hole_on", "fixed"), t["moving_frame"],
                                            t["fixed_frame"], holes):
            out.append(ErrorItem(f"/tasks/{i}/{role}", msg))
    task_names = {t["name"] for t in tasks}
    for i, pr in enumerate(doc.get("precedence", [])):
        for end in ("before", "after"):
            if pr[end] not in task_names:
                out.append(ErrorItem(f"/precedence/{i}/{end}", f"precedence[{i}]: {end} '{pr[end]}' is not a task"))
    return out


# ---------------------------------------------------------------- meshes


def stl_triangle_count(data: bytes) -> int:
    """Triangles an STL declares, without parsing it; raises ValueError when it is not an STL."""
    if len(data) >= 84:
        (n,) = struct.unpack_from("<I", data, 80)
        if len(data) == 84 + 50 * n:
            return n
    head = data[:512].lstrip().lower()
    if head.startswith(b"solid"):
        return data.count(b"facet normal")
    if len(data) >= 84:
        raise ValueError(f"truncated or malformed binary STL ({len(data)} bytes, header declares {n} triangles)")
    raise ValueError("not an STL file")


def parse_stl(data: bytes) -> trimesh.Trimesh:
    mesh = trimesh.Trimesh(**load_stl(io.BytesIO(data)), process=True)
    if len(mesh.faces) == 0:
        raise ValueError("the STL holds no triangles")
    if not np.isfinite(mesh.vertices).all():
        raise ValueError("the STL has non-finite vertex coordinates")
    return mesh


def load_meshes(pkg: AssemblyPackage, files: PackageFiles, limits: UploadLimits) -> dict[str, LoadedMesh]:
    """Every part's mesh, checked; all problems are collected before raising."""
    problems: list[ErrorItem] = []
    too_big: list[ErrorItem] = []
    counts: dict[str, int] = {}
    for i, part in enumerate(pkg.parts):
        data = files.meshes.get(part.mesh)
        where = f"/parts/{i}/mesh"
        if data is None:
            problems.append(ErrorItem(where, f"part '{part.name}': mesh file '{part.mesh}' is not in the package",
                                      part=part.name))
            continue
        try:
            counts[part.name] = stl_triangle_count(data)
        except ValueError as exc:
            problems.append(ErrorItem(where, f"part '{part.name}': '{part.mesh}': {exc}", part=part.name))
            continue
        if counts[part.name] > limits.max_triangles_per_mesh:
            too_big.append(ErrorItem(where, f"part '{part.name}': mesh has {counts[part.name]} triangles; at most "
                                            f"{limits.max_triangles_per_mesh} are allowed", part=part.name))
    total = sum(counts.values())
    if not too_big and total > limits.max_triangles_total:
        too_big.append(ErrorItem("/parts", f"the meshes have {total} triangles together; at most "
                                           f"{limits.max_triangles_total} are allowed"))
    if too_big:
        raise E.mesh_errors(too_big, status=413)
    if problems:
        raise E.mesh_errors(problems)

    needs_volume = {name for t in pkg.tasks if t.type in VOLUME_TASK_TYPES for name in (t.moving_part, t.fixed_part)}
    parsed: dict[str, trimesh.Trimesh] = {}
    cache: dict[str, trimesh.Trimesh] = {}
    for i, part in enumerate(pkg.parts):
        data = files.meshes[part.mesh]
        where = f"/parts/{i}/mesh"
        try:
            mesh = cache[part.mesh] if part.mesh in cache else parse_stl(data)
        except Exception as exc:  # trimesh raises many types on a corrupt file
            problems.append(ErrorItem(where, f"part '{part.name}': '{part.mesh}' does not load: {exc}", part=part.name))
            continue
        cache[part.mesh] = mesh
        problems.extend(_mesh_problems(i, part, mesh, part.name in needs_volume, limits))
        parsed[part.name] = mesh
        if part.mesh_sha256 is not None and part.mesh_sha256 != hashlib.sha256(data).hexdigest():
            problems.append(ErrorItem(f"/parts/{i}/mesh_sha256",
                                      f"part '{part.name}': mesh_sha256 does not match the bytes of '{part.mesh}'",
                                      part=part.name))
    if not problems:
        problems.extend(declared_size_problems(pkg, parsed))
    if problems:
        raise E.mesh_errors(problems)
    return {
        part.name: LoadedMesh(part.name, part.mesh, files.meshes[part.mesh],
                              hashlib.sha256(files.meshes[part.mesh]).hexdigest(), parsed[part.name])
        for part in pkg.parts
    }


def _mesh_problems(i: int, part: Any, mesh: trimesh.Trimesh, needs_volume: bool, limits: UploadLimits) -> list[ErrorItem]:
    out: list[ErrorItem] = []
    where = f"/parts/{i}/mesh"
    lo, hi = mesh.bounds
    extent = float(np.max(hi - lo))
    declared_lo, declared_hi = np.asarray(part.bounding_box.min), np.asarray(part.bounding_box.max)
    declared_extent = float(np.max(declared_hi - declared_lo))
    if extent > limits.max_part_extent:
        hint = unit_hint(extent / declared_extent) if declared_extent > 0 else ""
        out.append(ErrorItem(where, f"part '{part.name}': the mesh is {extent:g} m across; the package must be in "
                                    f"meters{hint or oversize_hint(extent)}", part=part.name))
        return out
    if extent <= 0:
        out.append(ErrorItem(where, f"part '{part.name}': the mesh is degenerate (zero size)", part=part.name))
        return out
    tol = max(1e-4, BBOX_TOLERANCE * max(extent, declared_extent))
    if np.any(np.abs(lo - declared_lo) > tol) or np.any(np.abs(hi - declared_hi) > tol):
        hint = unit_hint(extent / declared_extent) if declared_extent > 0 else ""
        out.append(ErrorItem(f"/parts/{i}/bounding_box",
                             f"part '{part.name}': mesh bounds {np.round(lo, 6).tolist()}..{np.round(hi, 6).tolist()} m "
                             f"do not match the declared bounding box{hint}", part=part.name))
    if needs_volume:
        if not mesh.is_watertight:
            out.append(ErrorItem(where, f"part '{part.name}': the mesh is not watertight, and its task needs a closed "
                                        f"volume", part=part.name))
        else:
            volume = abs(float(mesh.volume))
            if abs(volume - part.volume) > VOLUME_TOLERANCE * part.volume:
                out.append(ErrorItem(f"/parts/{i}/volume",
                                     f"part '{part.name}': the mesh encloses {volume:.6g} m^3 but the package declares "
                                     f"{part.volume:.6g} m^3{unit_hint(volume / part.volume, power=3)}",
                                     part=part.name))
    winding = winding_problem(part.name, mesh)
    if winding is not None:
        out.append(ErrorItem(where, winding, part=part.name))
    return out


# ---------------------------------------------------------------- the whole package


def content_digest(doc: Mapping[str, Any], mesh_files: Mapping[str, bytes]) -> str:
    """Identity of a package's content: canonical assembly.json plus the meshes it uses.

    Zip timestamps, entry order, JSON whitespace and unused files do not change it, so uploading
    the same package again finds the stored assembly.
    """
    h = hashlib.sha256()
    h.update(json.dumps(doc, sort_keys=True, separators=(",", ":"), ensure_ascii=False).encode())
    used = sorted({p.get("mesh") for p in doc.get("parts", []) if isinstance(p, dict) and isinstance(p.get("mesh"), str)})
    for path in used:
        data = mesh_files.get(path)
        h.update(b"\0" + path.encode() + b"\0" + (hashlib.sha256(data).digest() if data is not None else b"-"))
    return h.hexdigest()


def with_chord_error(pkg: AssemblyPackage, meshes: Mapping[str, trimesh.Trimesh]) -> AssemblyPackage:
    """The package with `tessellation.linear_deflection` estimated from the meshes when it was not given.

    The collision tolerances of the liaison and precedence graphs derive from the chord error, so a
    package from a producer that does not state it gets the largest per-part estimate, marked `derived`.
    """
    if pkg.tessellation.linear_deflection is not None:
        return pkg
    estimates = [e for e in (estimate_chord_error(m) for m in meshes.values()) if e is not None]
    derived = max(estimates, default=DEFAULT_CHORD_ERROR)
    tessellation = pkg.tessellation.model_copy(update={"linear_deflection": max(derived, 1e-9), "derived": True})
    return pkg.model_copy(update={"tessellation": tessellation})


def package_warnings(pkg: AssemblyPackage) -> list[str]:
    """What the loader assumed about a package (its stored form says so, so this is stable)."""
    out = []
    if pkg.tessellation.derived and pkg.tessellation.linear_deflection is not None:
        out.append(f"tessellation.linear_deflection was not given: the chord error was estimated from the meshes "
                   f"as {pkg.tessellation.linear_deflection:.3g} m, and the collision tolerances derive from it")
    return out


def load_package(files: PackageFiles, limits: UploadLimits) -> LoadedPackage:
    doc = parse_document(files.assembly_json)
    pkg = validate_document(doc)
    meshes = load_meshes(pkg, files, limits)
    pkg = with_chord_error(pkg, {name: m.mesh for name, m in meshes.items()})
    return LoadedPackage(package=pkg, document=doc, meshes=meshes, content_sha256=content_digest(doc, files.meshes),
                         warnings=package_warnings(pkg))
