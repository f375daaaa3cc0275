"""The 3D scene: the robot, the parts at their poses, frames per kind, insertion axes and contacts."""
from __future__ import annotations

import numpy as np
import trimesh
import viser

from skills.robot.model import RobotModel
from skills.viewer.models import PlanSummary
from skills.viewer.robot_geometry import RobotGeometry
from skills.viewer.state import ViewState
from skills.world import WorldModel, matrix_to_wxyz

FRAME_KINDS = ("feature", "grasp", "task")
PART_COLORS = ((70, 130, 180), (60, 170, 110), (200, 160, 40), (170, 90, 170), (80, 170, 200), (190, 80, 80))
FIXED_COLOR = (150, 155, 165)
FORCE_SCALE = 0.002    # m of arrow per N
AXIS_COLOR = (220, 30, 200)
CONTACT_COLOR = (230, 20, 20)
NO_SHADOWS = {"cast_shadow": False, "receive_shadow": False}


def _set_pose(handle, T: np.ndarray) -> None:
    handle.position = tuple(float(c) for c in T[:3, 3])
    handle.wxyz = tuple(matrix_to_wxyz(T[:3, :3]))


class SceneView:
    """Scene nodes shared by every client; `render(state)` moves them to what the state says."""

    def __init__(self, server: viser.ViserServer, robot: RobotModel) -> None:
        self.server = server
        self.geometry = RobotGeometry(robot)
        self.frame_handles: dict[str, list] = {k: [] for k in FRAME_KINDS}
        self.part_handles: dict[str, object] = {}
        self.world: WorldModel | None = None
        self._last_q: tuple | None = None
        self._had_contacts = False
        self.server.scene.set_up_direction("+z")
        # shadows and image-based lighting cost seconds a frame in software WebGL (SwiftShader): plain lights
        self.server.scene.configure_default_lights(enabled=False, cast_shadow=False)
        self.server.scene.configure_environment_map(None)
        self.server.scene.add_grid("/floor", width=2.0, height=2.0, cell_size=0.1, position=(0.0, 0.0, -0.001))
        self.server.scene.add_light_hemisphere("/light/sky", sky_color=(255, 255, 255), ground_color=(90, 90, 100),
                                               intensity=2.0)
        self.server.scene.add_light_directional("/light/sun", position=(1.0, -1.5, 2.5), intensity=1.6)
        self.server.scene.add_light_ambient("/light/ambient", intensity=0.4)
        self.robot_root = self.server.scene.add_frame("/robot", show_axes=False)
        self.link_handles = {}
        for shape in self.geometry.shapes:
            frame = self.server.scene.add_frame(f"/robot/{shape.name}", show_axes=False)
            self.server.scene.add_mesh_simple(f"/robot/{shape.name}/mesh", shape.mesh.vertices.astype(np.float32),
                                              shape.mesh.faces.astype(np.uint32), color=shape.color, **NO_SHADOWS)
            self.link_handles[shape.name] = frame

    # -- the world ------------------------------------------------------------------------------
    def load_world(self, world: WorldModel, plan: PlanSummary) -> None:
        """(Re)build the parts, their frames and the insertion axes for a run's world."""
        if self.world is not None and self.world == world:
            return
        self.server.scene.remove_by_name("/parts")
        self.part_handles, self.frame_handles = {}, {k: [] for k in FRAME_KINDS}
        self.world = world
        _set_pose(self.robot_root, world.robot_base.matrix())
        moving = 0
        for part in world.parts:
            color = FIXED_COLOR if part.fixed else PART_COLORS[moving % len(PART_COLORS)]
            moving += 0 if part.fixed else 1
            root = self.server.scene.add_frame(f"/parts/{part.name}", show_axes=False)
            _set_pose(root, part.pose.matrix())
            mesh = trimesh.load(world.mesh_path(part), file_type="stl", force="mesh")  # stored meshes may have no suffix
            self.server.scene.add_mesh_simple(f"/parts/{part.name}/mesh", mesh.vertices.astype(np.float32),
                                              mesh.faces.astype(np.uint32), color=color, **NO_SHADOWS)
            for fr in part.frames:
                kind = fr.role if fr.role in FRAME_KINDS else "feature"
                h = self.server.scene.add_frame(f"/parts/{part.name}/{fr.name}", axes_length=0.03, axes_radius=0.0015,
                                                position=tuple(fr.pose.xyz), wxyz=tuple(fr.pose.wxyz),
                                                visible=kind != "feature")
                self.frame_handles[kind].append(h)
            self.part_handles[part.name] = root
        self._add_axes(world, plan)
        self._aim_camera(world)

    def _aim_camera(self, world: WorldModel) -> None:
        """Look at the middle of the cell (the parts and the robot base) from the front right, above."""
        points = np.array([p.pose.xyz for p in world.parts] + [world.robot_base.xyz], dtype=float)
        centre = (points.min(axis=0) + points.max(axis=0)) / 2
        span = max(float(np.ptp(points[:, :2], axis=0).max()), 0.5)
        look_at = centre + np.array([0.0, 0.0, 0.25])
        position = look_at + span * np.array([1.1, -1.6, 1.0])
        self.server.initial_camera.look_at = tuple(look_at)
        self.server.initial_camera.position = tuple(position)
        for client in self.server.get_clients().values():
            client.camera.look_at, client.camera.position = tuple(look_at), tuple(position)

    def _add_axes(self, world: WorldModel, plan: PlanSummary) -> None:
        """Each insertion axis: a line along the hole frame's z (the world's mates, or the plan's axis
        frames), from the bottom of the hole to a hand above its mouth."""
        axes = {m.name: (m.fixed_frame, m.depth or m.engagement_length or 0.0) for m in world.mates if m.kind != "seat"}
        axes.update({t.name: (t.axis_frame, t.depth) for t in plan.tasks if t.axis_frame is not None})
        for name, (frame, depth) in axes.items():
            try:
                part, pose = world.frame_owner(frame)
            except KeyError:
                continue
            depth = max(depth, 0.02)
            segment = np.array([[[0.0, 0.0, -depth], [0.0, 0.0, 0.15]]], dtype=np.float32)
            self.server.scene.add_line_segments(f"/parts/{part.name}/axis_{name}", segment, AXIS_COLOR,
                                                thickness=0.002, position=tuple(pose.xyz), wxyz=tuple(pose.wxyz))

    def show_frames(self, kind: str, visible: bool) -> None:
        for h in self.frame_handles[kind]:
            h.visible = visible

    # -- per update -----------------------------------------------------------------------------
    def render(self, state: ViewState) -> None:
        if state.q is None:
            return
        with self.server.atomic():
            key = (*state.q, state.gripper_width)
            if key != self._last_q:
                for name, T in self.geometry.poses(state.q, state.gripper_width).items():
                    _set_pose(self.link_handles[name], T)
                self._last_q = key
            for name, pose in state.parts.items():
                h = self.part_handles.get(name)
                if h is not None:
                    h.position, h.wxyz = tuple(pose["xyz"]), tuple(pose["wxyz"])
            self._render_contacts(state)

    def _render_contacts(self, state: ViewState) -> None:
        if not state.contacts:
            if self._had_contacts:
                self.server.scene.remove_by_name("/contacts")
                self._had_contacts = False
            return
        points = np.array([c["point"] for c in state.contacts], dtype=np.float32)
        forces = np.array([c["force"] for c in state.contacts], dtype=np.float32)
        arrows = np.stack([points, points + FORCE_SCALE * forces], axis=1)
        self.server.scene.add_point_cloud("/contacts/points", points, CONTACT_COLOR, point_size=0.006)
        self.server.scene.add_arrows("/contacts/forces", arrows, CONTACT_COLOR, shaft_radius=0.0015,
                                     head_radius=0.004, head_length=0.008)
        self._had_contacts = True
