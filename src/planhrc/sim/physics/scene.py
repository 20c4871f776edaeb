"""The physics scene, built in code with MjSpec from the object, its make, the geometry and the cell.

Baxter (robosuite's MJCF, its torque motors swapped for gravity-compensated position servos) is
attached on its stand with a Rethink gripper on each hand; the table carries perception's corner
markers; each link is one box body with its ArUco marker as a texture, joined to the previous
link by a hinge with a vertical axis (l1 has a free joint, or a hinge on the fixture when the
object is anchored); obstacles are prisms; the human's two hands are force-limited bodies that
weld themselves to a link when they take it; the head camera and the overhead camera are known
to perception by their mounts (``cell.CameraMount``). Compiled once; episodes start from the
``start`` keyframe.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt

from planhrc.execution.robot import Arm
from planhrc.model.geometry import Geometry, Region
from planhrc.model.material import ObjectPhysics
from planhrc.model.pose import ObjectPose
from planhrc.perception.convention import DEFAULT_CONVENTION, MarkerConvention, marker_corners
from planhrc.perception.render import marker_image
from planhrc.sim.physics.assets import baxter_xml, gripper_xml
from planhrc.sim.physics.cell import CameraMount, Cell

#: Baxter's seven arm joints, shoulder to wrist.
ARM_JOINTS = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")
#: Where a gripper's parts are named, per arm.
GRIPPER = "baxter/{arm}_gripper/"
#: The human's two hands, their four joints and where they wait, off the far edge of the table.
HANDS = ("hand_a", "hand_b")
HAND_JOINTS = ("x", "y", "z", "yaw")
#: Servo gains of an arm joint (N·m/rad, N·m·s/rad).
ARM_KP, ARM_KV = 400.0, 30.0
#: The force a human hand can exert on a link (N), and the torque about the vertical (N·m).
HAND_FORCE, HAND_TORQUE = 20.0, 1.0
#: The hands' servos: stiffness and damping of the slides (N/m, N·s/m) and of the yaw (N·m/rad,
#: N·m·s/rad); each lags a moving target by its damping over its stiffness (s).
HAND_KP, HAND_KV = (400.0, 20.0), (40.0, 0.6)
HAND_LAG = np.array([HAND_KV[0] / HAND_KP[0]] * 3 + [HAND_KV[1] / HAND_KP[1]])
#: The friction of the grippers' rubber finger pads on wood.
PAD_FRICTION = 1.0
#: The squeeze of a Rethink electric gripper's fingers (N; robosuite's model has 20).
GRIP_FORCE = 40.0
#: The finger servos' stiffness (N/m): the squeeze reaches GRIP_FORCE within a centimetre.
GRIP_KP = 5000.0
GROUP_SCENE = 2  # rendered geoms of ours (robosuite renders group 1, collides group 0)
_WOOD = (0.84, 0.67, 0.47, 1.0)
_TABLE = (0.78, 0.77, 0.74, 1.0)
_SKIN = (0.86, 0.64, 0.52, 1.0)


@dataclass(frozen=True)
class SceneOptions:
    """Engine settings the grasp and the stiff joints need (docs/physics.md)."""

    timestep: float = 0.002
    impratio: float = 100.0  # a grasp that does not creep: soft contacts slide otherwise
    hands: bool = True


def arm_joint(arm: Arm, joint: str) -> str:
    """The scene's name of one of an arm's joints (``baxter/left_s0``)."""
    return f"baxter/{arm.value}_{joint}"


def robot_spec(arms: tuple[Arm, ...] = (Arm.LEFT, Arm.RIGHT)) -> mujoco.MjSpec:
    """Baxter with servos at the arm joints and a Rethink gripper on each arm kept."""
    robot = mujoco.MjSpec.from_file(str(baxter_xml()))
    for arm in Arm:
        if arm not in arms:
            robot.delete(robot.body(f"{arm.value}_arm_mount"))
    for a in list(robot.actuators):
        robot.delete(a)
    for j in robot.joints:
        j.damping = [0.0, 0.0, 0.0]
        act = robot.add_actuator(name=f"servo_{j.name}", target=j.name)
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.set_to_position(kp=ARM_KP, kv=ARM_KV, inheritrange=True)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-80.0, 80.0]
    for b in robot.bodies:
        b.gravcomp = 1.0
    for arm in arms:
        # the IK's natural elbow-down solutions put the upper-elbow cylinders inside the torso's
        # convex hull; robosuite excludes only the shoulders (docs/physics.md)
        robot.add_exclude(bodyname1=f"{arm.value}_upper_elbow", bodyname2="torso")
        gripper = mujoco.MjSpec.from_file(str(gripper_xml()))
        for g in gripper.geoms:
            if "pad" in g.name or "tip" in g.name:
                g.friction = [PAD_FRICTION, 0.005, 0.0001]
                g.condim = 4
        for b in gripper.bodies:
            b.gravcomp = 1.0
        for act in gripper.actuators:
            # robosuite's kp 1000 reaches only ~17 N on a 3 cm link: stiff enough for 40 N
            act.gainprm[0] = GRIP_KP
            act.biasprm[1] = -GRIP_KP
            act.forcerange = [-GRIP_FORCE, GRIP_FORCE]
        frame = robot.body(f"{arm.value}_hand").add_frame()
        robot.attach(gripper, prefix=f"{arm.value}_gripper/", frame=frame)
    return robot


def attach_robot(spec: mujoco.MjSpec, cell: Cell, robot: mujoco.MjSpec) -> None:
    """Baxter on its stand, facing +y (the table)."""
    x, y = cell.robot
    half = math.sqrt(0.5)
    frame = spec.worldbody.add_frame(pos=[x, y, cell.mount_height], quat=[half, 0, 0, half])
    spec.attach(robot, prefix="baxter/", frame=frame)


def build_scene(
    pose: ObjectPose,
    physics: ObjectPhysics,
    cell: Cell,
    geometry: Geometry | None = None,
    convention: MarkerConvention = DEFAULT_CONVENTION,
    options: SceneOptions = SceneOptions(),
) -> mujoco.MjSpec:
    """The whole cell as a spec (``compile`` it once); the object lies at ``pose``."""
    spec = mujoco.MjSpec()
    spec.modelname = "planhrc-cell"
    o = spec.option
    o.timestep = options.timestep
    o.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    o.impratio = options.impratio
    o.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    v = spec.visual
    v.global_.offwidth = max(cell.head.size[0], cell.overhead.size[0], 1280)
    v.global_.offheight = max(cell.head.size[1], cell.overhead.size[1], 960)
    v.quality.shadowsize = 0
    v.headlight.ambient = [0.25, 0.25, 0.25]
    v.headlight.diffuse = [0.25, 0.25, 0.25]
    v.headlight.specular = [0.05, 0.05, 0.05]
    spec.worldbody.add_light(
        name="ceiling",
        pos=[0.0, 0.3, 3.0],
        dir=[0.0, -0.1, -1.0],
        castshadow=False,
        diffuse=[0.45, 0.45, 0.45],
        specular=[0.1, 0.1, 0.1],
    )
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[4.0, 4.0, 0.1],
        rgba=[0.32, 0.33, 0.35, 1.0],
        group=GROUP_SCENE,
    )
    _table(spec, cell, physics, convention)
    _stand(spec, cell)
    attach_robot(spec, cell, robot_spec())
    _object(spec, pose, physics, cell, convention)
    if geometry is not None:
        for region in geometry.obstacles:
            _obstacle(spec, region, cell)
    _grasps(spec, pose.object.n)
    if options.hands:
        _hands(spec, pose, cell)
    for mount in (cell.head, cell.overhead):
        _camera(spec, mount)
    return spec


def _texture(spec: mujoco.MjSpec, name: str, image: npt.NDArray[np.uint8]) -> str:
    """A 2D texture and its material from an RGB image (rows top to bottom = +y to -y)."""
    h, w = image.shape[:2]
    tex = spec.add_texture(name=name, type=mujoco.mjtTexture.mjTEXTURE_2D, width=w, height=h)
    tex.nchannel = 3
    tex.data = np.ascontiguousarray(image, dtype=np.uint8).tobytes()
    mat = spec.add_material(name=name)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = name
    mat.specular = 0.1
    return name


def _label(dictionary: str, marker_id: int, margin: float) -> npt.NDArray[np.uint8]:
    """The printed label: the marker on white, ``margin`` times its side in all."""
    m = marker_image(dictionary, marker_id)
    side = m.shape[0]
    full = round(side * margin)
    img = np.full((full, full, 3), 245, np.uint8)
    a = (full - side) // 2
    img[a : a + side, a : a + side] = m[:, :, None]
    return img


def _table(spec: mujoco.MjSpec, cell: Cell, physics: ObjectPhysics, conv: MarkerConvention) -> None:
    t = cell.table
    top = cell.table_height
    body = spec.worldbody.add_body(name="table", pos=[t.centre[0], t.centre[1], top])
    body.add_geom(
        name="table_top",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[t.width / 2, t.depth / 2, 0.02],
        pos=[0, 0, -0.02],
        rgba=_TABLE,
        friction=[physics.table_friction, 0.005, 0.0001],
        group=GROUP_SCENE,
    )
    for sx in (-1, 1):
        for sy in (-1, 1):
            body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[0.025, 0.025, (top - 0.04) / 2],
                pos=[sx * (t.width / 2 - 0.05), sy * (t.depth / 2 - 0.05), -(top + 0.04) / 2],
                rgba=[0.4, 0.4, 0.42, 1.0],
                contype=0,
                conaffinity=0,
                group=GROUP_SCENE,
            )
    for mid, centre in t.corner_centres().items():
        label = 1.4
        mat = _texture(spec, f"corner_{mid}", _label(conv.dictionary, mid, label))
        half = t.corner_side * label / 2
        body.add_geom(
            name=f"corner_{mid}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[half, half, 0.0002],
            pos=[centre[0] - t.centre[0], centre[1] - t.centre[1], 0.0002],
            material=mat,
            contype=0,
            conaffinity=0,
            group=GROUP_SCENE,
        )


def _stand(spec: mujoco.MjSpec, cell: Cell) -> None:
    """Baxter's pedestal: a column from the floor to the torso."""
    x, y = cell.robot
    h = cell.mount_height - 0.06
    spec.worldbody.add_geom(
        name="stand",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[0.16, h / 2, 0],
        pos=[x, y - 0.08, h / 2],
        rgba=[0.2, 0.2, 0.22, 1.0],
        group=GROUP_SCENE,
        contype=0,
        conaffinity=0,
    )


