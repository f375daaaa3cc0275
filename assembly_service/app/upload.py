"""Reading an upload from the request: a zip body, or multipart (`file`, or `assembly` plus STLs)."""
from __future__ import annotations

from fastapi import Request
from starlette.datastructures import UploadFile
from starlette.exceptions import HTTPException

from assembly_service.package import errors as E
from assembly_service.package.loader import PackageFiles, UploadLimits, files_from_parts, read_zip

ZIP_TYPES = ("application/zip", "application/x-zip-compressed")

REQUEST_BODY = {
    "required": True,
    "description": "the assembly package: a zip (assembly.json + meshes/*.stl) as the raw body or as the "
                   "multipart field `file`; or multipart `assembly` (the JSON) plus the STL files",
    "content": {
        "application/zip": {"schema": {"$ref": "#/components/schemas/PackageZip"}},
        "multipart/form-data": {"schema": {"$ref": "#/components/schemas/PackageUpload"}},
    },
}
SCHEMAS = {
    "PackageZip": {"title": "PackageZip", "type": "string", "format": "binary",
                   "description": "a zip of assembly.json and meshes/*.stl"},
    "PackageUpload": {
        "title": "PackageUpload", "type": "object",
        "description": "either `file` (the zip), or `assembly` (assembly.json) with `meshes` (the STL files)",
        "properties": {
            "file": {"type": "string", "format": "binary"},
            "assembly": {"type": "string", "format": "binary"},
            "meshes": {"type": "array", "items": {"type": "string", "format": "binary"}},
        },
    },
}


async def read_body(request: Request, limit: int) -> bytes:
    declared = request.headers.get("content-length")
    if declared is not None and declared.isdigit() and int(declared) > limit:
        raise E.too_large(f"the upload is {declared} bytes; at most {limit} are allowed (ARBENCH_MAX_UPLOAD_BYTES)")
    chunks: list[bytes] = []
    size = 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > limit:
            raise E.too_large(f"the upload exceeds {limit} bytes (ARBENCH_MAX_UPLOAD_BYTES)")
        chunks.append(chunk)
    return b"".join(chunks)


async def read_upload(request: Request, limits: UploadLimits) -> PackageFiles:
    media = request.headers.get("content-type", "").split(";", 1)[0].strip().lower()
    if media in ZIP_TYPES:
        return read_zip(await read_body(request, limits.max_upload_bytes), limits)
    if media == "multipart/form-data":
        request._body = await read_body(request, limits.max_upload_bytes)  # the form parser reads this copy
        try:
            form = await request.form(max_files=limits.max_files, max_fields=64,
                                      max_part_size=limits.max_upload_bytes)
        except HTTPException as exc:  # Starlette's multipart parser refuses with a bare 400
            if "too many files" in str(exc.detail).lower():
                raise E.too_many_files(f"more than {limits.max_files} files uploaded") from None
            raise E.PackageError("invalid-multipart", "Invalid multipart body", str(exc.detail), status=400) from None
        try:
            return await _from_form(form, limits)
        finally:
            await form.close()
    raise E.unsupported_media_type(
        f"send the package as application/zip or multipart/form-data, not '{media or 'no content type'}'")


async def _from_form(form, limits: UploadLimits) -> PackageFiles:
    uploads = [v for _, v in form.multi_items() if isinstance(v, UploadFile)]
    if len(uploads) > limits.max_files:
        raise E.too_many_files(f"{len(uploads)} files uploaded; at most {limits.max_files} are allowed")
    file = form.get("file")
    if isinstance(file, UploadFile):
        return read_zip(await file.read(), limits)
    assembly = form.get("assembly")
    if assembly is None:
        raise E.PackageError("missing-field", "Missing form field",
                             "multipart uploads need the field 'file' (the zip) or 'assembly' (assembly.json)",
                             errors=[E.ErrorItem("/file", "required")])
    doc = await assembly.read() if isinstance(assembly, UploadFile) else assembly.encode()
    stls = {}
    for key, value in form.multi_items():
        if isinstance(value, UploadFile) and key != "assembly":
            stls[value.filename or key] = await value.read()
    return files_from_parts(doc, stls, limits)
