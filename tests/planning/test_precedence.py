"""Precedence by virtual disassembly, on the samples and on packages built for one behaviour each."""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from assembly_service.planning import (BlockedTaskError, PrecedenceCycleError, generated_stack, precedence_graph)
from assembly_service.planning.counting import count_linear_extensions
from assembly_service.planning.generated import stack_ground_truth
from tests.planning.builders import box_part, package, place_task, rebuild

UP = [0.0, 0.0, 1.0]


def test_compressor_lid_after_both_rotors_rotors_in_either_order(compressor):
    pkg, meshes = compressor
    geometric = rebuild(pkg, precedence=[])  # the geometry alone, without the package's user precedences
    g = precedence_graph(geometric, meshes)
    assert g.pairs() == {("insert_littlerotor", "place_lid"), ("insert_bigrotor", "place_lid")}
    for e in g.edges:
        assert e.reason == "blocking" and e.blocking_part == "lid" and e.direction == UP
        assert not e.user
    assert g.feasible_sequences == 2 and g.feasible_sequences_exact
    assert g.conflicts == [] and g.untasked_parts == []
    assert {n.task: n.removal_direction for n in g.nodes} == {t.name: UP for t in pkg.tasks}
    assert 0 < g.collision_queries and g.candidate_pairs <= g.all_pairs


def test_compressor_user_precedences_agree_and_are_marked(compressor):
    pkg, meshes = compressor
    assert pkg.precedence, "the sample gives the rotors-before-lid precedences"
    g = precedence_graph(pkg, meshes)
    assert g.pairs() == {("insert_littlerotor", "place_lid"), ("insert_bigrotor", "place_lid")}
    assert all(e.user and e.reason == "blocking" for e in g.edges)
    assert g.conflicts == []


def test_compressor_own_bore_contact_does_not_block_but_a_fixed_lid_does(compressor):
    pkg, meshes = compressor
    # The rotors sit in their bores at 0.08-0.1 mm clearance: that contact is allowed (no error above).
    # Make the lid a fixed part without a task: now nothing can take it away, and both rotors are stuck.
    parts = [{**p.model_dump(mode="json"), "fixed": p.name == "lid" or p.fixed} for p in pkg.parts]
    tasks = [t.model_dump(mode="json") for t in pkg.tasks if t.name != "place_lid"]
    blocked = rebuild(pkg, parts=parts, tasks=tasks, precedence=[])
    with pytest.raises(BlockedTaskError) as info:
        precedence_graph(blocked, meshes)
    err = info.value
    assert err.task == "insert_littlerotor" and err.part == "small_rotor" and err.blockers == ["lid"]
    assert err.direction == UP
    assert "insert_littlerotor" in str(err) and "'lid'" in str(err)
    assert err.free_directions == []  # in its bore under a fixed lid, no axis direction is free either


def test_blocked_task_suggests_the_free_axis_directions():
    # A block placed downwards under a fixed roof, but free to slide out sideways along +x.
    base, base_mesh = box_part("base", (-0.05, -0.05, -0.01), (0.05, 0.05, 0.0), fixed=True)
    roof, roof_mesh = box_part("roof", (-0.05, -0.05, 0.02), (0.05, 0.05, 0.03), fixed=True)
    wall, wall_mesh = box_part("wall", (-0.03, -0.05, 0.0), (-0.02, 0.05, 0.02), fixed=True)
    block, block_mesh = box_part("block", (-0.02, -0.01, 0.0), (0.0, 0.01, 0.02))
    task, frames = place_task("place_block", "block", "base", (0.0, 0.0, -1.0))
    pkg = package("roofed", [base, roof, wall, block], [task], frames)
    with pytest.raises(BlockedTaskError) as info:
        precedence_graph(pkg, {"base": base_mesh, "roof": roof_mesh, "wall": wall_mesh, "block": block_mesh})
    err = info.value
    assert err.blockers == ["roof"] and err.direction == UP
    assert sorted(map(tuple, err.free_directions)) == [(0.0, -1.0, 0.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)]
    assert "could leave along" in str(err)


