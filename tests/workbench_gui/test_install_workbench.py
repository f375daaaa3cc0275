"""`arbench install-workbench`: where it puts the workbench, and that FreeCAD then finds it."""
from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from assembly_service.cli import install_workbench as iw
from assembly_service.cli import main
from tests.workbench_gui.runner import clean_env


def test_link_install_points_at_the_checkout(tmp_path):
    target = iw.install(tmp_path / "Mod")
    assert target == tmp_path / "Mod" / "ARBench"
    assert target.is_symlink() and target.resolve() == iw.WORKBENCH_SOURCE
    assert iw.install(tmp_path / "Mod") == target  # installing again is harmless
    assert [p.name for p in (tmp_path / "Mod").iterdir()] == ["ARBench"]  # no staging left behind


def test_copy_install_replaces_a_link_and_leaves_caches_out(tmp_path):
    iw.install(tmp_path / "Mod")
    target = iw.install(tmp_path / "Mod", copy=True)
    assert target.is_dir() and not target.is_symlink()
    for name in ("Init.py", "InitGui.py", "package.xml", "gui/view_providers.py", "resources/icons/ARBench.svg"):
        assert (target / name).is_file(), name
    assert not list(target.rglob("__pycache__"))
    again = iw.install(tmp_path / "Mod")  # and a link replaces the copy
    assert again.is_symlink()


def test_refuses_to_overwrite_a_foreign_folder(tmp_path):
    foreign = tmp_path / "Mod" / "ARBench"
    foreign.mkdir(parents=True)
    (foreign / "precious.txt").write_text("mine")
    with pytest.raises(iw.InstallError, match="not an ARBench install"):
        iw.install(tmp_path / "Mod")
    assert (foreign / "precious.txt").read_text() == "mine"


def test_cli_installs_into_the_given_mod_dir(tmp_path, capsys):
    assert main(["install-workbench", "--mod-dir", str(tmp_path / "Mod"), "--copy"]) == 0
    assert "copied to" in capsys.readouterr().out
    assert (tmp_path / "Mod" / "ARBench" / "InitGui.py").is_file()


def test_cli_json_output(tmp_path, capsys):
    assert main(["install-workbench", "--mod-dir", str(tmp_path / "Mod"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["target"] == str(tmp_path / "Mod" / "ARBench") and out["mode"] == "link"
    assert out["mod_dir_from"] == "--mod-dir" and Path(out["source"]) == iw.WORKBENCH_SOURCE


def test_without_freecad_the_platform_default_is_used(tmp_path):
    env = {"HOME": str(tmp_path), "PATH": ""}
    mod_dir, how = iw.locate_mod_dir(str(tmp_path / "no-such-freecadcmd"), env=env)
    assert mod_dir == tmp_path / ".local" / "share" / "FreeCAD" / "Mod" and "default" in how


def test_cli_reports_a_failure(tmp_path, capsys):
    (tmp_path / "Mod" / "ARBench").mkdir(parents=True)
    assert main(["install-workbench", "--mod-dir", str(tmp_path / "Mod")]) == 1
    assert "not an ARBench install" in capsys.readouterr().err


@pytest.mark.parametrize(("version", "env", "platform", "expected"), [
    ((0, 20), {"HOME": "/h"}, "linux", "/h/.local/share/FreeCAD/Mod"),
    ((1, 0), {"HOME": "/h", "XDG_DATA_HOME": "/x"}, "linux", "/x/FreeCAD/Mod"),
    ((1, 1), {"HOME": "/h"}, "linux", "/h/.local/share/FreeCAD/v1-1/Mod"),
    ((1, 1), {"HOME": "/h"}, "darwin", "/h/Library/Application Support/FreeCAD/v1-1/Mod"),
    ((1, 0), {"HOME": "/h", "APPDATA": "/a"}, "win32", "/a/FreeCAD/Mod"),
    ((0, 20), {"HOME": "/h", "FREECAD_USER_HOME": "/u"}, "linux", "/u/Mod"),
])
def test_fallback_rules(version, env, platform, expected):
    assert iw.fallback_mod_dir(version, env=env, platform=platform) == Path(expected)


@pytest.mark.freecad
def test_default_mod_dir_is_what_freecad_reports(freecadcmd, tmp_path):
    env = clean_env(tmp_path)
    assert iw.default_mod_dir(freecadcmd, env=env) == tmp_path / ".local" / "share" / "FreeCAD" / "Mod"


@pytest.mark.freecad
def test_headless_freecad_finds_the_linked_workbench_and_its_core(freecadcmd, tmp_path):
    env = clean_env(tmp_path)
    target = iw.install(iw.default_mod_dir(freecadcmd, env=env))
    probe = ("import arbench_workbench, arbench_workbench.core as core; "
             "print('PKG=' + arbench_workbench.__path__[0]); print('CORE=' + str(callable(core.make_feature_frame)))")
    out = subprocess.run([freecadcmd, "-c", probe], env=env, cwd=tmp_path, capture_output=True, text=True,
                         timeout=120).stdout
    assert "PKG={}".format(target) in out, out
    assert "CORE=True" in out, out


@pytest.mark.freecad
def test_package_xml_is_valid_addon_metadata(freecad):
    meta = freecad.Metadata(str(iw.WORKBENCH_SOURCE / "package.xml"))
    assert meta.Name == "ARBench"
    assert meta.FreeCADMin == "0.20.0"
    (workbench,) = meta.Content["workbench"]
    assert (workbench.Classname, workbench.Subdirectory) == ("ARBenchWorkbench", "./")
    assert (iw.WORKBENCH_SOURCE / meta.Icon).is_file()
    assert (iw.WORKBENCH_SOURCE / workbench.Icon).is_file()
