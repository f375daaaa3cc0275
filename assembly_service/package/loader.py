"""Parse and check an uploaded assembly package, before anything of it is stored.

The pipeline is: the request body (a zip, or multipart) -> `PackageFiles` (assembly.json and STL
bytes, with the zip traps refused) -> `AssemblyPackage` (schema and references, with JSON pointers)
-> meshes (load with trimesh, triangle limits, watertight where a task needs a volume, plausibly
in meters). Every refusal is a `PackageError` that names the entry, field or part at fault.
"""
from __future__ import annotations

import hashlib
import io
import json
import posixpath
import stat
import struct
import zipfile
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping

import numpy as np
import trimesh
from pydantic import ValidationError
from trimesh.exchange.stl import load_stl

from assembly_service.package import errors as E
from assembly_service.package.errors import ErrorItem, PackageError
from assembly_service.package.models import ASSEMBLY_FRAME, AssemblyPackage, hole_side_problems

ASSEMBLY_JSON = "assembly.json"
# Parts of these task types need a closed volume: the peg/hole and thread checks measure inside them.
VOLUME_TASK_TYPES = ("insert", "screw")
VOLUME_TOLERANCE = 0.15  # relative; tessellation shrinks curved solids a little
BBOX_TOLERANCE = 0.02  # relative to the part's largest extent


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

    @property
    def trimeshes(self) -> dict[str, trimesh.Trimesh]:
        return {part: m.mesh for part, m in self.meshes.items()}


# ---------------------------------------------------------------- reading the container


def read_zip(data: bytes, limits: UploadLimits) -> PackageFiles:
    """The package inside a zip; refuses traversal, absolute paths, symlinks and zip bombs."""
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
    except zipfile.BadZipFile as exc:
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
    # Read at most the declared size + 1: a lying header cannot make us inflate more than that.
    try:
        with archive.open(info) as fh:
            data = fh.read(info.file_size + 1)
    except (zipfile.BadZipFile, NotImplementedError, OSError, EOFError) as exc:
        raise E.bad_zip(f"zip entry '{info.filename}' cannot be read: {exc}", entry=info.filename) from None
    if len(data) != info.file_size:
        raise E.zip_bomb(info.filename, f"zip entry '{info.filename}' is larger than its header says")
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
        meshes[f"meshes/{base}"] = data
    return PackageFiles(assembly_json=assembly_json, meshes=meshes)


# ---------------------------------------------------------------- assembly.json


def parse_document(raw: bytes) -> dict[str, Any]:
    try:
        doc = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise E.invalid_json(f"{ASSEMBLY_JSON} is not UTF-8: {exc}") from None
    except json.JSONDecodeError as exc:
        raise E.invalid_json(f"{ASSEMBLY_JSON}: {exc.msg} at line {exc.lineno} column {exc.colno}") from None
    if not isinstance(doc, dict):
        raise E.invalid_json(f"{ASSEMBLY_JSON} must hold a JSON object, not {type(doc).__name__}")
    return doc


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
        out.append(ErrorItem(where, f"part '{part.name}': the mesh is {extent:g} m across; the package must be in "
                                    f"meters (was it exported in millimetres?)", part=part.name))
        return out
    if extent <= 0:
        out.append(ErrorItem(where, f"part '{part.name}': the mesh is degenerate (zero size)", part=part.name))
        return out
    tol = max(1e-4, BBOX_TOLERANCE * max(extent, declared_extent))
    if np.any(np.abs(lo - declared_lo) > tol) or np.any(np.abs(hi - declared_hi) > tol):
        scale = extent / declared_extent if declared_extent > 0 else float("inf")
        hint = " (a unit mismatch: mm vs m?)" if scale > 50 or scale < 0.02 else ""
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
                                     f"{part.volume:.6g} m^3", part=part.name))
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


def load_package(files: PackageFiles, limits: UploadLimits) -> LoadedPackage:
    doc = parse_document(files.assembly_json)
    pkg = validate_document(doc)
    meshes = load_meshes(pkg, files, limits)
    return LoadedPackage(package=pkg, document=doc, meshes=meshes, content_sha256=content_digest(doc, files.meshes))