def test_generated_stack_30_equals_ground_truth():
    pkg, meshes, truth = generated_stack(30)
    assert len(pkg.parts) == 30 and len(pkg.tasks) == 29
    g = precedence_graph(pkg, meshes)
    assert g.pairs() == truth
    assert truth == stack_ground_truth(30) and len(truth) > 100
    # 29 tasks, but a narrow graph: counted exactly over its order ideals, and equal to a count by levels.
    assert g.feasible_sequences_exact and "ideals" in g.feasible_sequences_method
    assert g.feasible_sequences == _count_by_brute_recursion(pkg, truth)
    # The broad phase only skips pairs that cannot meet: same graph, fewer narrow-phase pairs.
    naive = precedence_graph(pkg, meshes, broad_phase=False)
    assert naive.pairs() == truth
    assert g.candidate_pairs < naive.candidate_pairs == naive.all_pairs == 29 * 29
    assert g.collision_queries < naive.collision_queries


def _count_by_brute_recursion(pkg, truth):
    """Orders counted by plain memoised recursion on the set of remaining tasks (an independent check)."""
    import functools

    names = [t.name for t in pkg.tasks]
    preds = {n: {a for a, b in truth if b == n} for n in names}

    @functools.lru_cache(maxsize=None)
    def ways(done: frozenset) -> int:
        if len(done) == len(names):
            return 1
        return sum(ways(done | {n}) for n in names if n not in done and preds[n] <= done)

    return ways(frozenset())


def test_generated_stack_small_has_exact_count_matching_brute_force():
    pkg, meshes, truth = generated_stack(7)
    g = precedence_graph(pkg, meshes)
    assert g.pairs() == truth
    names = [t.name for t in pkg.tasks]
    brute = sum(1 for order in itertools.permutations(names)
                if all(order.index(a) < order.index(b) for a, b in truth))
    assert g.feasible_sequences_exact and g.feasible_sequences == brute


def _pushing_pair(precedence=()):
    """Two blocks side by side, each assembled towards the other: each is in the other's way."""
    base, base_mesh = box_part("base", (-0.1, -0.05, -0.02), (0.1, 0.05, 0.0), fixed=True)
    a, a_mesh = box_part("block_a", (-0.04, -0.02, 0.0), (0.0, 0.02, 0.03))
    b, b_mesh = box_part("block_b", (0.0, -0.02, 0.0), (0.04, 0.02, 0.03))
    ta, fa = place_task("place_a", "block_a", "base", (-1.0, 0.0, 0.0))  # leaves along +x, into block_b
    tb, fb = place_task("place_b", "block_b", "base", (1.0, 0.0, 0.0))  # leaves along -x, into block_a
    pkg = package("pushing_pair", [base, a, b], [ta, tb], fa + fb, precedence)
    return pkg, {"base": base_mesh, "block_a": a_mesh, "block_b": b_mesh}


def test_cycle_names_tasks_and_parts():
    pkg, meshes = _pushing_pair()
    with pytest.raises(PrecedenceCycleError) as info:
        precedence_graph(pkg, meshes)
    err = info.value
    assert sorted(err.tasks) == ["place_a", "place_b"]
    assert sorted(err.parts) == ["block_a", "block_b"]
    assert "place_a" in str(err) and "block_b" in str(err)


def test_user_precedence_is_merged_and_narrows_the_count():
    pkg, meshes, truth = generated_stack(7)
    # pin 2 and pin 3 do not block each other; the user orders them anyway.
    assert ("insert_pin_2", "insert_pin_3") not in truth and ("insert_pin_3", "insert_pin_2") not in truth
    user = rebuild(pkg, precedence=[{"before": "insert_pin_3", "after": "insert_pin_2", "reason": "user"}])
    free = precedence_graph(pkg, meshes)
    g = precedence_graph(user, meshes)
    merged = [e for e in g.edges if e.reason == "user"]
    assert [(e.before, e.after) for e in merged] == [("insert_pin_3", "insert_pin_2")]
    assert merged[0].user and merged[0].blocking_part is None
    assert g.pairs() == truth | {("insert_pin_3", "insert_pin_2")}
    assert 0 < g.feasible_sequences < free.feasible_sequences
    assert g.conflicts == []


