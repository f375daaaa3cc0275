"""The committed sample packages, loaded for the planning tests."""
from __future__ import annotations

from pathlib import Path

import pytest

from assembly_service.planning import load_package_dir


def _sample(name: str, repo_root: Path) -> Path:
    package = repo_root / "cad_samples" / name / "package"
    assert (package / "assembly.json").is_file(), f"the committed sample package {package} is missing"
    return package


@pytest.fixture(scope="session")
def compressor_dir(repo_root) -> Path:
    return _sample("compressor", repo_root)


@pytest.fixture(scope="session")
def peg_board_dir(repo_root) -> Path:
    return _sample("peg_board", repo_root)


@pytest.fixture(scope="session")
def compressor(compressor_dir):
    """(package, meshes) of the compressor sample."""
    return load_package_dir(compressor_dir)


@pytest.fixture(scope="session")
def peg_board(peg_board_dir):
    return load_package_dir(peg_board_dir)


@pytest.fixture(scope="session")
def belt_drive_dir(repo_root) -> Path:
    return _sample("belt_drive", repo_root)


@pytest.fixture(scope="session")
def belt_drive(belt_drive_dir):
    return load_package_dir(belt_drive_dir)
