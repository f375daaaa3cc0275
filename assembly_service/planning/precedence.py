"""The precedence graph: parts out of each other's way (virtual disassembly), and held up (support).

Blocking: starting from the assembled pose with every part in place, each task's moving part is swept
along the reverse of its assembly direction until it clears every other part's bounding box. A part
it meets on the way must be removed first, so that part's task comes *after* this one in assembly
(edge `before` = this task, `after` = the blocker's task). A blocker that no task moves (a fixed
part, or a part without a task) makes the task infeasible: `BlockedTaskError`; so does the task's
own mating part (its fixed part) when the sweep runs into it deeper than the tolerance.

Pairwise blocking with all parts in place is exact for one direction per task: in any order
consistent with the edges, every part in the way has already been removed when a part leaves.

Support: a task can start only once its fixed part is in place, so the task that places that part
comes first (`reason: "support"`). A fixed part, or a part no task moves, is there from the start.
The plan is linear (one robot builds one assembly): when support and blocking contradict each other,
the task would need its fixed part joined to something first, off the assembly, and it is refused
(`SubassemblyError`).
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
from assembly_service.planning.errors import BlockedTaskError, PlanningError, PrecedenceCycleError, SubassemblyError
from assembly_service.planning.geometry import Scene, inward_offsets, make_sweep, sweep_hits

SCHEMA_VERSION = "1.1"
MIN_SWEEP_TOLERANCE = 2e-4  # m
SWEEP_MARGIN = 1e-3  # m past the last bounding box
# Parts without a task are tried along these removal directions, in this order (as ASAP does).
AXIS_DIRECTIONS: tuple[tuple[float, float, float], ...] = ((0, 0, 1), (0, 0, -1), (1, 0, 0), (-1, 0, 0),
                                                           (0, 1, 0), (0, -1, 0))
# Screw threads engage their mate by design (a thread is often modelled at its minor diameter): the two
# parts that carry a screw task's threaded features are not swept against each other, whichever moves.
THREADED_TASK_TYPES = ("screw",)
MATE_PROBE_ITERATIONS = 12  # bisection steps that measure how a removal path runs into the mate (for the message)

Vec3 = list[float]
Progress = Callable[[float, str], None]


def sweep_tolerance(pkg: AssemblyPackage) -> float:
    """The erosion of a moving part: twice the chord error, at least 0.2 mm."""
    return max(2.0 * (pkg.tessellation.linear_deflection or 0.0), MIN_SWEEP_TOLERANCE)



class PrecedenceNode(Model):
    task: str
    moving_part: str
    removal_direction: Vec3 = Field(description="reverse of the assembly direction, assembly frame")


class PrecedenceEdge(Model):
    before: str = Field(description="task done first")
    after: str = Field(description="task done later")
    reason: Literal["blocking", "support", "user"]
    blocking_part: str | None = Field(default=None, description="the part of `after` that blocks `before`'s removal")
    supporting_part: str | None = Field(default=None, description="support: the fixed part of `after`, which `before` "
                                        "places")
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
    schema_version: Literal["1.1"] = SCHEMA_VERSION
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
                                     "supporting_part": e.supporting_part, "direction": e.direction, "user": e.user,
                                     "detail": e.detail})
                for e in self.edges]

    def to_graphml(self) -> str:
        return graphio.to_graphml(self._nodes(), self._edges(), directed=True,
                                  graph={"assembly": self.assembly, "feasible_sequences": self.feasible_sequences,
                                         "feasible_sequences_exact": self.feasible_sequences_exact})

    def to_dot(self) -> str:
        edges = [(a, b, {"label": attrs["blocking_part"] or attrs["supporting_part"] or "user", "reason": attrs["reason"]})
                 for a, b, attrs in self._edges()]
        return graphio.to_dot(f"precedence {self.assembly}", self._nodes(), edges, directed=True)


def precedence_graph(pkg: AssemblyPackage, meshes: Mapping[str, trimesh.Trimesh], *,
                     progress: Progress | None = None, tolerance: float | None = None,
                     broad_phase: bool = True, exact_limit: int = EXACT_LIMIT,
                     scene: Scene | None = None) -> PrecedenceGraph:
    """Virtual disassembly and support of every task, merged with the package's user precedences."""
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
    threaded = threaded_pairs(pkg)
    counts = {"candidates": 0, "all": 0}
    steps = len(pkg.tasks) + sum(1 for p in pkg.parts if not p.fixed and p.name not in movers)
    done = 0

    edges: list[PrecedenceEdge] = []
    nodes: list[PrecedenceNode] = []
    for t in pkg.tasks:
        report(done / max(steps, 1), f"sweeping task '{t.name}' ({t.moving_part})")
        removal = -np.asarray(t.assembly_direction, dtype=float)
        exempt = threaded.get(t.moving_part, set())
        blockers = _blockers(scene, t.moving_part, removal, tol, broad_phase, exempt, counts)
        nodes.append(PrecedenceNode(task=t.name, moving_part=t.moving_part, removal_direction=_vec(removal)))
        # A blocker that never moves, or the task's own mating part (whose frame the task needs in place).
        stuck = [b for b in blockers if b in static or b == t.fixed_part]
        if stuck:
            free = [list(d) for d in AXIS_DIRECTIONS  # a hint for the user, as ASAP would search
                    if not _blockers(scene, t.moving_part, np.asarray(d, dtype=float), tol, broad_phase, exempt, counts)]
            probe = _probe_mate(scene, t.moving_part, t.fixed_part, removal, tol) if t.fixed_part in stuck else None
            raise BlockedTaskError(t.name, t.moving_part, stuck, removal, mate=t.fixed_part, free_directions=free,
                                   mate_probe=probe)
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
            blocked = _blockers(scene, p.name, np.asarray(d, dtype=float), tol, broad_phase,
                                threaded.get(p.name, set()), counts)
            dirs.append(DirectionBlockers(direction=[float(c) for c in d], blocked_by=blocked))
        free = [x.direction for x in dirs if not x.blocked_by]
        untasked.append(UntaskedPart(part=p.name, free_directions=free, directions=dirs))
        warnings.append(f"part '{p.name}' is neither fixed nor moved by a task: it is taken as present from the start"
                        + (f"; it could leave along {', '.join(_fmt(np.array(f)) for f in free)}" if free
                           else "; it cannot leave along any axis direction"))
        done += 1

    _check_acyclic(pkg, edges)
    edges += _support_edges(pkg, movers, edges)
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