def test_user_precedence_against_the_geometry_is_reported_not_merged():
    pkg, meshes, truth = generated_stack(7)
    user = rebuild(pkg, precedence=[{"before": "place_plate_3", "after": "place_plate_1", "reason": "user"}])
    g = precedence_graph(user, meshes)
    assert g.pairs() == truth  # the geometry stands
    assert len(g.conflicts) == 1
    c = g.conflicts[0]
    assert (c.before, c.after) == ("place_plate_3", "place_plate_1")
    assert c.geometric_path[0] == "place_plate_1" and c.geometric_path[-1] == "place_plate_3"
    assert any("place_plate_3" in w and "conflicts with the geometry" in w for w in g.warnings)


def test_user_precedences_that_close_a_cycle_raise():
    pkg, meshes, _ = generated_stack(7)
    user = rebuild(pkg, precedence=[{"before": "insert_pin_2", "after": "insert_pin_3"},
                                    {"before": "insert_pin_3", "after": "insert_pin_2"}])
    with pytest.raises(PrecedenceCycleError) as info:
        precedence_graph(user, meshes)
    assert sorted(info.value.tasks) == ["insert_pin_2", "insert_pin_3"]
    assert sorted(info.value.parts) == ["pin_2", "pin_3"]


def test_part_without_task_is_tried_along_the_axes():
    pkg, meshes, truth = generated_stack(5)
    # A loose block standing on the floor against plate_0's +x side: it cannot leave along -x.
    loose, loose_mesh = box_part("loose_block", (0.05, -0.01, 0.0), (0.07, 0.01, 0.01))
    with_loose = rebuild(pkg, parts=[p.model_dump(mode="json") for p in pkg.parts] + [loose])
    g = precedence_graph(with_loose, {**meshes, "loose_block": loose_mesh})
    assert g.pairs() == truth
    [u] = g.untasked_parts
    assert u.part == "loose_block"
    blocked = {tuple(d.direction): d.blocked_by for d in u.directions}
    assert blocked[(-1.0, 0.0, 0.0)] == ["plate_0"]
    assert [0.0, 0.0, 1.0] in u.free_directions and [1.0, 0.0, 0.0] in u.free_directions
    assert [-1.0, 0.0, 0.0] not in u.free_directions
    assert any("loose_block" in w for w in g.warnings)


def test_progress_is_reported_to_completion():
    pkg, meshes, _ = generated_stack(5)
    seen: list[tuple[float, str]] = []
    precedence_graph(pkg, meshes, progress=lambda f, m: seen.append((f, m)))
    fractions = [f for f, _ in seen]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0 and fractions[0] == 0.0
    assert any("place_plate_1" in m for _, m in seen)


def test_graph_exports_parse():
    import networkx as nx

    pkg, meshes, truth = generated_stack(5)
    g = precedence_graph(pkg, meshes)
    import io

    parsed = nx.read_graphml(io.BytesIO(g.to_graphml().encode()))
    assert parsed.is_directed() and set(parsed.edges()) == truth
    dot = g.to_dot()
    assert dot.startswith("digraph") and all(f'"{a}" -> "{b}"' in dot for a, b in truth)


@pytest.mark.parametrize("seed", range(5))
def test_exact_count_matches_brute_force_on_random_dags(seed):
    rng = np.random.default_rng(seed)
    n = 7
    edges = [(a, b) for a in range(n) for b in range(a + 1, n) if rng.random() < 0.3]
    brute = sum(1 for p in itertools.permutations(range(n)) if all(p.index(a) < p.index(b) for a, b in edges))
    by_subsets = count_linear_extensions(n, edges)
    by_ideals = count_linear_extensions(n, edges, exact_limit=0)
    assert by_subsets.exact and by_subsets.count == brute and "subsets" in by_subsets.method
    assert by_ideals.exact and by_ideals.count == brute and "ideals" in by_ideals.method


