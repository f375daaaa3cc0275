"""The liaison graph: parts as nodes; tasks, and contacts in the assembled pose, as edges."""
from __future__ import annotations

from collections.abc import Mapping
from typing import Literal

import trimesh
from pydantic import Field

from assembly_service.package.models import AssemblyPackage, Model
from assembly_service.planning import graphio
from assembly_service.planning.geometry import Scene

SCHEMA_VERSION = "1.0"
MIN_CONTACT_TOLERANCE = 1e-4  # m


def contact_tolerance(pkg: AssemblyPackage) -> float:
    """Two parts are in contact when their meshes are closer than this: twice the chord error, at least 0.1 mm."""
    return max(2.0 * (pkg.tessellation.linear_deflection or 0.0), MIN_CONTACT_TOLERANCE)



class LiaisonNode(Model):
    part: str
    fixed: bool
    moved_by: list[str] = Field(description="tasks whose moving part this is")


class LiaisonEdge(Model):
    a: str = Field(description="for a task edge, the moving part")
    b: str = Field(description="for a task edge, the fixed part")
    kind: Literal["task", "contact"]
    task: str | None = Field(default=None, description="the task this edge is, for kind 'task'")
    task_type: Literal["insert", "place", "screw"] | None = None
    in_contact: bool = Field(description="the meshes touch (distance <= contact_tolerance) in the assembled pose")
    distance: float = Field(ge=0, description="mesh distance in the assembled pose, m; 0 when they touch or overlap")
    uncovered: bool = Field(description="a contact that no task covers")


class LiaisonGraph(Model):
    schema_version: Literal["1.0"] = SCHEMA_VERSION
    assembly: str
    contact_tolerance: float = Field(description="m")
    nodes: list[LiaisonNode]
    edges: list[LiaisonEdge]
    collision_queries: int

    def _nodes(self):
        return [(n.part, {"fixed": n.fixed, "moved_by": ",".join(n.moved_by)}) for n in self.nodes]

    def _edges(self):
        return [(e.a, e.b, {"kind": e.kind, "task": e.task, "task_type": e.task_type, "in_contact": e.in_contact,
                            "distance": e.distance, "uncovered": e.uncovered}) for e in self.edges]

    def to_graphml(self) -> str:
        return graphio.to_graphml(self._nodes(), self._edges(), directed=False,
                                  graph={"assembly": self.assembly, "contact_tolerance": self.contact_tolerance})

    def to_dot(self) -> str:
        edges = [(a, b, {**attrs, "label": attrs["task"] or "contact",
                         "style": "dashed" if attrs["uncovered"] else "solid"}) for a, b, attrs in self._edges()]
        return graphio.to_dot(f"liaison {self.assembly}", self._nodes(), edges, directed=False)


def liaison_graph(pkg: AssemblyPackage, meshes: Mapping[str, trimesh.Trimesh], *,
                  tolerance: float | None = None, scene: Scene | None = None) -> LiaisonGraph:
    """Tasks as edges, plus every pair of parts in contact (python-fcl distance <= tolerance) that no task covers."""
    tol = contact_tolerance(pkg) if tolerance is None else tolerance
    scene = scene or Scene.build(pkg, meshes)
    start = scene.queries
    names = [p.name for p in pkg.parts]
    distances: dict[frozenset[str], float] = {}
    for i, a in enumerate(names):
        ga = scene.parts[a]
        for b in scene.overlapping(ga.lo, ga.hi, exclude=a, pad=tol):
            if names.index(b) <= i:
                continue
            gb = scene.parts[b]
            d = 0.0 if scene.collide(ga.obj, gb.obj) else scene.distance(ga.obj, gb.obj)
            distances[frozenset((a, b))] = max(d, 0.0)
    edges: list[LiaisonEdge] = []
    covered: set[frozenset[str]] = set()
    for t in pkg.tasks:
        pair = frozenset((t.moving_part, t.fixed_part))
        covered.add(pair)
        d = distances.get(pair)
        if d is None:  # AABBs farther apart than the tolerance: measure anyway, the edge reports it
            d = max(scene.distance(scene.parts[t.moving_part].obj, scene.parts[t.fixed_part].obj), 0.0)
        edges.append(LiaisonEdge(a=t.moving_part, b=t.fixed_part, kind="task", task=t.name, task_type=t.type,
                                 in_contact=d <= tol, distance=d, uncovered=False))
    for a in names:
        for b in names:
            pair = frozenset((a, b))
            if names.index(a) < names.index(b) and pair in distances and pair not in covered and distances[pair] <= tol:
                edges.append(LiaisonEdge(a=a, b=b, kind="contact", in_contact=True, distance=distances[pair],
                                         uncovered=True))
    nodes = [LiaisonNode(part=p.name, fixed=p.fixed, moved_by=[t.name for t in pkg.tasks if t.moving_part == p.name])
             for p in pkg.parts]
    return LiaisonGraph(assembly=pkg.name, contact_tolerance=tol, nodes=nodes, edges=edges,
                        collision_queries=scene.queries - start)
