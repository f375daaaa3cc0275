"""The liaison graph: tasks as edges, plus the contacts no task covers."""
from __future__ import annotations

import io

import networkx as nx

from assembly_service.planning import generated_stack, liaison_graph


def _edges(g):
    return {(e.kind, frozenset((e.a, e.b)), e.task) for e in g.edges}


def test_compressor_liaison_edges(compressor):
    pkg, meshes = compressor
    g = liaison_graph(pkg, meshes)
    assert {n.part: n.fixed for n in g.nodes} == {"fixture": True, "housing": True, "small_rotor": False,
                                                  "big_rotor": False, "lid": False}
    assert _edges(g) == {
        ("task", frozenset(("small_rotor", "housing")), "insert_littlerotor"),
        ("task", frozenset(("big_rotor", "housing")), "insert_bigrotor"),
        ("task", frozenset(("lid", "housing")), "place_lid"),
        # found in the assembled pose, covered by no task:
        ("contact", frozenset(("fixture", "housing")), None),  # the housing stands on the fixture
        ("contact", frozenset(("small_rotor", "lid")), None),  # the lid rests on the rotors' ends
        ("contact", frozenset(("big_rotor", "lid")), None),
    }
    for e in g.edges:
        assert e.uncovered == (e.kind == "contact")
        assert e.in_contact and e.distance <= g.contact_tolerance
    task_edges = {e.task: (e.a, e.b) for e in g.edges if e.kind == "task"}
    assert task_edges["insert_littlerotor"] == ("small_rotor", "housing")  # moving part first
    assert g.collision_queries > 0


def test_stack_liaison_edges_by_hand():
    pkg, meshes, _ = generated_stack(5)  # plate_0 (fixed), plates 1-2, pins 1-2
    g = liaison_graph(pkg, meshes)
    assert _edges(g) == {
        ("task", frozenset(("plate_1", "plate_0")), "place_plate_1"),
        ("task", frozenset(("plate_2", "plate_1")), "place_plate_2"),
        ("task", frozenset(("pin_1", "plate_0")), "insert_pin_1"),  # pin 1 stands on the base
        ("task", frozenset(("pin_2", "plate_1")), "insert_pin_2"),  # pin 2 stands on plate 1
        ("contact", frozenset(("pin_1", "plate_1")), None),  # pin 1 in plate 1's hole
        ("contact", frozenset(("pin_2", "plate_2")), None),  # pin 2 in plate 2's hole
        ("contact", frozenset(("pin_1", "plate_2")), None),  # plate 2 covers pin 1
    }


def test_task_edge_reports_a_gap_beyond_the_tolerance():
    pkg, meshes, _ = generated_stack(3)
    far = {**meshes, "plate_1": meshes["plate_1"].copy().apply_translation((0, 0, 0.01))}
    g = liaison_graph(pkg, far)
    edge = next(e for e in g.edges if e.task == "place_plate_1")
    assert not edge.in_contact and abs(edge.distance - 0.01) < 1e-6


def test_liaison_exports_parse(compressor):
    pkg, meshes = compressor
    g = liaison_graph(pkg, meshes)
    parsed = nx.read_graphml(io.BytesIO(g.to_graphml().encode()))
    assert not parsed.is_directed()
    assert parsed.number_of_nodes() == 5 and parsed.number_of_edges() == len(g.edges)
    kinds = sorted(d["kind"] for _, _, d in parsed.edges(data=True))
    assert kinds == ["contact"] * 3 + ["task"] * 3
    dot = g.to_dot()
    assert dot.startswith("graph") and '"fixture" -- "housing"' in dot and 'style="dashed"' in dot
