"""The one class that owns MuJoCo's model and data: stepping, the start state, name lookups, the
object's true pose, the contacts of each step and the checks that the simulation is sound.

Nothing else indexes qpos by number (dm_control's ``Physics``; the anti-pattern is a global pose
sliced by position): arms, grippers, hands and links are reached through the handles here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum

import mujoco
import numpy as np
import numpy.typing as npt

from planhrc.errors import UnsupportedError
from planhrc.execution.robot import Arm
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.material import ObjectPhysics
from planhrc.model.orientations import wrap180
from planhrc.model.pose import ObjectPose
from planhrc.sim.physics.cell import Cell
from planhrc.sim.physics.joints import MJCF_NAME, JointSample, baxter_joint_names, missing_joints
from planhrc.sim.physics.scene import (
    ARM_JOINTS,
    GRIP_FORCE,
    GRIPPER,
    HAND_JOINTS,
    HANDS,
    arm_joint,
    grasp_weld,
)

Vector = npt.NDArray[np.float64]

#: The fingers' squeeze while a weld holds the link for them (N): they stay on it, lightly.
RELAXED_GRIP = 2.0
#: A link higher than this above its resting height has left the table (metres).
LIFT_LIMIT = 0.005
#: Faster than this (m/s) a body has been thrown: the simulation is not sound.
THROWN_SPEED = 3.0


class Part(IntEnum):
    """What a geom belongs to, for sorting contacts."""

    OTHER = 0
    LINK = 1
    TABLE = 2
    OBSTACLE = 3
    LEFT_ARM = 4
    RIGHT_ARM = 5
    TORSO = 6
    LEFT_FINGERS = 7
    RIGHT_FINGERS = 8


_ARM_PART = {Arm.LEFT: Part.LEFT_ARM, Arm.RIGHT: Part.RIGHT_ARM}
_FINGER_PART = {Arm.LEFT: Part.LEFT_FINGERS, Arm.RIGHT: Part.RIGHT_FINGERS}
_FINGERS = (Part.LEFT_FINGERS, Part.RIGHT_FINGERS)
_SIDE = {
    Part.LEFT_ARM: Arm.LEFT,
    Part.LEFT_FINGERS: Arm.LEFT,
    Part.RIGHT_ARM: Arm.RIGHT,
    Part.RIGHT_FINGERS: Arm.RIGHT,
}


def _kinds() -> npt.NDArray[np.int_]:
    """Which pairs of parts the census looks at (1) and which it never counts (0)."""
    k = np.zeros((len(Part), len(Part)), dtype=int)
    k[Part.LINK, Part.LINK] = 1
    for p in _SIDE:
        k[Part.LINK, p] = k[p, Part.LINK] = 1
        k[Part.TABLE, p] = k[p, Part.TABLE] = 1
        for q in _SIDE:
            if _SIDE[p] is not _SIDE[q]:
                k[p, q] = 1
    return k


_KINDS = _kinds()


@dataclass(frozen=True)
class Touch:
    """One kind of contact the census counts, and between which parts (``l3``, ``left arm``)."""

    kind: str
    first: str
    second: str

    def describe(self) -> str:
        """``arm-object: the left arm touches l3``."""
        return f"{self.kind}: {self.first} touches {self.second}"


@dataclass
class Census:
    """Contacts counted over an episode: each pair once per time it starts touching."""

    counts: dict[str, int] = field(
        default_factory=lambda: {"link-link": 0, "arm-arm": 0, "arm-object": 0, "arm-table": 0}
    )
    lifted: int = 0  # times a link rose more than LIFT_LIMIT above the table
    max_lift_m: float = 0.0
    onsets: list[tuple[float, Touch]] = field(default_factory=list)
    _active: set[Touch] = field(default_factory=set)
    _up: set[int] = field(default_factory=set)

    def as_dict(self) -> dict[str, float | int]:
        """JSON-able counts."""
        return {
            **self.counts,
            "lifted": self.lifted,
            "max_lift_mm": round(self.max_lift_m * 1e3, 2),
        }


class Engine:
    """MjModel and MjData of one cell, with handles by name; ``reset`` returns to the start."""

    def __init__(
        self, model: mujoco.MjModel, obj: ArticulatedObject, physics: ObjectPhysics, cell: Cell
    ) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.object = obj
        self.physics = physics
        self.cell = cell
        m = model
        n = obj.n
        self.links = np.array([m.body(f"l{k}").id for k in range(1, n + 1)])
        self.rest_z = cell.table_height + physics.thickness / 2
        if obj.anchored:
            self._j1 = m.joint("j1").qposadr[0]
        else:
            self._free = m.joint("j1").qposadr[0]
            self._free_dof = m.joint("j1").dofadr[0]
        self._hinges = np.array([m.joint(f"j{k}").qposadr[0] for k in range(2, n + 1)], dtype=int)
        self._hinge_dofs = np.array(
            [m.joint(f"j{k}").dofadr[0] for k in range(2, n + 1)], dtype=int
        )
        self.arm_qpos = {
            a: np.array([m.joint(arm_joint(a, j)).qposadr[0] for j in ARM_JOINTS]) for a in Arm
        }
        self.arm_servo = {
            a: np.array([m.actuator(f"baxter/servo_{a.value}_{j}").id for j in ARM_JOINTS])
            for a in Arm
        }
        self.fingers = {
            a: np.array(
                [
                    m.actuator(f"{GRIPPER.format(arm=a.value)}gripper_{s}_finger_joint").id
                    for s in "rl"
                ]
            )
            for a in Arm
        }
        self.finger_qpos = {
            a: np.array(
                [m.joint(f"{GRIPPER.format(arm=a.value)}{s}_finger_joint").qposadr[0] for s in "rl"]
            )
            for a in Arm
        }
        self.pads = {
            a: {
                side: np.array(
                    [
                        m.geom(f"{GRIPPER.format(arm=a.value)}{side}_{g}").id
                        for g in ("fingerpad_g0", "fingertip_g0", "finger_g0")
                    ]
                )
                for side in "lr"
            }
            for a in Arm
        }
        self.ft_sensor = {a: m.sensor(f"{GRIPPER.format(arm=a.value)}force_ee").adr[0] for a in Arm}
        self.eef = {a: m.body(f"{GRIPPER.format(arm=a.value)}eef").id for a in Arm}
        self.grasp_welds = {
            a: [m.equality(grasp_weld(a, k)).id for k in range(1, n + 1)] for a in Arm
        }
        self.has_hands = all(_has_body(m, h) for h in HANDS)
        if self.has_hands:
            self.hand_qpos = [
                np.array([m.joint(f"{h}_{j}").qposadr[0] for j in HAND_JOINTS]) for h in HANDS
            ]
            self.hand_act = [
                np.array([m.actuator(f"{h}_{j}").id for j in HAND_JOINTS]) for h in HANDS
            ]
            self.hand_body = [m.body(h).id for h in HANDS]
            self.welds = [
                [m.equality(f"{h}_takes_l{k}").id for k in range(1, n + 1)] for h in HANDS
            ]
        self.part, self.link_of = self._parts()
        names = [m.joint(j).name for j in range(m.njnt)]
        lacking = missing_joints(names)
        if lacking:
            raise UnsupportedError(
                f"the Baxter model lacks the joints {', '.join(lacking)} (robosuite's assets "
                "renamed?): the joint states cannot be read"
            )
        self._joint_names = baxter_joint_names()
        mj = [m.joint(MJCF_NAME[b]) for b in self._joint_names]
        self._joint_qpos = np.array([j.qposadr[0] for j in mj], dtype=int)
        self._joint_dofs = np.array([j.dofadr[0] for j in mj], dtype=int)
        self.census = Census()
        self.grasp_target: dict[Arm, int] = {}  # the link each gripper is closing on or holds
        self._start: Vector | None = None
        self._warnings = np.zeros(len(self.data.warning), dtype=int)

    def _parts(self) -> tuple[npt.NDArray[np.int_], npt.NDArray[np.int_]]:
        """Per geom: which part it belongs to, and which link (0 for none)."""
        m = self.model
        part = np.zeros(m.ngeom, dtype=int)
        link = np.zeros(m.ngeom, dtype=int)
        link_body = {int(b): k for k, b in enumerate(self.links, start=1)}
        for g in range(m.ngeom):
            name = m.geom(g).name
            body = int(m.geom_bodyid[g])
            bname = m.body(body).name
            if body in link_body:
                part[g], link[g] = Part.LINK, link_body[body]
            elif name == "table_top":
                part[g] = Part.TABLE
            elif name.startswith("obstacle_"):
                part[g] = Part.OBSTACLE
            elif bname.startswith("baxter/"):
                part[g] = self._robot_part(bname)
        return part, link

    @staticmethod
    def _robot_part(body: str) -> Part:
        for a in Arm:
            if body.startswith(GRIPPER.format(arm=a.value)) and "finger" in body:
                return _FINGER_PART[a]
            if body.startswith(f"baxter/{a.value}_"):
                return _ARM_PART[a]
        return Part.TORSO

    # state
    def save_start(self) -> None:
        """Remember the present state as the episode's start (``reset`` returns to it)."""
        mujoco.mj_forward(self.model, self.data)
        size = mujoco.mj_stateSize(self.model, mujoco.mjtState.mjSTATE_INTEGRATION)
        self._start = np.empty(size)
        mujoco.mj_getState(self.model, self.data, self._start, mujoco.mjtState.mjSTATE_INTEGRATION)

    def reset(self) -> None:
        """Back to the saved start state, with a fresh census."""
        assert self._start is not None, "save_start() first"
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_setState(self.model, self.data, self._start, mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_forward(self.model, self.data)
        self.census = Census()
        self._warnings[:] = 0

    @property
    def time(self) -> float:
        """Simulated seconds."""
        return float(self.data.time)

    def step(self, n: int = 1) -> None:
        """``n`` physics steps (MuJoCo's own loop), then the contacts counted: the census
        samples the contact list once per call, a control period (20 ms) in the world; a touch
        shorter than that between two samples can go uncounted (docs/physics.md)."""
        mujoco.mj_step(self.model, self.data, n)
        self._count_contacts()

    def joint_states(self) -> JointSample:
        """Baxter's joints now, named as a real Baxter names them: positions, velocities and
        the actuators' force on each (the servo's torque, the finger motor's force)."""
        d = self.data
        return JointSample(
            self.time,
            self._joint_names,
            tuple(float(v) for v in d.qpos[self._joint_qpos]),
            tuple(float(v) for v in d.qvel[self._joint_dofs]),
            tuple(float(v) for v in d.qfrc_actuator[self._joint_dofs]),
        )

    # the object
    def object_pose(self) -> ObjectPose:
        """The true pose: j1's position and each link's heading, from MuJoCo's bodies."""
        d = self.data
        mats = d.xmat[self.links]
        angles = tuple(math.degrees(math.atan2(float(r[3]), float(r[0]))) % 360.0 for r in mats)
        base = d.xpos[self.links[0]]
        return ObjectPose(self.object, (float(base[0]), float(base[1])), angles)

    def relative_degrees(self) -> list[float]:
        """θr_2..θr_n straight from the hinges' positions (degrees, signed)."""
        return [math.degrees(float(v)) for v in self.data.qpos[self._hinges]]

    def write_pose(self, qpos: Vector, pose: ObjectPose) -> None:
        """Write the object's joint positions for a pose into a qpos vector."""
        rel = pose.relative_angles()
        if self.object.anchored:
            qpos[self._j1] = math.radians(wrap180(pose.angles[0]))
        else:
            t = math.radians(pose.angles[0]) / 2
            qpos[self._free : self._free + 7] = [
                pose.base[0],
                pose.base[1],
                self.rest_z,
                math.cos(t),
                0.0,
                0.0,
                math.sin(t),
            ]
        for i, adr in enumerate(self._hinges):
            qpos[adr] = math.radians(wrap180(rel[i + 1]))

    def set_object_pose(self, pose: ObjectPose) -> None:
        """Put the object at a pose, at rest on the table (a human lifting it and setting it down)."""
        self.write_pose(self.data.qpos, pose)
        if not self.object.anchored:
            self.data.qvel[self._free_dof : self._free_dof + 6] = 0.0
        self.data.qvel[self._hinge_dofs] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def link_frame(self, k: int) -> tuple[Vector, Vector]:
        """lk's joint-end position and its rotation (3x3)."""
        b = self.links[k - 1]
        return self.data.xpos[b].copy(), self.data.xmat[b].reshape(3, 3).copy()

    def lift(self) -> list[float]:
        """How high each link's middle is above its resting height (metres)."""
        d = self.data
        out = []
        for k, b in enumerate(self.links, start=1):
            length = self.object.links[k - 1].length
            mid = d.xpos[b] + d.xmat[b].reshape(3, 3)[:, 0] * length / 2
            out.append(float(mid[2] - self.rest_z))
        return out

    # the robot
    def arm_q(self, arm: Arm) -> Vector:
        """The arm's seven joint angles now."""
        q: Vector = self.data.qpos[self.arm_qpos[arm]].copy()
        return q

    def set_arm_target(self, arm: Arm, q: Vector) -> None:
        """The arm's servo targets."""
        self.data.ctrl[self.arm_servo[arm]] = q

    def arm_target(self, arm: Arm) -> Vector:
        """The arm's servo targets now."""
        q: Vector = self.data.ctrl[self.arm_servo[arm]].copy()
        return q

    def place_arm(self, arm: Arm, q: Vector) -> None:
        """Put an arm at joint angles at rest, its servos holding them (the start of an episode)."""
        self.data.qpos[self.arm_qpos[arm]] = q
        self.set_arm_target(arm, q)

    def set_gripper(self, arm: Arm, closed: bool) -> None:
        """Close (squeeze with the full grip force) or open an arm's fingers."""
        m = self.model
        m.actuator_forcerange[self.fingers[arm]] = [-GRIP_FORCE, GRIP_FORCE]
        for i, act in enumerate(self.fingers[arm]):
            lo, hi = m.actuator_ctrlrange[act]
            # the right finger closes towards its range's top, the left towards its bottom
            closing_high = i == 0
            self.data.ctrl[act] = (
                (hi if closing_high else lo) if closed else (lo if closing_high else hi)
            )

    def relax_fingers(self, arm: Arm) -> None:
        """Keep the fingers closed on what they hold with only a light touch (RELAXED_GRIP)."""
        self.model.actuator_forcerange[self.fingers[arm]] = [-RELAXED_GRIP, RELAXED_GRIP]

    def squeeze(self, arm: Arm) -> float:
        """How hard the fingers press now (N, the mean of the two finger actuators' forces)."""
        return float(np.mean(np.abs(self.data.actuator_force[self.fingers[arm]])))

    def weld_on(self, eq: int, body1: int, link: int, torquescale: float = 1.0) -> None:
        """Switch a grasp's weld on, holding link ``link`` (1-based) relative to body1 (a grip
        site's body: where its force is read) as it would lie at rest: flat on the table at its
        yaw now. Fingers closing can wedge a link a fraction of a millimetre into the table; a
        weld that froze that would press it into the table for as long as it holds (its
        friction then fights every motion)."""
        d, m = self.data, self.model
        body2 = self.links[link - 1]
        r1 = d.xmat[body1].reshape(3, 3)
        yaw = float(
            np.arctan2(d.xmat[body2].reshape(3, 3)[1, 0], d.xmat[body2].reshape(3, 3)[0, 0])
        )
        c, s_ = np.cos(yaw), np.sin(yaw)
        r2 = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
        p2 = d.xpos[body2].copy()
        p2[2] = self.rest_z
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(r1.T @ r2).ravel())
        # MuJoCo's weld: the anchor (in body2's frame) meets relpose's point (in body1's frame)
        m.eq_data[eq, 0:3] = r2.T @ (d.xpos[body1] - p2)
        m.eq_data[eq, 3:6] = 0.0
        m.eq_data[eq, 6:10] = quat
        m.eq_data[eq, 10] = torquescale
        d.eq_active[eq] = 1

    def weld_off(self, eq: int) -> None:
        """Switch a weld off."""
        self.data.eq_active[eq] = 0

    def weld_wrench(self, eq: int) -> tuple[float, float, float]:
        """How an active weld pulls along the table now: the horizontal force (x, y; N) and the
        torque about the vertical (N·m). (Its vertical force is the table's business: a gripper
        a hair low presses the link into it.)"""
        d = self.data
        rows = np.nonzero(
            (d.efc_type[: d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
            & (d.efc_id[: d.nefc] == eq)
        )[0]
        if len(rows) < 6:
            return 0.0, 0.0, 0.0
        f = d.efc_force[rows]
        return float(f[0]), float(f[1]), float(f[5])

    def finger_gap(self, arm: Arm) -> float:
        """How far each finger has travelled from open (metres; larger is more closed)."""
        q = self.data.qpos[self.finger_qpos[arm]]
        lo = self.model.jnt_range[self.model.actuator_trnid[self.fingers[arm], 0]]
        return float((q[0] - lo[0, 0]) + (lo[1, 1] - q[1]))

    def gripper_force(self, arm: Arm) -> Vector:
        """The wrench sensor's force at the gripper's base (N, in its frame)."""
        a = self.ft_sensor[arm]
        f: Vector = self.data.sensordata[a : a + 3].copy()
        return f

    def pads_touch(self, arm: Arm, link: int) -> tuple[bool, bool]:
        """Whether each finger's pad touches lk."""
        d = self.data
        ncon = d.ncon
        if ncon == 0:
            return (False, False)
        geoms = d.contact.geom[:ncon]
        dist = d.contact.dist[:ncon]
        touching = dist <= 1e-4
        lk = self.link_of[geoms] == link
        out = []
        for side in "lr":
            pads = np.isin(geoms, self.pads[arm][side])
            hit = (pads[:, 0] & lk[:, 1]) | (pads[:, 1] & lk[:, 0])
            out.append(bool(np.any(hit & touching)))
        return out[0], out[1]

    def grasped_by(self) -> dict[Arm, int]:
        """Which link each gripper's two pads both touch now (0: none)."""
        out = {}
        for arm in Arm:
            out[arm] = next(
                (k for k in range(1, self.object.n + 1) if all(self.pads_touch(arm, k))), 0
            )
        return out

    # contacts and soundness
    def _count_contacts(self) -> None:
        d = self.data
        ncon = d.ncon
        now: set[Touch] = set()
        if ncon:
            geoms = d.contact.geom[:ncon]
            parts = self.part[geoms]
            code = _KINDS[parts[:, 0], parts[:, 1]]
            # every contact MuJoCo keeps pushes (robot geoms have a margin: within 1-2 mm)
            for i in np.nonzero(code > 0)[0]:
                touch = self._touch(int(geoms[i, 0]), int(geoms[i, 1]))
                if touch is not None:
                    now.add(touch)
        c = self.census
        for t in now - c._active:
            c.counts[t.kind] += 1
            c.onsets.append((self.time, t))
        c._active = now

    def _touch(self, g1: int, g2: int) -> Touch | None:
        """The contact between two geoms the census counts, or None (a grasp's own contact)."""
        p1, p2 = Part(int(self.part[g1])), Part(int(self.part[g2]))
        if p1 > p2:
            p1, p2, g1, g2 = p2, p1, g2, g1
        if p1 is Part.LINK and p2 is Part.LINK:
            a, b = sorted((int(self.link_of[g1]), int(self.link_of[g2])))
            return Touch("link-link", f"l{a}", f"l{b}")
        arm = _SIDE[p2]
        if p1 is Part.LINK:
            k = int(self.link_of[g1])
            if p2 in _FINGERS and self.grasp_target.get(arm) == k:
                return None  # the fingers closing on, or holding, the link they grasp
            return Touch("arm-object", f"the {arm.value} arm", f"l{k}")
        if p1 is Part.TABLE:
            return Touch("arm-table", f"the {arm.value} arm", "the table")
        return Touch("arm-arm", "the left arm", "the right arm")

    def note_lift(self) -> None:
        """Count links rising off the table (once per rise)."""
        c = self.census
        for k, h in enumerate(self.lift(), start=1):
            c.max_lift_m = max(c.max_lift_m, h)
            if h > LIFT_LIMIT and k not in c._up:
                c._up.add(k)
                c.lifted += 1
                c.onsets.append(
                    (self.time, Touch("lift", f"l{k}", f"{h * 1e3:.1f} mm above the table"))
                )
            elif h <= LIFT_LIMIT * 0.5:
                c._up.discard(k)

    def unsound(self) -> str | None:
        """Why the simulation cannot be trusted any more (NaN, MuJoCo's warnings, a body thrown),
        or None."""
        d = self.data
        if not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
            return "the simulation diverged (NaN in the state)"
        counts = np.array([w.number for w in d.warning])
        new = np.nonzero(counts > self._warnings)[0]
        self._warnings = counts
        if len(new):
            names = ", ".join(mujoco.mjtWarning(int(i)).name for i in new)
            return f"MuJoCo warned: {names}"
        # each link's own speed at its centre of mass (cvel is taken at the tree's centre)
        vel = np.zeros(6)
        for k, b in enumerate(self.links, start=1):
            mujoco.mj_objectVelocity(self.model, d, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
            speed = float(np.linalg.norm(vel[3:]))
            if speed > THROWN_SPEED:
                return f"l{k} was thrown at {speed:.1f} m/s"
        lifts = self.lift()
        high = max(lifts)
        if high > 0.15:
            return f"l{lifts.index(high) + 1} was thrown {high:.2f} m above the table"
        return None


def _has_body(model: mujoco.MjModel, name: str) -> bool:
    try:
        model.body(name)
    except KeyError:
        return False
    return True
