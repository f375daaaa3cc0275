"""Collision geometry for planning: python-fcl objects of the package's meshes in the assembly frame.

Tolerance rule (documented in docs/README-planning.md): a moving part is tested *eroded*, its
vertices moved inward along their normals by `tolerance`. Contacts and tessellation overlaps
shallower than about the tolerance (face contact, a peg in its bore at 0.1 mm clearance on
0.1-mm-chord meshes) therefore do not count; anything deeper does.

A translation sweep is tested exactly: the swept volume's boundary lies on the mesh at the start,
the mesh at the end and the extrusions of the silhouette edges, so one triangle soup of those
tests "some surfaces intersect"; one ray test per body of the obstacle decides "it is wholly inside".
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import fcl
import numpy as np
import trimesh

from assembly_service.package.models import AssemblyPackage, Pose
from assembly_service.planning.errors import PlanningError



def pose_matrix(pose: Pose) -> np.ndarray:
    w, x, y, z = pose.wxyz
    T = np.eye(4)
    T[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    T[:3, 3] = pose.xyz
    return T


def bvh(vertices: np.ndarray, faces: np.ndarray) -> fcl.BVHModel:
    model = fcl.BVHModel()
    model.beginModel(len(vertices), len(faces))
    model.addSubModel(np.asarray(vertices, dtype=float), np.asarray(faces, dtype=np.int64))
    model.endModel()
    return model


def world_object(geom: fcl.CollisionGeometry) -> fcl.CollisionObject:
    return fcl.CollisionObject(geom, fcl.Transform())


def eroded_vertices(mesh: trimesh.Trimesh, tolerance: float) -> np.ndarray:
    """The mesh's vertices moved inward along their (angle-weighted) normals by `tolerance`."""
    # A closed mesh wound inside-out has its normals pointing in: erode against them, not along.
    inward = -1.0 if mesh.is_watertight and mesh.volume < 0 else 1.0
    return np.asarray(mesh.vertices) - inward * tolerance * np.asarray(mesh.vertex_normals)


def inward_offsets(mesh: trimesh.Trimesh) -> np.ndarray:
    """Per vertex, the displacement that moves every adjacent face inward by 1 (a mitred offset: at a box corner
    it is (1, 1, 1)); least squares where the faces around a vertex cannot all move by exactly 1 (curved)."""
    normals = np.asarray(mesh.face_normals)
    if mesh.is_watertight and mesh.volume < 0:  # wound inside-out: its normals point in
        normals = -normals
    faces = np.asarray(mesh.faces)
    A = np.zeros((len(mesh.vertices), 3, 3))
    b = np.zeros((len(mesh.vertices), 3))
    outer = np.einsum("fi,fj->fij", normals, normals)
    for k in range(3):
        np.add.at(A, faces[:, k], outer)
        np.add.at(b, faces[:, k], normals)
    return -np.einsum("vij,vj->vi", np.linalg.pinv(A, rcond=1e-6), b)


@dataclass
class PartGeometry:
    """One part at its assembled pose: the mesh in the assembly frame, its fcl object and AABB."""

    name: str
    mesh: trimesh.Trimesh  # in the assembly frame
    obj: fcl.CollisionObject
    lo: np.ndarray
    hi: np.ndarray
    _eroded: dict[float, np.ndarray] = field(default_factory=dict)

    _representatives: np.ndarray | None = None

    def representatives(self) -> np.ndarray:
        """One vertex of each connected body of the mesh."""
        if self._representatives is None:
            labels = trimesh.graph.connected_component_labels(self.mesh.face_adjacency, node_count=len(self.mesh.faces))
            _, first_face = np.unique(labels, return_index=True)
            self._representatives = np.asarray(self.mesh.vertices)[np.asarray(self.mesh.faces)[first_face, 0]]
        return self._representatives

    def eroded(self, tolerance: float) -> np.ndarray:
        if tolerance not in self._eroded:
            self._eroded[tolerance] = eroded_vertices(self.mesh, tolerance)
        return self._eroded[tolerance]


@dataclass
class Scene:
    """All parts of a package in place, and a count of the narrow-phase queries run against them."""

    parts: dict[str, PartGeometry]
    queries: int = 0
    _names: list[str] = field(default_factory=list)
    _boxes: tuple[np.ndarray, np.ndarray] | None = None

    @classmethod
    def build(cls, pkg: AssemblyPackage, meshes: Mapping[str, trimesh.Trimesh]) -> "Scene":
        parts: dict[str, PartGeometry] = {}
        for p in pkg.parts:
            if p.name not in meshes:
                raise PlanningError(f"part '{p.name}': no mesh given")
            m = meshes[p.name].copy()
            if len(m.faces) == 0 or not np.all(np.isfinite(m.vertices)):
                raise PlanningError(f"part '{p.name}': its mesh has no triangles or non-finite vertices")
            m.apply_transform(pose_matrix(p.placement))
            v = np.asarray(m.vertices)
            parts[p.name] = PartGeometry(p.name, m, world_object(bvh(v, m.faces)), v.min(axis=0), v.max(axis=0))
        return cls(parts)

    def overlapping(self, lo: np.ndarray, hi: np.ndarray, exclude: str, pad: float = 0.0) -> list[str]:
        """Names of the parts whose AABB overlaps [lo, hi] grown by `pad` (the broad phase)."""
        if self._boxes is None:
            self._names = list(self.parts)
            self._boxes = (np.array([g.lo for g in self.parts.values()]), np.array([g.hi for g in self.parts.values()]))
        los, his = self._boxes
        hit = np.all(los <= hi + pad, axis=1) & np.all(lo - pad <= his, axis=1)
        return [n for n, h in zip(self._names, hit) if h and n != exclude]

    def collide(self, a: fcl.CollisionObject, b: fcl.CollisionObject) -> bool:
        self.queries += 1
        return fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult()) > 0

    def distance(self, a: fcl.CollisionObject, b: fcl.CollisionObject) -> float:
        self.queries += 1
        return float(fcl.distance(a, b, fcl.DistanceRequest(), fcl.DistanceResult()))

    def sweep_length(self, part: str, direction: np.ndarray, margin: float) -> float:
        """How far `part` must travel along `direction` until it is clear of every other part's AABB."""
        others = [g for n, g in self.parts.items() if n != part]
        g = self.parts[part]
        if not others:
            return margin
        far = max(float(np.max(_corners(o.lo, o.hi) @ direction)) for o in others)
        near = float(np.min(_corners(g.lo, g.hi) @ direction))
        return max(far - near, 0.0) + margin