def threaded_pairs(pkg: AssemblyPackage) -> dict[str, set[str]]:
    """part -> the parts it shares a screw task's threaded features with (both ways round)."""
    out: dict[str, set[str]] = {}
    for t in pkg.tasks:
        if t.type in THREADED_TASK_TYPES:
            a, b = pkg.frame(t.moving_frame).part, pkg.frame(t.fixed_frame).part
            out.setdefault(a, set()).add(b)
            out.setdefault(b, set()).add(a)
    return out


def _support_edges(pkg: AssemblyPackage, movers: Mapping[str, str],
                   blocking: list[PrecedenceEdge]) -> list[PrecedenceEdge]:
    """The task that places a task's fixed part comes first; a contradiction with the blocking edges is refused."""
    geo = nx.DiGraph()
    geo.add_nodes_from(t.name for t in pkg.tasks)
    geo.add_edges_from((e.before, e.after) for e in blocking)
    out: list[PrecedenceEdge] = []
    for t in pkg.tasks:
        placer = movers.get(t.fixed_part)
        if placer is None:  # a fixed part, or one no task moves: there from the start
            continue
        if nx.has_path(geo, t.name, placer):
            raise SubassemblyError(t.name, t.moving_part, t.fixed_part, placer, nx.shortest_path(geo, t.name, placer))
        out.append(PrecedenceEdge(before=placer, after=t.name, reason="support", supporting_part=t.fixed_part,
                                  detail=f"'{t.moving_part}' goes onto '{t.fixed_part}', which '{placer}' places"))
    return out


def _probe_mate(scene: Scene, part: str, mate: str, removal: np.ndarray, tol: float) -> dict[str, float]:
    """How the removal path meets the mate: the gap in the assembled pose, the travel to first contact, and how
    far every face of the part would have to move in for it to pass (the depth the path runs into the mate), in m."""
    g = scene.parts[part]
    length = scene.sweep_length(part, removal, SWEEP_MARGIN)
    gap = max(scene.distance(g.obj, scene.parts[mate].obj), 0.0)
    lo, hi = 0.0, length  # the shortest travel that hits
    for _ in range(MATE_PROBE_ITERATIONS):
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if sweep_hits(scene, make_sweep(g, removal, mid, tol), mate) else (mid, hi)
    inward = inward_offsets(g.mesh)
    vertices = np.asarray(g.mesh.vertices)
    cap = max(tol, float(np.min(g.hi - g.lo)) / 2)  # moving faces in further than half the part's size means nothing
    shrink_lo, shrink_hi = tol, cap  # the largest face offset that still hits
    for _ in range(MATE_PROBE_ITERATIONS):
        mid = (shrink_lo + shrink_hi) / 2
        sweep = make_sweep(g, removal, length, mid, start_vertices=vertices + mid * inward)
        shrink_lo, shrink_hi = (mid, shrink_hi) if sweep_hits(scene, sweep, mate) else (shrink_lo, mid)
    return {"gap": gap, "contact_after": hi, "depth": shrink_lo, "depth_capped": float(shrink_hi == cap)}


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
