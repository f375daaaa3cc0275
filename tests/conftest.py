"""Shared test fixtures.

Tests that need FreeCAD, Chromium or PostgreSQL skip on a machine without them, except when
ARBENCH_STRICT=1 (CI sets it): then a missing dependency fails the test instead.
"""
from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
FREECAD_LIB_DIRS = ("/usr/lib/freecad-python3/lib", "/usr/lib/freecad/lib", "/usr/local/lib/freecad/lib")
CHROMIUM_PATHS = ("/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome")


# every `arbench serve` a test starts serves its viewer on a free port, never on the fixed default
os.environ.setdefault("ARBENCH_VIEWER_PORT", "0")


def strict() -> bool:
    return os.environ.get("ARBENCH_STRICT", "") not in ("", "0", "false")


def missing(what: str) -> None:
    """Skip the calling test for a missing dependency, or fail it under ARBENCH_STRICT=1."""
    if strict():
        pytest.fail(f"{what} is required when ARBENCH_STRICT=1", pytrace=False)
    pytest.skip(f"{what} not available")


def freecad_lib_dir() -> str | None:
    for d in FREECAD_LIB_DIRS:
        if Path(d, "FreeCAD.so").exists():
            return d
    return None


def chromium_path() -> str | None:
    for p in CHROMIUM_PATHS:
        if Path(p).exists():
            return p
    return shutil.which("chromium")


@pytest.fixture(scope="session")
def freecad():
    """The FreeCAD module, imported headless into this interpreter."""
    lib = freecad_lib_dir()
    if lib is None:
        missing("FreeCAD (apt-get install freecad-python3)")
    if lib not in sys.path:
        sys.path.append(lib)
    import FreeCAD  # noqa: PLC0415

    return FreeCAD


@pytest.fixture(scope="session")
def freecadcmd() -> str:
    """Path of the headless FreeCAD executable."""
    exe = shutil.which("freecadcmd") or shutil.which("FreeCADCmd")
    if exe is None:
        missing("freecadcmd (apt-get install freecad-python3)")
    return exe


@pytest.fixture(scope="session")
def chromium() -> str:
    exe = chromium_path()
    if exe is None:
        missing("Chromium (apt-get install chromium)")
    return exe


@pytest.fixture(scope="session")
def xvfb_run() -> str:
    exe = shutil.which("xvfb-run")
    if exe is None:
        missing("xvfb-run (apt-get install xvfb)")
    return exe


@pytest.fixture(scope="session")
def freecad_gui() -> str:
    """The FreeCAD GUI executable (the workbench and viewer GUI tests run it under Xvfb)."""
    exe = shutil.which("freecad") or shutil.which("FreeCAD")
    if exe is None:
        missing("the FreeCAD GUI executable (apt-get install freecad-python3)")
    return exe


@pytest.fixture(scope="session")
def postgres_url() -> str:
    """A PostgreSQL server URL (SQLAlchemy form) from ARBENCH_TEST_POSTGRES_URL; run.sh sets it."""
    url = os.environ.get("ARBENCH_TEST_POSTGRES_URL")
    if not url:
        missing("PostgreSQL (ARBENCH_TEST_POSTGRES_URL)")
    return url


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO_ROOT
