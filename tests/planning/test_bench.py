"""The planner benchmark runs its real paths (figures are not checked: tests never judge timings)."""
from __future__ import annotations

from assembly_service import bench


def test_precedence_figures_check_the_ground_truth():
    lines: list[str] = []
    out = bench.precedence_figures(9, lines.append)
    assert set(out) == {"precedence_9_s", "collision_queries_9", "precedence_9_all_pairs_s",
                        "collision_queries_9_all_pairs", "feasible_sequences_9"}
    assert 0 < out["collision_queries_9"] < out["collision_queries_9_all_pairs"]
    assert any("= ground truth" in line for line in lines)


def test_compressor_figures_go_through_the_asgi_app(compressor_dir, monkeypatch):
    monkeypatch.setattr(bench, "COMPRESSOR", compressor_dir)
    lines: list[str] = []
    out = bench.compressor_figures(lines.append, cold_runs=1, warm_runs=2)
    assert {"compressor_cold_ms", "compressor_warm_ms", "compressor_direct_ms"} <= set(out)
    assert all(out[k] > 0 for k in ("compressor_cold_ms", "compressor_warm_ms", "compressor_direct_ms"))
    assert any("cold run 1" in line for line in lines)


def test_sampled_baseline_finds_the_same_graph():
    out = bench.sampled_figures(7, lambda _line: None)
    assert out["precedence_7_sampled_matches_truth"] is True
    assert out["collision_queries_7_sampled"] > 100


def test_belt_drive_figures_go_through_the_asgi_app(belt_drive_dir, monkeypatch):
    monkeypatch.setattr(bench, "BELT_DRIVE", belt_drive_dir)
    lines: list[str] = []
    out = bench.belt_drive_figures(lines.append, cold_runs=1)
    assert set(out) == {"belt_drive_cold_ms", "belt_drive_direct_ms", "belt_drive_cold_runs_ms"}
    assert out["belt_drive_cold_ms"] > 0 and out["belt_drive_direct_ms"] > 0
    assert any("belt_drive cold run 1" in line for line in lines)
