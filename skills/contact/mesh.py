"""General mesh-mesh contact through python-fcl on the package meshes (STL in the part frame).

FCL reports many triangle-pair contacts for one touching patch. They are grouped by normal into
patches and each patch becomes one contact: the deepest penetration, at the depth-weighted
centroid, along the depth-weighted mean normal. A flat face pressed on a plane then gets exactly
k·δ, and a plate over a pin gets its face and its hole wall as two contacts.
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
        self._center = ((lo + hi) / 2).tolist()
        self._half = ((hi - lo) / 2).tolist()
        self.radius = float(np.linalg.norm(hi - lo) / 2)  # bounding sphere about the box centre
        self.T = np.eye(4)
        self._rows = self.T.tolist()
        self.aabb = (lo.tolist(), hi.tolist())
        self._synced = True

    @classmethod
    def load(cls, name: str, path: Path) -> "MeshBody":
        if not path.exists():
            raise ContactError(f"part '{name}': mesh file {path} does not exist")
        mesh = trimesh.load(path, force="mesh")
        if not isinstance(mesh, trimesh.Trimesh):
            raise ContactError(f"part '{name}': {path} is not a triangle mesh")
        return cls(name, mesh)

    def set_pose(self, T: np.ndarray, lazy: bool = False, copy: bool = True) -> None:
        """Move the body; `lazy` defers the FCL transform and the box until they are needed."""
        self.T = np.array(T, dtype=float) if copy else T
        self._rows = self.T.tolist()
        self._synced = False
        if not lazy:
            self.sync()

    def sync(self) -> None:
        if not self._synced:
            self.obj.setTransform(fcl.Transform(self.T[:3, :3], self.T[:3, 3]))
            world = self._corners @ self.T[:3, :3].T + self.T[:3, 3]
            self.aabb = (world.min(axis=0).tolist(), world.max(axis=0).tolist())
            self._synced = True

    def sphere(self) -> tuple[float, float, float, float]:
        """World centre and radius of the bounding sphere."""
        (a, b, c), (cx, cy, cz) = self._rows[:3], self._center
        return (a[0] * cx + a[1] * cy + a[2] * cz + a[3], b[0] * cx + b[1] * cy + b[2] * cz + b[3],
                c[0] * cx + c[1] * cy + c[2] * cz + c[3], self.radius)

    def world_box(self) -> tuple[list[float], list[float]]:
        """The world-axis box around the local bounding box at the current pose (no FCL sync needed)."""
        (cx, cy, cz), (hx, hy, hz) = self._center, self._half
        lo, hi = [0.0] * 3, [0.0] * 3
        for i in range(3):
            r0, r1, r2, t = self._rows[i]
            c = r0 * cx + r1 * cy + r2 * cz + t
            e = abs(r0) * hx + abs(r1) * hy + abs(r2) * hz
            lo[i], hi[i] = c - e, c + e
        return lo, hi

    def overlaps(self, box: tuple[list[float], list[float]], margin: float) -> bool:
        """Whether a world box comes within `margin` of this body's (synced) box."""
        (alo, ahi), (blo, bhi) = self.aabb, box
        return all(alo[i] - margin <= bhi[i] and blo[i] - margin <= ahi[i] for i in range(3))

    def near_sphere(self, sphere: tuple[float, float, float, float], margin: float) -> bool:
        """Whether a sphere comes within `margin` of this body's (synced) box."""
        lo, hi = self.aabb
        r = sphere[3] + margin
        d2 = 0.0
        for i in range(3):
            c = sphere[i]
            e = lo[i] - c if c < lo[i] else c - hi[i] if c > hi[i] else 0.0
            d2 += e * e
        return d2 <= r * r


def mesh_contacts(held: MeshBody, other: MeshBody, max_contacts: int, max_depth: float = 2e-3,
                  max_patches: int = 4) -> list[RawContact]:
    """The contacts of `held` against `other`, one per patch, normals pushing `held` out.

    FCL's triangle-pair contacts are grouped into patches by normal, deepest first, within ~80° of
    a patch's deepest contact: a face and a wall at right angles make two patches, the arc of a pin
    on a bore wall one. Each patch becomes one contact: its deepest penetration, at the
    depth-weighted centroid, along the depth-weighted mean normal. Contacts deeper than
    `max_depth` are dropped: FCL reports coplanar side faces touching along an edge as
    penetrating by a whole face width.
    """
    held.sync()
    other.sync()
    request = fcl.CollisionRequest(num_max_contacts=max_contacts, enable_contact=True)
    result = fcl.CollisionResult()
    fcl.collide(held.obj, other.obj, request, result)
    if not result.contacts:
        return []
    depth = np.array([c.penetration_depth for c in result.contacts])
    keep = depth <= max_depth
    if not keep.any():
        return []
    depth = depth[keep]
    pos = np.array([c.pos for c in result.contacts])[keep]
    normal = -np.array([c.normal for c in result.contacts])[keep]  # FCL: from object 1 (held) to object 2
    w = np.maximum(depth, 1e-12)
    order = np.argsort(-depth)
    patch = np.full(len(depth), -1)
    axes: list[np.ndarray] = []
    for i in order:
        for j, a in enumerate(axes):
            if float(normal[i] @ a) > 0.2:
                patch[i] = j
                break
        else:
            if len(axes) < max_patches:
                patch[i] = len(axes)
                axes.append(normal[i])
    out = []
    for j, a in enumerate(axes):
        sel = patch == j
        n = w[sel] @ normal[sel]
        norm = np.linalg.norm(n)
        if norm < 1e-12:
            continue
        n = n / norm
        key = ("mesh", other.name, *np.round(a * 2).astype(int).tolist())  # steady while the patch's normal is
        out.append(RawContact(point=tuple(((w[sel] @ pos[sel]) / w[sel].sum()).tolist()), normal=tuple(n.tolist()),
                              depth=float(depth[sel].max()), key=key, source=f"mesh:{held.name}/{other.name}"))
    return out
