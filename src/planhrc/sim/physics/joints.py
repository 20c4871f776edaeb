"""Baxter's joint states as a real Baxter reports them: its own joint names, from the cell's
MJCF names (robosuite's), in a fixed order, with positions, velocities and efforts.

A real Baxter publishes ``left_s0`` … ``left_w2``, ``right_s0`` … ``right_w2`` and the electric
grippers' ``l_gripper_l_finger_joint``, ``l_gripper_r_finger_joint``, ``r_gripper_…``; the cell
names them ``baxter/left_s0`` and ``baxter/left_gripper/l_finger_joint`` (robosuite prefixes the
robot and each gripper it attaches). The names alone, so the mapping is checked without a
compiled model; ``Engine.joint_states`` reads the values.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from planhrc.execution.robot import Arm
from planhrc.sim.physics.scene import ARM_JOINTS, GRIPPER

#: The arms in the order a real Baxter lists them (alphabetical: left first).
ARMS = (Arm.LEFT, Arm.RIGHT)
#: The finger joints of one gripper, left finger first.
FINGERS = ("l", "r")


def baxter_joint_names() -> tuple[str, ...]:
    """Every joint published, in order: the 14 arm joints, then the 4 finger joints."""
    arms = tuple(f"{a.value}_{j}" for a in ARMS for j in ARM_JOINTS)
    fingers = tuple(f"{a.value[0]}_gripper_{f}_finger_joint" for a in ARMS for f in FINGERS)
    return arms + fingers


def _mjcf_of() -> dict[str, str]:
    """Baxter's name → the cell's MJCF name."""
    out = {f"{a.value}_{j}": f"baxter/{a.value}_{j}" for a in ARMS for j in ARM_JOINTS}
    for a in ARMS:
        for f in FINGERS:
            out[f"{a.value[0]}_gripper_{f}_finger_joint"] = (
                f"{GRIPPER.format(arm=a.value)}{f}_finger_joint"
            )
    return out


MJCF_NAME = _mjcf_of()
"""Baxter's joint name → the MJCF joint it is read from."""
BAXTER_NAME = {mjcf: baxter for baxter, mjcf in MJCF_NAME.items()}
"""The MJCF joint name → Baxter's (joints of the object or the human's hands have none)."""


def missing_joints(model_joints: Iterable[str]) -> list[str]:
    """Baxter's joints the model lacks (a different robosuite version renaming them)."""
    have = set(model_joints)
    return [baxter for baxter, mjcf in MJCF_NAME.items() if mjcf not in have]


@dataclass(frozen=True)
class JointSample:
    """One reading of every joint: names (Baxter's), positions (rad, fingers m), velocities
    (rad/s, m/s) and efforts (N·m, N: the actuators' generalised force on the joint)."""

    time: float
    names: tuple[str, ...]
    positions: tuple[float, ...]
    velocities: tuple[float, ...]
    efforts: tuple[float, ...]
