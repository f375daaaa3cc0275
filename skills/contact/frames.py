"""Resolving named frames of the world model into 4x4 transforms."""
from __future__ import annotations

import numpy as np

from skills.world import WorldModel

from .exceptions import ContactError

FLIP_Z = np.diag([1.0, -1.0, -1.0, 1.0])  # a half turn about x: reverses z (and y)


def frame_in_part(world: WorldModel, part: str, frame: str, what: str) -> np.ndarray:
    """The pose of `frame` in the frame of `part` (4x4); errors name the frame and the part."""
    try:
        owner, pose = world.frame_owner(frame)
    except KeyError as exc:
        raise ContactError(f"{what}: no frame named '{frame}' in the world") from exc
    if owner.name != part:
        raise ContactError(f"{what}: frame '{frame}' belongs to part '{owner.name}', not '{part}'")
    return pose.matrix()


def invert(T: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    R = T[:3, :3]
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ T[:3, 3]
    return out
