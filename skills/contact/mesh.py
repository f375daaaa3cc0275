"""General mesh-mesh contact through python-fcl on the package meshes (STL in the part frame).

FCL reports many triangle-pair contacts for one touching patch. They are merged into one
contact per pair of parts: the deepest penetration, at the depth-weighted centroid, along the
depth-weighted mean normal. A flat face pressed on a plane then gets exactly k·δ.
"""
from __future__ import annotations

from pathlib import Path

import fcl
import numpy as np
import trimesh

from .exceptions import ContactError
from .raw import RawContact


class MeshBody:
    """One part's triangle mesh as an FCL collision object, with its local bounding box."""

    def __init__(self, name: str, mesh: trimesh.Trimesh) -> None:
        if len(mesh.faces) == 0:
            raise ContactError(f"part '{name}': its mesh has no triangles")
        self.name = name
        self.mesh = mesh
        bvh = fcl.BVHModel()
        bvh.beginModel(len(mesh.vertices), len(mesh.faces))
        bvh.addSubModel(np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int32))
        bvh.endModel()
        self.obj = fcl.CollisionObject(bvh, fcl.Transform())
        lo, hi = mesh.bounds
        self._corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        self.T = np.eye(4)
        self.aabb = (lo.copy(), hi.copy())

    @classmethod
    def load(cls, name: str, path: Path) -> "MeshBody":
        if not path.exists():
            raise ContactError(f"part '{name}': mesh file {path} does not exist")
        mesh = trimesh.load(path, force="mesh")
        if not isinstance(mesh, trimesh.Trimesh):
            raise ContactError(f"part '{name}': {path} is not a triangle mesh")
        return cls(name, mesh)

    def set_pose(self, T: np.ndarray) -> None:
        self.T = np.array(T, dtype=float)
        self.obj.setTransform(fcl.Transform(self.T[:3, :3], self.T[:3, 3]))
        world = self._corners @ self.T[:3, :3].T + self.T[:3, 3]
        self.aabb = (world.min(axis=0), world.max(axis=0))

    def near(self, other: "MeshBody", margin: float) -> bool:
        (alo, ahi), (blo, bhi) = self.aabb, other.aabb
        return bool(np.all(alo - margin <= bhi) and np.all(blo - margin <= ahi))


def mesh_contact(held: MeshBody, other: MeshBody, max_contacts: int) -> RawContact | None:
    """The merged contact of `held` against `other`, its normal pushing `held` out, or None."""
    request = fcl.CollisionRequest(num_max_contacts=max_contacts, enable_contact=True)
    result = fcl.CollisionResult()
    fcl.collide(held.obj, other.obj, request, result)
    if not result.contacts:
        return None
    depth = np.array([c.penetration_depth for c in result.contacts])
    pos = np.array([c.pos for c in result.contacts])
    normal = np.array([c.normal for c in result.contacts])  # FCL: from object 1 (held) to object 2
    w = np.maximum(depth, 0.0)
    if w.sum() <= 0.0:
        w = np.ones_like(depth)
    n = -(w @ normal)
    norm = np.linalg.norm(n)
    if norm < 1e-12:
        return None
    return RawContact(point=(w @ pos) / w.sum(), normal=n / norm, depth=float(depth.max()),
                      key=("mesh", other.name), source=f"mesh:{held.name}/{other.name}")
