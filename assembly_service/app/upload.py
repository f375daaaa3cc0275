"""Reading an upload from the request: a zip body, or multipart (`file`, or `assembly` plus STLs)."""
from __future__ import annotations

import tempfile
from typing import Awaitable, BinaryIO, Callable

from fastapi import Request
from starlette.concurrency import run_in_threadpool
from starlette.datastructures import FormData, UploadFile
from starlette.exceptions import HTTPException
from starlette.types import Message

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
        "anyOf": [{"required": ["file"]}, {"required": ["assembly"]}],
        "properties": {
            "file": {"type": "string", "format": "binary"},
            "assembly": {"type": "string", "format": "binary"},
            "meshes": {"type": "array", "items": {"type": "string", "format": "binary"}},
        },
    },
}


SPOOL_BYTES = 4 * 1024 * 1024  # a body larger than this goes to a temporary file, not memory
WRITE_BYTES = 1024 * 1024


async def read_body(request: Request, limit: int) -> BinaryIO:
    """The request body, streamed into a spooled temporary file (memory stays bounded), size-limited."""
    declared = request.headers.get("content-length")
    if declared is not None and declared.isdigit() and int(declared) > limit:
        raise E.too_large(f"the upload is {declared} bytes; at most {limit} are allowed (ARBENCH_MAX_UPLOAD_BYTES)")
    spool = tempfile.SpooledTemporaryFile(max_size=SPOOL_BYTES)
    pending: list[bytes] = []  # chunks go to the spool a megabyte at a time, in a worker thread
    try:
        size = buffered = 0
        async for chunk in request.stream():
            size += len(chunk)
            if size > limit:
                raise E.too_large(f"the upload exceeds {limit} bytes (ARBENCH_MAX_UPLOAD_BYTES)")
            pending.append(chunk)
            buffered += len(chunk)
            if buffered >= WRITE_BYTES:
                await run_in_threadpool(spool.write, b"".join(pending))
                pending, buffered = [], 0
        if pending:
            await run_in_threadpool(spool.write, b"".join(pending))
    except BaseException:
        spool.close()
        raise
    spool.seek(0)
    return spool


def _limited_receive(request: Request, limit: int) -> Callable[[], Awaitable[Message]]:
    """The request's receive channel, refusing the body once it exceeds `limit` bytes."""
    size = 0

    async def receive() -> Message:
        nonlocal size
        message = await request.receive()
        size += len(message.get("body", b""))
        if size > limit:
            raise E.too_large(f"the upload exceeds {limit} bytes (ARBENCH_MAX_UPLOAD_BYTES)")
        return message

    return receive


async def read_upload(request: Request, limits: UploadLimits) -> PackageFiles:
    """The package files of the request; zip work runs in a worker thread, never on the event loop."""
    media = request.headers.get("content-type", "").split(";", 1)[0].strip().lower()
    if media in ZIP_TYPES:
        with await read_body(request, limits.max_upload_bytes) as body:
            return await run_in_threadpool(read_zip, body, limits)
    if media == "multipart/form-data":
        declared = request.headers.get("content-length")
        if declared is not None and declared.isdigit() and int(declared) > limits.max_upload_bytes:
            raise E.too_large(f"the upload is {declared} bytes; at most {limits.max_upload_bytes} are allowed "
                              f"(ARBENCH_MAX_UPLOAD_BYTES)")
        limited = Request(request.scope, receive=_limited_receive(request, limits.max_upload_bytes))
        try:  # Starlette's parser spools each file to a temporary file as it streams
            form = await limited.form(max_files=limits.max_files, max_fields=64, max_part_size=limits.max_upload_bytes)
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


def _single(form: FormData, key: str) -> UploadFile | str | None:
    values = form.getlist(key)
    if len(values) > 1:
        raise E.duplicate_file(key, f"the form field '{key}' appears {len(values)} times; send it once")
    return values[0] if values else None


async def _from_form(form: FormData, limits: UploadLimits) -> PackageFiles:
    uploads = [v for _, v in form.multi_items() if isinstance(v, UploadFile)]
    if len(uploads) > limits.max_files:
        raise E.too_many_files(f"{len(uploads)} files uploaded; at most {limits.max_files} are allowed")
    file = _single(form, "file")
    if isinstance(file, UploadFile):
        await file.seek(0)
        return await run_in_threadpool(read_zip, file.file, limits)
    assembly = _single(form, "assembly")
    if assembly is None:
        raise E.PackageError("missing-field", "Missing form field",
                             "multipart uploads need the field 'file' (the zip) or 'assembly' (assembly.json)",
                             errors=[E.ErrorItem("/file", "required")])
    doc = await assembly.read() if isinstance(assembly, UploadFile) else assembly.encode()
    stls = {}
    for key, value in form.multi_items():
        if isinstance(value, UploadFile) and key != "assembly":
            name = value.filename or key
            if name in stls:
                raise E.duplicate_file(name, f"the file '{name}' is uploaded twice; each mesh file may come once")
            stls[name] = await value.read()
    return files_from_parts(doc, stls, limits)
