"""What the robot believes: the part poses of its world model, the part it holds and how.

It starts from the belief `WorldModel` (CAD poses and the cell configuration) and changes only through
what the robot does or senses: a grasp it closed (the part it meant to take, where it believed it was),
a release (the held part left where the robot believes its hand put it), a localisation (a sensor's
estimate). It never reads the simulator's truth.
"""
from __future__ import annotations

import numpy as np

from skills.atomic.exceptions import SkillError
from skills.world import WorldModel


class Belief:
    def __init__(self, world: WorldModel) -> None:
        self.world = world
        self.part_pose: dict[str, np.ndarray] = {p.name: p.pose.matrix() for p in world.parts}  # world frame
        self.held: str | None = None
        self.grasp_frame: str | None = None  # the grasp frame the robot closed on
        self.T_tcp_held: np.ndarray | None = None  # TCP → held part frame, as the robot believes it closed

    def grasp_offset(self, part: str, grasp_frame: str | None = None) -> np.ndarray:
        """TCP → part frame of a nominal grasp at `grasp_frame` (the part's first grasp frame if None)."""
        frames = {f.name: f for f in self.world.part(part).frames}
        name = grasp_frame if grasp_frame in frames else next(
            (f.name for f in frames.values() if f.role == "grasp"), None)
        if name is None:
            raise SkillError(f"part '{part}' has no grasp frame")
        return np.linalg.inv(frames[name].pose.matrix() @ frames[name].tcp_offset())

    def nearest_grasp(self, T_world_tcp: np.ndarray, tolerance: float) -> tuple[str, str] | None:
        """(part, grasp frame) of the believed grasp frame nearest the TCP, within `tolerance` m."""
        best: tuple[float, str, str] | None = None
        for part in self.world.parts:
            if part.fixed or part.name == self.held:
                continue
            for f in part.frames:
                if f.role != "grasp":
                    continue
                G = self.part_pose[part.name] @ f.pose.matrix() @ f.tcp_offset()
                d = float(np.linalg.norm(G[:3, 3] - T_world_tcp[:3, 3]))
                if d <= tolerance and (best is None or d < best[0]):
                    best = (d, part.name, f.name)
        return None if best is None else best[1:]

    def grasped(self, part: str, grasp_frame: str | None, T_world_tcp: np.ndarray | None = None) -> None:
        """Closed on `part`: held where the robot believed the part was, relative to its TCP at closing (its
        encoders), or at the nominal grasp if no TCP pose is given."""
        self.held, self.grasp_frame = part, grasp_frame
        self.T_tcp_held = (self.grasp_offset(part, grasp_frame) if T_world_tcp is None
                           else np.linalg.inv(T_world_tcp) @ self.part_pose[part])

    def held_offset(self) -> np.ndarray:
        """TCP → the held part's frame."""
        if self.held is None or self.T_tcp_held is None:
            raise SkillError("nothing is held")
        return self.T_tcp_held

    def released(self, T_world_tcp: np.ndarray) -> None:
        """The held part stays where the robot believes its hand held it."""
        if self.held is not None:
            self.part_pose[self.held] = T_world_tcp @ self.held_offset()
        self.held = self.grasp_frame = self.T_tcp_held = None

    def locate(self, part: str, T_world_part: np.ndarray) -> None:
        """A sensor's estimate of a part's pose replaces the belief. A part not in the hand rests on its support
        (a shelf, a fixture), which fixes its height and its axis: of the estimate only the pose in the support's
        plane is taken (x, y in the part's frame, the turn about its z), the rest stays as believed (the camera's
        noise in height or tilt would put a part that cannot have moved that way off its seat or past c/mu)."""
        if part not in self.part_pose:
            raise SkillError(f"locate: no part named '{part}' in the world")
        T = np.array(T_world_part, dtype=float)
        if part != self.held:
            T = self.part_pose[part] @ _in_plane(np.linalg.inv(self.part_pose[part]) @ T)
        self.part_pose[part] = T


def _in_plane(D: np.ndarray) -> np.ndarray:
    """The planar part of a frame offset: its translation in x-y and its turn about z (no height, no tilt)."""
    yaw = np.arctan2(D[1, 0] - D[0, 1], D[0, 0] + D[1, 1])
    c, s = np.cos(yaw), np.sin(yaw)
    P = np.eye(4)
    P[:2, :2] = [[c, -s], [s, c]]
    P[:2, 3] = D[:2, 3]
    return P