def _object(
    spec: mujoco.MjSpec,
    pose: ObjectPose,
    physics: ObjectPhysics,
    cell: Cell,
    conv: MarkerConvention,
) -> None:
    """One body per link, hinged to the one before it; l1 free (or hinged to the fixture)."""
    obj = pose.object
    half_t = physics.thickness / 2
    parent = spec.worldbody
    z = cell.table_height + half_t
    if obj.anchored:
        fixture = spec.worldbody.add_body(name="l0", pos=[pose.base[0], pose.base[1], z])
        fixture.add_geom(
            name="l0_clamp",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[0.012, half_t + 0.004, 0],
            pos=[0, 0, 0.004],
            rgba=[0.25, 0.25, 0.3, 1.0],
            contype=0,
            conaffinity=0,
            group=GROUP_SCENE,
        )
        parent = fixture
    prev_length = 0.0
    for k, link in enumerate(obj.links, start=1):
        if k == 1:
            pos = [0.0, 0.0, 0.0] if obj.anchored else [pose.base[0], pose.base[1], z]
        else:
            pos = [prev_length, 0.0, 0.0]
        body = parent.add_body(name=f"l{k}", pos=pos)
        if k == 1 and not obj.anchored:
            body.add_freejoint(name="j1")
        else:
            j = body.add_joint(name=f"j{k}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
            j.frictionloss = physics.joint_friction
            j.damping = [physics.joint_damping, 0.0, 0.0]
            # dry joint friction as a stiff constraint: soft by default, it leaks (docs/physics.md)
            j.solref_friction = [0.004, 1.0]
            j.solimp_friction = [0.9999, 0.9999, 0.001, 0.5, 2.0]
        body.add_geom(
            name=f"l{k}_box",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[link.length / 2 - 0.0005, link.width / 2, half_t],
            pos=[link.length / 2, 0.0, 0.0],
            density=physics.density,
            friction=[physics.table_friction, 0.005, 0.0001],
            condim=4,
            rgba=_WOOD,
            group=GROUP_SCENE,
        )
        side = conv.marker_side(link.width)
        label = min(link.width, side * 1.25)
        mat = _texture(spec, f"marker_l{k}", _label(conv.dictionary, link.marker_id, label / side))
        body.add_geom(
            name=f"l{k}_marker",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[label / 2, label / 2, 0.0002],
            pos=[link.length / 2, 0.0, half_t + 0.0002],
            material=mat,
            contype=0,
            conaffinity=0,
            density=0.0,
            group=GROUP_SCENE,
        )
        if k > 1:
            body.add_geom(
                name=f"j{k}_dowel",
                type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                size=[min(link.width, 0.02) * 0.18, half_t + 0.001, 0],
                pos=[0.0, 0.0, 0.0],
                rgba=[0.3, 0.22, 0.15, 1.0],
                contype=0,
                conaffinity=0,
                density=0.0,
                group=GROUP_SCENE,
            )
        parent, prev_length = body, link.length


def _obstacle(spec: mujoco.MjSpec, region: Region, cell: Cell, height: float = 0.05) -> None:
    """A prism over an obstacle's polygon, as triangles (a mesh collides as its convex hull)."""
    import mapbox_earcut

    pts = np.asarray(region.points, dtype=np.float64)
    tris = mapbox_earcut.triangulate_float64(pts, np.array([len(pts)], dtype=np.uint32))
    name = "".join(c if c.isalnum() else "_" for c in region.name)
    body = spec.worldbody.add_body(name=f"obstacle_{name}", pos=[0, 0, cell.table_height])
    for i in range(0, len(tris), 3):
        tri = pts[tris[i : i + 3]]
        verts = [[x, y, z] for z in (0.0, height) for x, y in tri]
        mesh = spec.add_mesh(name=f"obstacle_{name}_{i // 3}")
        mesh.uservert = np.asarray(verts, dtype=np.float64).ravel().tolist()
        body.add_geom(
            name=f"obstacle_{name}_{i // 3}",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=mesh.name,
            rgba=[0.45, 0.42, 0.55, 1.0],
            group=GROUP_SCENE,
        )


def hand_park(cell: Cell, hand: int) -> tuple[float, float, float]:
    """Where a human hand waits: over the far edge of the table, out of the robot's way."""
    t = cell.table
    return (t.centre[0] + (-0.3 if hand == 0 else 0.3), t.centre[1] + t.depth / 2 + 0.12, 0.95)


def _hands(spec: mujoco.MjSpec, pose: ObjectPose, cell: Cell) -> None:
    """The human's hands: bodies on x, y, z, yaw slides whose servos are force-limited."""
    for i, name in enumerate(HANDS):
        px, py, pz = hand_park(cell, i)
        body = spec.worldbody.add_body(name=name, pos=[px, py, pz])
        body.gravcomp = 1.0
        for axis, joint in zip(((1, 0, 0), (0, 1, 0), (0, 0, 1)), HAND_JOINTS[:3], strict=False):
            j = body.add_joint(name=f"{name}_{joint}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis)
            j.range = [-2.0, 2.0]
            j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            j.armature = 0.05
        yaw = body.add_joint(name=f"{name}_yaw", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
        yaw.armature = 0.002
        for joint in HAND_JOINTS:
            act = spec.add_actuator(name=f"{name}_{joint}", target=f"{name}_{joint}")
            act.trntype = mujoco.mjtTrn.mjTRN_JOINT
            rot = joint == "yaw"
            act.set_to_position(
                kp=HAND_KP[1] if rot else HAND_KP[0], kv=HAND_KV[1] if rot else HAND_KV[0]
            )
            limit = HAND_TORQUE if rot else HAND_FORCE
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = [-limit, limit]
        body.add_geom(
            name=f"{name}_palm",
            type=mujoco.mjtGeom.mjGEOM_ELLIPSOID,
            size=[0.045, 0.05, 0.016],
            pos=[0.0, 0.0, 0.035],
            rgba=_SKIN,
            contype=0,
            conaffinity=0,
            mass=0.4,
            group=GROUP_SCENE,
        )
        for dx, length in ((-0.03, 0.07), (-0.01, 0.08), (0.01, 0.078), (0.03, 0.065)):
            body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                size=[0.009, length / 2, 0],
                pos=[dx, 0.05 + length / 2, 0.03],
                quat=[math.sqrt(0.5), math.sqrt(0.5), 0, 0],
                rgba=_SKIN,
                contype=0,
                conaffinity=0,
                mass=0.01,
                group=GROUP_SCENE,
            )
        for k in range(1, pose.object.n + 1):
            eq = spec.add_equality(
                name=f"{name}_takes_l{k}",
                type=mujoco.mjtEq.mjEQ_WELD,
                name1=name,
                name2=f"l{k}",
                objtype=mujoco.mjtObj.mjOBJ_BODY,
            )
            eq.active = False
            eq.solref = [0.01, 1.0]


def grasp_weld(arm: Arm, k: int) -> str:
    """The name of the weld that holds lk in an arm's gripper while its grasp holds."""
    return f"{arm.value}_grasp_l{k}"


def _grasps(spec: mujoco.MjSpec, n: int) -> None:
    """A weld per gripper and link, off: a grasp is switched on when both finger pads touch the
    link and off when the pull exceeds what the pads' friction holds (``grasp.Grasp``)."""
    for arm in Arm:
        for k in range(1, n + 1):
            eq = spec.add_equality(
                name=grasp_weld(arm, k),
                type=mujoco.mjtEq.mjEQ_WELD,
                name1=f"{GRIPPER.format(arm=arm.value)}eef",
                name2=f"l{k}",
                objtype=mujoco.mjtObj.mjOBJ_BODY,
            )
            eq.active = False
            eq.solref = [0.004, 1.0]


def camera_quat(mount: CameraMount) -> list[float]:
    """The orientation of a MuJoCo camera (looking along its -z, image up its +y) at a mount."""
    p = np.asarray(mount.position, dtype=np.float64)
    forward = np.asarray(mount.target, dtype=np.float64) - p
    forward /= np.linalg.norm(forward)
    up = np.array([0.0, 1.0, 0.0]) if abs(forward[2]) > 0.99 else np.array([0.0, 0.0, 1.0])
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    cam_up = np.cross(right, forward)
    rot = np.column_stack([right, cam_up, -forward])
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, rot.ravel())
    return [float(c) for c in q]


def _camera(spec: mujoco.MjSpec, mount: CameraMount) -> None:
    spec.worldbody.add_camera(
        name=mount.name, pos=list(mount.position), quat=camera_quat(mount), fovy=mount.fovy_deg
    )


def marker_outline(pose: ObjectPose, k: int, conv: MarkerConvention) -> npt.NDArray[np.float64]:
    """The table corners of lk's printed marker (TL, TR, BR, BL), as perception expects them."""
    link = pose.object.links[k - 1]
    return marker_corners(
        pose.link_centres()[k - 1], pose.angles[k - 1], conv.marker_side(link.width)
    )
