"""Pinocchio kinematics of the iiwa + gripper: one model shared by the controller and the simulator."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from skills.robot import urdf as U

URDF_PATH = Path(__file__).with_name("iiwa14_gripper.urdf")
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
LOCAL = pin.ReferenceFrame.LOCAL


@dataclass
class RobotModel:
    """The 7-DOF arm (fingers locked out of the kinematic model; the gripper state lives in the sim).

    Call `update(q)` once per control step; then `pose(fid)` and `jacobian(fid)` are cheap reads.
    """

    model: pin.Model
    data: pin.Data = field(init=False)
    q_min: np.ndarray = field(init=False)
    q_max: np.ndarray = field(init=False)
    v_max: np.ndarray = field(init=False)
    tcp: int = field(init=False)
    flange: int = field(init=False)
    ft_sensor: int = field(init=False)

    def __post_init__(self) -> None:
        self.data = self.model.createData()
        self.q_min = np.array(self.model.lowerPositionLimit, dtype=float)
        self.q_max = np.array(self.model.upperPositionLimit, dtype=float)
        self.v_max = np.array(self.model.velocityLimit, dtype=float)
        self.tcp = self.frame_id(U.TCP_FRAME)
        self.flange = self.frame_id(U.FLANGE_FRAME)
        self.ft_sensor = self.frame_id(U.FT_SENSOR_FRAME)
        self._q_key = b""  # q of the last update, as bytes (its results are reused at the same q)

    @property
    def nq(self) -> int:
        return self.model.nq

    def frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            raise KeyError(f"robot has no frame '{name}'")
        return self.model.getFrameId(name)

    def attach_frame(self, name: str, parent: int, offset: np.ndarray) -> int:
        """A frame fixed to frame `parent` at `offset` (4x4), e.g. a held part's task frame on the TCP.

        Re-attaching a name moves it. Pinocchio then gives its pose and Jacobian directly."""
        parent_frame = self.model.frames[parent]
        placement = parent_frame.placement * pin.SE3(np.asarray(offset, dtype=float))
        if self.model.existFrame(name):
            fid = self.model.getFrameId(name)
            self.model.frames[fid].placement = placement
            return fid
        fid = self.model.addFrame(pin.Frame(name, parent_frame.parentJoint, parent, placement, pin.FrameType.OP_FRAME))
        self.data = self.model.createData()
        self._q_key = b""
        return fid

    def update(self, q: np.ndarray) -> None:
        """Forward kinematics and joint Jacobians at q, in place; a no-op at the q of the last update,
        so the simulator and the controller sharing one model compute them once per step."""
        key = q.tobytes()  # cheaper than np.array_equal for 7 values
        if key == self._q_key:
            return
        pin.computeJointJacobians(self.model, self.data, q)
        self._q_key = key

    def pose(self, fid: int) -> np.ndarray:
        """4x4 base-relative pose of a frame after `update` (a fresh array)."""
        return pin.updateFramePlacement(self.model, self.data, fid).homogeneous

    def jacobian(self, fid: int) -> np.ndarray:
        """6xN Jacobian [v of frame origin; ω] in base axes, after `update`."""
        return pin.getFrameJacobian(self.model, self.data, fid, LWA)

    def jacobian_local(self, fid: int) -> np.ndarray:
        """6xN Jacobian [v of frame origin; ω] in the frame's own axes, after `update`."""
        return pin.getFrameJacobian(self.model, self.data, fid, LOCAL)

    def fk(self, q: np.ndarray, fid: int | None = None) -> np.ndarray:
        """Pose of a frame (default the TCP) at q, standalone."""
        self.update(np.asarray(q, dtype=float))
        return self.pose(self.tcp if fid is None else fid)


def load_robot(path: Path = URDF_PATH) -> RobotModel:
    """Load the URDF and lock the finger joints (their opening is simulated separately)."""
    full = pin.buildModelFromUrdf(str(path))
    lock = [full.getJointId(n) for n in U.FINGER_JOINTS]
    reduced = pin.buildReducedModel(full, lock, pin.neutral(full))
    return RobotModel(reduced)
