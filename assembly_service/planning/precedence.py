"""The precedence graph, by virtual disassembly.

Starting from the assembled pose with every part in place, each task's moving part is swept along
the reverse of its assembly direction until it clears every other part's bounding box. A part it
meets on the way must be removed first, so that part's task comes *after* this one in assembly
(edge `before` = this task, `after` = the blocker's task). A blocker that no task moves (a fixed
part, or a part without a task) makes the task infeasible: `BlockedTaskError`; so does the task's
own mating part (its fixed part) when they interfere deeper than the tolerance.

Pairwise blocking with all parts in place is exact for one direction per task: in any order
consistent with the edges, every part in the way has already been removed when a part leaves.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Literal

import networkx as nx
import numpy as np
import trimesh
from pydantic import Field

from assembly_service.package.models import AssemblyPackage, Model
from assembly_service.planning import graphio
from assembly_service.planning.counting import EXACT_LIMIT, count_linear_extensions
from assembly_service.planning.errors import BlockedTaskError, PlanningError, PrecedenceCycleError
from assembly_service.planning.geometry import Scene, make_sweep, sweep_hits

SCHEMA_VERSION = "1.0"
MIN_SWEEP_TOLERANCE = 2e-4  # m
SWEEP_MARGIN = 1e-3  # m past the last bounding box
# Parts without a task are tried along these removal directions, in this order (as ASAP does).
AXIS_DIRECTIONS: tuple[tuple[float, float, float], ...] = ((0, 0, 1), (0, 0, -1), (1, 0, 0), (-1, 0, 0),
                                                           (0, 1, 0), (0, -1, 0))
# Screw threads engage their mating part by design; their own pair is not swept against.
OWN_PAIR_EXEMPT_TYPES = ("screw",)

Vec3 = list[float]
Progress = Callable[[float, str], None]


def sweep_tolerance(pkg: AssemblyPackage) -> float:
    """The erosion of a moving part: twice the chord error, at least 0.2 mm."""
    return max(2.0 * pkg.tessellation.linear_deflection, MIN_SWEEP_TOLERANCE)



class PrecedenceNode(Model):
    task: str
    moving_part: str
    removal_direction: Vec3 = Field(description="reverse of the assembly direction, assembly frame")


class PrecedenceEdge(Model):
    before: str = Field(description="task done first")
    after: str = Field(description="task done later")
    reason: Literal["blocking", "user"]
    blocking_part: str | None = Field(default=None, description="the part of `after` that blocks `before`'s removal")
    direction: Vec3 | None = Field(default=None, description="the removal direction that is blocked, assembly frame")
    user: bool = Field(default=False, description="the package also gives this precedence")
    detail: str


class PrecedenceConflict(Model):
    before: str
    after: str
    detail: str
    geometric_path: list[str] = Field(description="tasks from `after` to `before` that the geometry forces")


class DirectionBlockers(Model):
    direction: Vec3
    blocked_by: list[str]


class UntaskedPart(Model):
    """A movable part that no task places: present from the start, with the axis directions it could leave by."""

    part: str
    free_directions: list[Vec3]
    directions: list[DirectionBlockers]


class PrecedenceGraph(Model):
    schema_version: Literal["1.0"] = SCHEMA_VERSION
    assembly: str
    nodes: list[PrecedenceNode]
    edges: list[PrecedenceEdge]
    conflicts: list[PrecedenceConflict] = Field(description="user precedences the geometry contradicts; not merged")
    untasked_parts: list[UntaskedPart] = []
    feasible_sequences: int | float = Field(description="number of task orders consistent with the edges")
    feasible_sequences_exact: bool
    feasible_sequences_method: str
    feasible_sequences_rel_stderr: float | None = Field(default=None, description="of an estimate")
    collision_queries: int = Field(description="narrow-phase queries run: python-fcl collide calls, plus one "
                                   "containment ray test per obstacle whose surface the sweep does not cross")
    candidate_pairs: int = Field(description="(moving part, obstacle) pairs left by the AABB broad phase")
    all_pairs: int = Field(description="(moving part, obstacle) pairs without a broad phase")
    sweep_tolerance: float = Field(description="erosion of the moving part, m")
    warnings: list[str] = []

    def predecessors(self, task: str) -> set[str]:
        return {e.before for e in self.edges if e.after == task}

    def pairs(self) -> set[tuple[str, str]]:
        return {(e.before, e.after) for e in self.edges}

    def _nodes(self):
        return [(n.task, {"moving_part": n.moving_part, "removal_direction": n.removal_direction}) for n in self.nodes]

    def _edges(self):
        return [(e.before, e.after, {"reason": e.reason, "blocking_part": e.blocking_part,
                                     "direction": e.direction, "user": e.user, "detail": e.detail})
                for e in self.edges]

    def to_graphml(self) -> str:
        return graphio.to_graphml(self._nodes(), self._edges(), directed=True,
                                  graph={"assembly": self.assembly, "feasible_sequences": self.feasible_sequences,
                                         "feasible_sequences_exact": self.feasible_sequences_exact})

    def to_dot(self) -> str:
        edges = [(a, b, {"label": attrs["blocking_part"] or "user", "reason": attrs["reason"]})
                 for a, b, attrs in self._edges()]
        return graphio.to_dot(f"precedence {self.assembly}", self._nodes(), edges, directed=True)


def precedence_graph(pkg: AssemblyPackage, meshes: Mapping[str, trimesh.Trimesh], *,
                     progress: Progress | None = None, tolerance: float | None = None,
                     broad_phase: bool = True, exact_limit: int = EXACT_LIMIT,
                     scene: Scene | None = None) -> PrecedenceGraph:
    """Virtual disassembly of every task, merged with the package's user precedences."""
    tol = sweep_tolerance(pkg) if tolerance is None else tolerance
    scene = scene or Scene.build(pkg, meshes)
    start_queries = scene.queries
    report = progress or (lambda _f, _m: None)
    movers: dict[str, str] = {}
    for t in pkg.tasks:
        if t.moving_part in movers:
            raise PlanningError(f"part '{t.moving_part}' is the moving part of tasks '{movers[t.moving_part]}' and "
                                f"'{t.name}'; one task per moving part is supported")
        movers[t.moving_part] = t.name
    static = [p.name for p in pkg.parts if p.name not in movers]
    counts = {"candidates": 0, "all": 0}
    steps = len(pkg.tasks) + sum(1 for p in pkg.parts if not p.fixed and p.name not in movers)
    done = 0

    edges: list[PrecedenceEdge] = []
    nodes: list[PrecedenceNode] = []
    for t in pkg.tasks:
        report(done / max(steps, 1), f"sweeping task '{t.name}' ({t.moving_part})")
        removal = -np.asarray(t.assembly_direction, dtype=float)
        exempt = {t.fixed_part} if t.type in OWN_PAIR_EXEMPT_TYPES else set()
        blockers = _blockers(scene, t.moving_part, removal, tol, broad_phase, exempt, counts)
        nodes.append(PrecedenceNode(task=t.name, moving_part=t.moving_part, removal_direction=_vec(removal)))
        # A blocker that never moves, or the task's own mating part (whose frame the task needs in place).
        stuck = [b for b in blockers if b in static or b == t.fixed_part]
        if stuck:
            free = [list(d) for d in AXIS_DIRECTIONS  # a hint for the user, as ASAP would search
                    if not _blockers(scene, t.moving_part, np.asarray(d, dtype=float), tol, broad_phase, exempt, counts)]
            raise BlockedTaskError(t.name, t.moving_part, stuck, removal, mate=t.fixed_part, free_directions=free)
        for b in blockers:
            edges.append(PrecedenceEdge(
                before=t.name, after=movers[b], reason="blocking", blocking_part=b, direction=_vec(removal),
                detail=f"'{t.moving_part}' cannot leave along {_fmt(removal)} while '{b}' is in place"))
        done += 1

    untasked: list[UntaskedPart] = []
    warnings: list[str] = []
    for p in pkg.parts:
        if p.fixed or p.name in movers:
            continue
        report(done / max(steps, 1), f"trying part '{p.name}' (no task) along the axes")
        dirs = []
        for d in AXIS_DIRECTIONS:
            blocked = _blockers(scene, p.name, np.asarray(d, dtype=float), tol, broad_phase, set(), counts)
            dirs.append(DirectionBlockers(direction=[float(c) for c in d], blocked_by=blocked))
        free = [x.direction for x in dirs if not x.blocked_by]
        untasked.append(UntaskedPart(part=p.name, free_directions=free, directions=dirs))
        warnings.append(f"part '{p.name}' is neither fixed nor moved by a task: it is taken as present from the start"
                        + (f"; it could leave along {', '.join(_fmt(np.array(f)) for f in free)}" if free
                           else "; it cannot leave along any axis direction"))
        done += 1

    edges, conflicts = _merge_user(pkg, edges)
    _check_acyclic(pkg, edges)
    index = {t.name: i for i, t in enumerate(pkg.tasks)}
    counted = count_linear_extensions(len(pkg.tasks), [(index[e.before], index[e.after]) for e in edges],
                                      exact_limit=exact_limit)
    warnings += [c.detail for c in conflicts]
    report(1.0, "precedence graph done")
    return PrecedenceGraph(
        assembly=pkg.name, nodes=nodes, edges=edges, conflicts=conflicts, untasked_parts=untasked,
        feasible_sequences=counted.count, feasible_sequences_exact=counted.exact,
        feasible_sequences_method=counted.method, feasible_sequences_rel_stderr=counted.rel_stderr,
        collision_queries=scene.queries - start_queries, candidate_pairs=counts["candidates"],
        all_pairs=counts["all"], sweep_tolerance=tol, warnings=warnings)