def test_estimated_count_is_close_to_exact_when_the_exact_count_is_too_wide():
    rng = np.random.default_rng(3)
    n = 13
    edges = [(a, b) for a in range(n) for b in range(a + 1, n) if rng.random() < 0.25]
    exact = count_linear_extensions(n, edges, exact_limit=13)
    est = count_linear_extensions(n, edges, exact_limit=12, ideal_budget=5, samples=2000)
    assert exact.exact and not est.exact and "estimated" in est.method
    assert est.rel_stderr is not None and 0 < est.rel_stderr < 0.1
    assert abs(est.count - exact.count) / exact.count < max(4 * est.rel_stderr, 0.05)
    # An antichain: every random path sees n, n-1, ..., 1 choices, so the estimate is exactly n!.
    free = count_linear_extensions(n, [], exact_limit=12, ideal_budget=5)
    assert not free.exact and free.count == pytest.approx(6227020800.0) and free.rel_stderr == pytest.approx(0.0)


def _rotated(pkg, R):
    """The same assembly turned by R in the assembly frame: placements and assembly directions."""
    from skills.world import matrix_to_wxyz, pose_matrix

    parts = []
    for p in pkg.parts:
        d = p.model_dump(mode="json")
        T = np.eye(4)
        T[:3, :3] = R
        T = T @ pose_matrix(p.placement.xyz, p.placement.wxyz)
        d["placement"] = {"xyz": [float(c) for c in T[:3, 3]], "wxyz": matrix_to_wxyz(T[:3, :3]), "relative_to": "assembly"}
        parts.append(d)
    tasks = []
    for t in pkg.tasks:
        d = t.model_dump(mode="json")
        v = R @ np.asarray(t.assembly_direction)
        d["assembly_direction"] = [float(c) for c in v / np.linalg.norm(v)]
        tasks.append(d)
    return rebuild(pkg, parts=parts, tasks=tasks)


def test_turning_the_whole_assembly_changes_nothing_relative():
    from scipy.spatial.transform import Rotation

    from assembly_service.planning import make_plan

    pkg, meshes, truth = generated_stack(7)
    R = Rotation.from_rotvec([0.3, -1.1, 0.7]).as_matrix()
    turned = _rotated(pkg, R)
    g = precedence_graph(turned, meshes)
    assert g.pairs() == truth
    for n in g.nodes:
        assert np.allclose(n.removal_direction, R @ np.array(UP), atol=1e-9)
    a = {e.task: e.application_parameters for e in make_plan(pkg, meshes, precedence_graph(pkg, meshes)).entries}
    b = {e.task: e.application_parameters for e in make_plan(turned, meshes, g).entries}
    for task, app in a.items():
        assert np.allclose(app.direction_in_fixed_frame, b[task].direction_in_fixed_frame, atol=1e-9)
        assert np.allclose(app.prehole_pose.xyz, b[task].prehole_pose.xyz, atol=1e-9)
        assert np.allclose(np.abs(app.prehole_pose.wxyz), np.abs(b[task].prehole_pose.wxyz), atol=1e-9)


def test_pin_too_thick_for_its_hole_is_blocked_by_its_own_mate():
    import trimesh

    pkg, meshes, _ = generated_stack(5)
    tasks = [t.model_dump(mode="json") for t in pkg.tasks]
    for t in tasks:  # pin 1 annotated as going into plate 1's hole (its mate), not onto plate 0
        if t["name"] == "insert_pin_1":
            t.update(fixed_part="plate_1", fixed_frame="plate_1_hole")
    pkg = rebuild(pkg, tasks=tasks)
    fat = trimesh.creation.cylinder(radius=0.0045, height=0.01, sections=32)  # hole half-width is 4.1 mm
    fat.apply_translation((0, 0, 0.005))
    with pytest.raises(BlockedTaskError) as info:
        precedence_graph(pkg, {**meshes, "pin_1": fat})
    err = info.value
    assert err.task == "insert_pin_1" and err.mate == "plate_1" and "plate_1" in err.blockers
    assert "own mating part 'plate_1'" in str(err)


def test_estimate_of_a_huge_count_does_not_overflow():
    big = count_linear_extensions(200, [], ideal_budget=5, samples=3)
    assert isinstance(big.count, int) and len(str(big.count)) == len(str(math.factorial(200)))
