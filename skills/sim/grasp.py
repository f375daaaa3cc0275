"""The parallel gripper's hold on a part: a finite rotational stiffness, and slip beyond what friction allows.

From the gripper's parameters: each finger presses its pad (length `finger_span` along the part) with the
grip force F. A tilt θ of the part in the hand compresses one end of each pad and relieves the other; with
pad stiffness k (N/m per pad, spread uniformly along its length) the restoring torque of the two pads is
2·k·span²/12·θ, so K_θ = k·span²/6. The torque friction can carry is two pads' friction μF acting at the mean
lever of a uniformly pressed pad about its centre, span/4: τ_slip = μ·F·span/2. Past it the part turns in the
fingers (the simulator applies that; the runner uses K_θ as the default rotational stiffness of its
insertion skills, the compliance the part sees).
"""
from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field


class GraspModel(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    grip_force: float = Field(400.0, gt=0, description="force each finger presses with, N")
    finger_friction: float = Field(0.3, gt=0, description="Coulomb μ between pad and part")
    finger_span: float = Field(0.04, gt=0, description="pad length along the part's axis, m")
    pad_stiffness: float = Field(2.0e6, gt=0, description="normal stiffness of one pad, N/m")

    @property
    def rotational_stiffness(self) -> float:
        """K_θ, N m/rad, of a tilt of the part in the fingers."""
        return self.pad_stiffness * self.finger_span ** 2 / 6.0

    @property
    def slip_torque(self) -> float:
        """The tilting torque friction at the grip force can carry, N m."""
        return self.finger_friction * self.grip_force * self.finger_span / 2.0


DEFAULT_GRASP = GraspModel()  # the cell's parallel gripper; every simulator the product builds holds parts with it