@dataclass
class Sweep:
    """The eroded moving part swept along a translation: a triangle soup of its boundary, and its AABB."""

    part: str
    direction: np.ndarray
    length: float
    soup: fcl.CollisionObject
    lo: np.ndarray
    hi: np.ndarray
    start_vertices: np.ndarray
    faces: np.ndarray
    _rays: tuple[np.ndarray, ...] | None = None

    def enters_start(self, points: np.ndarray) -> bool:
        """Does a segment from any of `points` back along the motion cross the eroded part at its start?

        Moller-Trumbore, vectorised over the triangles: cheaper than building a BVH for a few rays.
        """
        if self._rays is None:
            v0 = self.start_vertices[self.faces[:, 0]]
            e1 = self.start_vertices[self.faces[:, 1]] - v0
            e2 = self.start_vertices[self.faces[:, 2]] - v0
            p = _cross(np.broadcast_to(-self.direction, e2.shape), e2)
            det = np.einsum("ij,ij->i", e1, p)
            ok = np.abs(det) > 1e-18
            self._rays = (v0[ok], e1[ok], e2[ok], p[ok], 1.0 / det[ok])
        v0, e1, e2, p, inv = self._rays
        back = -self.direction
        t_vec = np.atleast_2d(points)[:, None, :] - v0[None, :, :]  # (points, triangles, 3)
        u = np.sum(t_vec * p, axis=-1) * inv
        q = _cross(t_vec, e1[None, :, :])
        v = (q @ back) * inv
        t = np.sum(e2 * q, axis=-1) * inv
        return bool(np.any((u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0) & (t <= self.length)))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.cross without its axis bookkeeping (it dominates for small arrays)."""
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1], a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def make_sweep(g: PartGeometry, direction: np.ndarray, length: float, tolerance: float,
               eps: float = 1e-9, start_vertices: np.ndarray | None = None) -> Sweep:
    """The sweep of `g` eroded by `tolerance` (or of `start_vertices`, the part's vertices shrunk otherwise)."""
    v0 = g.eroded(tolerance) if start_vertices is None else start_vertices
    faces = np.asarray(g.mesh.faces)
    along = np.asarray(g.mesh.face_normals) @ direction
    n = len(v0)
    edges = _silhouette_edges(g.mesh, direction)
    quads = np.concatenate([
        np.stack([edges[:, 0], edges[:, 1], edges[:, 1] + n], axis=1),
        np.stack([edges[:, 0], edges[:, 1] + n, edges[:, 0] + n], axis=1),
    ]) if len(edges) else np.zeros((0, 3), dtype=np.int64)
    # The swept volume's boundary: faces looking back (or sideways) at the start, faces looking ahead
    # at the end, and the silhouette edges' extrusions.
    verts = np.concatenate([v0, v0 + direction * length])
    tris = np.concatenate([faces[along <= eps], faces[along > eps] + n, quads])
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    return Sweep(g.name, direction, length, world_object(bvh(verts, tris)), lo, hi, v0, faces)


def sweep_hits(scene: Scene, sweep: Sweep, obstacle: str) -> bool:
    """True if the swept eroded part meets `obstacle` anywhere along the path."""
    o = scene.parts[obstacle]
    if scene.collide(sweep.soup, o.obj):
        return True
    # No surfaces cross: each body of the obstacle is wholly inside the swept volume or wholly outside.
    # A point p is inside iff the segment p -> p - shift enters the part at its start pose.
    scene.queries += 1
    return sweep.enters_start(o.representatives())


def _silhouette_edges(mesh: trimesh.Trimesh, direction: np.ndarray, eps: float = 1e-9) -> np.ndarray:
    """Edges whose two faces face opposite ways along `direction` (or lie along it), plus open edges."""
    normals = np.asarray(mesh.face_normals) @ direction
    adj = np.asarray(mesh.face_adjacency)
    adj_edges = np.asarray(mesh.face_adjacency_edges)
    a, b = normals[adj[:, 0]], normals[adj[:, 1]]
    sil = (a * b <= 0) | (np.abs(a) < eps) | (np.abs(b) < eps)
    chosen = [adj_edges[sil]]
    # Edges with a single face (open meshes, separate bodies' seams) bound the sweep too.
    edges_sorted = np.asarray(mesh.edges_sorted)
    uniq, counts = np.unique(edges_sorted, axis=0, return_counts=True)
    chosen.append(uniq[counts == 1])
    edges = np.concatenate(chosen).astype(np.int64)
    # An edge along the direction extrudes to nothing (the long edges of a cylinder swept along its axis).
    vec = np.asarray(mesh.vertices)[edges[:, 1]] - np.asarray(mesh.vertices)[edges[:, 0]]
    keep = np.linalg.norm(np.cross(vec, direction), axis=1) > eps * np.maximum(np.linalg.norm(vec, axis=1), eps)
    return edges[keep]


def _corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
