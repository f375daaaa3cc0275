"""Content-addressed mesh store on disk: one file per distinct STL, named by its sha256.

Files are written atomically (temp file + os.replace), so a reader never sees half a mesh, and the
same bytes uploaded for many assemblies are stored once. Deciding when a file is unreferenced is the
database's job; this store only puts, reads and removes files.
"""
from __future__ import annotations

import fcntl
import hashlib
import os
import re
import tempfile
from contextlib import AbstractContextManager, contextmanager
from pathlib import Path
from typing import Callable, Iterator

_SHA256 = re.compile(r"^[0-9a-f]{64}$")


def sha256_hex(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


class MeshStore:
    """The files, plus a lock file that makes writers and sweepers of several processes take turns.

    A writer holds the lock shared from checking which files exist until its rows are committed; a
    sweeper (start-up, or removing files no row uses) holds it exclusively. So a sweeper never sees
    a file that an uncommitted upload in another process is about to refer to, and any temporary it
    finds belongs to a writer that died.
    """

    LOCK_NAME = ".lock"

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)

    @contextmanager
    def _locked(self, mode: int) -> Iterator[None]:
        with open(self.root / self.LOCK_NAME, "a+b") as fh:  # one open file per holder: flock is per open file
            fcntl.flock(fh.fileno(), mode)
            try:
                yield
            finally:
                fcntl.flock(fh.fileno(), fcntl.LOCK_UN)

    def writing(self) -> AbstractContextManager[None]:
        """Hold while writing mesh files and committing the rows that refer to them."""
        return self._locked(fcntl.LOCK_SH)

    def sweeping(self) -> AbstractContextManager[None]:
        """Hold while deciding that files are unreferenced and removing them."""
        return self._locked(fcntl.LOCK_EX)

    def sweep(self, referenced: Callable[[], set[str]]) -> tuple[list[str], list[Path]]:
        """Remove every mesh file that `referenced()` (asked under the lock) does not name, and every
        temporary: (digests removed, temporaries removed)."""
        with self.sweeping():
            keep = referenced()
            orphans = sorted(self.all() - keep)
            for sha in orphans:
                self.remove(sha)
            temporaries = [t for t in self.root.glob("*/.tmp-*") if t.is_file()]
            for tmp in temporaries:
                tmp.unlink(missing_ok=True)
        return orphans, temporaries

    def path(self, sha256: str) -> Path:
        if not _SHA256.match(sha256):
            raise ValueError(f"not a sha256 hex digest: {sha256!r}")
        return self.root / sha256[:2] / f"{sha256}.stl"

    def exists(self, sha256: str) -> bool:
        return self.path(sha256).is_file()

    def put(self, data: bytes) -> tuple[str, bool]:
        """Store `data`; returns (sha256, True if this call created the file)."""
        sha = sha256_hex(data)
        target = self.path(sha)
        if target.is_file():
            return sha, False
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=".tmp-", suffix=".stl")
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, target)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return sha, True

    def read(self, sha256: str) -> bytes:
        return self.path(sha256).read_bytes()

    def remove(self, sha256: str) -> None:
        path = self.path(sha256)
        path.unlink(missing_ok=True)
        try:
            path.parent.rmdir()
        except OSError:
            pass  # other meshes share the fan-out folder

    def all(self) -> set[str]:
        """Every stored digest (for tests and garbage checks)."""
        return {p.stem for p in self.root.glob("*/*.stl") if _SHA256.match(p.stem)}  # not the .tmp-* files
