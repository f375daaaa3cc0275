"""The export says whether a cylindrical frame sits on a peg or in a hole (the core's `hole`)."""
from __future__ import annotations

import json

import pytest


@pytest.mark.parametrize(("frame", "hole"), [
    ("small_rotor_body", False), ("housing_small_bore", True), ("big_rotor_body", False), ("housing_big_bore", True),
])
def test_compressor_cylinder_frames_say_peg_or_hole(repo_root, frame, hole):
    doc = json.loads((repo_root / "cad_samples/compressor/package/assembly.json").read_text())
    prim = next(f["primitive"] for f in doc["frames"] if f["name"] == frame)
    assert prim["type"] == "cylinder"
    assert prim["hole"] is hole


def test_every_insert_task_pairs_a_peg_with_a_hole(repo_root):
    for sample in ("compressor", "peg_board"):
        doc = json.loads((repo_root / f"cad_samples/{sample}/package/assembly.json").read_text())
        frames = {f["name"]: f for f in doc["frames"]}
        for task in (t for t in doc["tasks"] if t["type"] == "insert"):
            assert frames[task["moving_frame"]]["primitive"]["hole"] is False, task["name"]
            assert frames[task["fixed_frame"]]["primitive"]["hole"] is True, task["name"]