def _blockers(scene: Scene, part: str, removal: np.ndarray, tol: float, broad_phase: bool,
              exempt: set[str], counts: dict[str, int]) -> list[str]:
    g = scene.parts[part]
    length = scene.sweep_length(part, removal, SWEEP_MARGIN)
    sweep = make_sweep(g, removal, length, tol)
    others = [n for n in scene.parts if n != part]
    candidates = scene.overlapping(sweep.lo, sweep.hi, exclude=part) if broad_phase else others
    candidates = [c for c in candidates if c not in exempt]
    counts["all"] += len(others)
    counts["candidates"] += len(candidates)
    return [c for c in candidates if sweep_hits(scene, sweep, c)]


def _merge_user(pkg: AssemblyPackage, edges: list[PrecedenceEdge]) -> tuple[list[PrecedenceEdge], list[PrecedenceConflict]]:
    """Add the package's precedences; one the geometry contradicts is reported as a conflict, not merged."""
    geo = nx.DiGraph()
    geo.add_nodes_from(t.name for t in pkg.tasks)
    geo.add_edges_from((e.before, e.after) for e in edges)
    by_pair = {(e.before, e.after): e for e in edges}
    merged = list(edges)
    conflicts: list[PrecedenceConflict] = []
    for pr in pkg.precedence:
        if (pr.before, pr.after) in by_pair:
            by_pair[(pr.before, pr.after)].user = True
            continue
        if pr.before == pr.after:
            conflicts.append(PrecedenceConflict(before=pr.before, after=pr.after, geometric_path=[pr.before],
                                                detail=f"user precedence '{pr.before}' before itself is ignored"))
            continue
        if nx.has_path(geo, pr.after, pr.before):
            path = nx.shortest_path(geo, pr.after, pr.before)
            conflicts.append(PrecedenceConflict(
                before=pr.before, after=pr.after, geometric_path=path,
                detail=f"user precedence '{pr.before}' before '{pr.after}' conflicts with the geometry, which needs "
                       f"{' before '.join(repr(p) for p in path)}; the user precedence is not merged"))
            continue
        edge = PrecedenceEdge(before=pr.before, after=pr.after, reason="user", user=True,
                              detail=f"given by the package ({pr.reason})")
        by_pair[(pr.before, pr.after)] = edge
        merged.append(edge)
    return merged, conflicts


def _check_acyclic(pkg: AssemblyPackage, edges: list[PrecedenceEdge]) -> None:
    g = nx.DiGraph()
    g.add_nodes_from(t.name for t in pkg.tasks)
    for e in edges:
        g.add_edge(e.before, e.after, edge=e)
    try:
        cycle = nx.find_cycle(g)
    except nx.NetworkXNoCycle:
        return
    tasks = [a for a, _b in cycle]
    parts: list[str] = []
    for a, b in cycle:
        e: PrecedenceEdge = g.edges[a, b]["edge"]
        for p in (pkg.task(a).moving_part, e.blocking_part):
            if p and p not in parts:
                parts.append(p)
    detail = "; ".join(g.edges[a, b]["edge"].detail for a, b in cycle)
    raise PrecedenceCycleError(tasks, parts, detail)


def _vec(v: np.ndarray) -> Vec3:
    return [float(c) + 0.0 for c in v]


def _fmt(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{c:g}" for c in v) + ")"
