"""The compiled PegInHole kernel (`_peg_hole_kernel.c`), when it is built and current.

The extension is built by `pip install -e .` (setup.py), which embeds the sha256 of the C source it
compiled. `module()` is the extension, or None when it is missing or stale (the .c beside it was edited
since: the hashes differ); then it warns once, naming the rebuild command, and ContactModel takes the
pure-Python path. `use_compiled(requested)` turns ContactModel's `compiled` option into a decision:
True insists (a ContactError names the reason when the kernel is unavailable), False never uses it,
None uses it when available, or insists when ARBENCH_STRICT is set (CI), so CI never runs the slow path
unnoticed. Installed from a wheel there is no .c to compare against, and the build is taken as current.
"""
from __future__ import annotations

import hashlib
import importlib
import os
import warnings
from pathlib import Path
from types import ModuleType

from .exceptions import ContactError

SOURCE = Path(__file__).with_name("_peg_hole_kernel.c")
REBUILD = "./run.sh setup (or: .venv/bin/pip install -e .)"

_loaded: tuple[ModuleType | None, str | None] | None = None  # (module, why not), found once per process


def source_sha256() -> str | None:
    """The sha256 of the C source beside this file (None when it is not there, e.g. installed from a wheel)."""
    try:
        return hashlib.sha256(SOURCE.read_bytes()).hexdigest()
    except FileNotFoundError:
        return None


def _load() -> tuple[ModuleType | None, str | None]:
    try:
        mod = importlib.import_module(f"{__package__}._peg_hole_kernel")
    except ImportError as exc:
        return None, f"the compiled contact kernel is not built ({exc}); build it with `{REBUILD}`"
    expected, built = source_sha256(), getattr(mod, "SOURCE_SHA256", "")
    if expected is not None and built != expected:
        return None, (f"the compiled contact kernel is stale: {Path(mod.__file__).name} was built from a "
                      f"{SOURCE.name} with sha256 {built[:12] or '(none)'}…, the current one has {expected[:12]}…; "
                      f"rebuild it with `{REBUILD}`")
    return mod, None


def module() -> ModuleType | None:
    """The extension module, or None (missing or stale: warns the first time)."""
    global _loaded
    if _loaded is None:
        _loaded = _load()
        if _loaded[1] is not None:
            warnings.warn(_loaded[1] + "; the contact model falls back to the pure-Python path", RuntimeWarning,
                          stacklevel=4)  # at the ContactModel(...) call
    return _loaded[0]


def unavailable_reason() -> str | None:
    """Why the kernel cannot be used (None: it can)."""
    module()
    return _loaded[1]


def strict() -> bool:
    """ARBENCH_STRICT set (as CI sets it): the compiled kernel is required."""
    return os.environ.get("ARBENCH_STRICT", "") not in ("", "0", "false")


def use_compiled(requested: bool | None) -> bool:
    """ContactModel's `compiled` option resolved: whether to step PegInHole pairs through the kernel."""
    if requested is False:
        return False
    if module() is not None:
        return True
    if requested is True or strict():
        why = "compiled=True" if requested is True else "ARBENCH_STRICT is set"
        raise ContactError(f"ContactModel: {why} but {unavailable_reason()}")
    return False


def forget() -> None:
    """Look for the extension again on the next call (for tests that fake a stale build)."""
    global _loaded
    _loaded = None
