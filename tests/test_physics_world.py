"""The physics world on real MuJoCo (the ``physics`` extra, which ``./dev test`` installs): the
cell, its truth, its head camera through the ArUco pipeline, one rotation by Baxter's grippers,
a whole run from the command line with its video, and the bad inputs of docs/physics.md."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from planhrc.errors import InvalidValueError
from planhrc.execution.robot import Arm, MotionStatus, command_for
from planhrc.model.configuration import Configuration
from planhrc.model.material import physics_of
from planhrc.model.pose import ObjectPose
from planhrc.model.rotation import Direction, MovingSide, Rotation
from planhrc.sim.physics.cell import CELL
from planhrc.sim.scenario import parse_scenario
from tests.cells import ONE_TURN
from tests.hidden import hiding

pytest.importorskip("mujoco")
pytest.importorskip("mink")


def _cell(text: str = ONE_TURN):  # type: ignore[no-untyped-def]
    from planhrc.app.episode import placed_in_cell
    from planhrc.sim.physics.cellbuild import make_engine, make_world

    sc = placed_in_cell(parse_scenario(text, "test"))
    pose = ObjectPose.of(sc.task.initial, sc.start_base)
    engine = make_engine(pose, sc.physics, sc.task.geometry)
    world, robot = make_world(engine, sc.task.goal, 0.1)
    return sc, world, robot


def test_the_cell_starts_where_the_scenario_says() -> None:
    sc, world, _ = _cell()
    got = world.pose.relative_angles()
    want = ObjectPose.of(sc.task.initial, sc.start_base).relative_angles()
    assert all(abs(((a - b + 180) % 360) - 180) < 0.5 for a, b in zip(got, want, strict=True))
    truth = world.true_configuration()
    assert truth is not None and truth.relative_indices() == sc.task.initial.relative_indices()
    report = world.report()
    assert report["contacts"]["link-link"] == 0
    assert report["contacts"]["max_lift_mm"] < 1.0
    assert report["max_joint_error_deg"] < 0.5
    assert CELL.margin(world.pose) > 0  # placed within both arms' reach band


def test_the_head_camera_reads_the_pose_through_aruco() -> None:
    from planhrc.perception.camera import CameraPerceiver
    from planhrc.sim.physics.camera import PhysicsFrames, Renderer

    sc, world, _ = _cell()
    renderer = Renderer(world.engine)
    try:
        frames = PhysicsFrames(renderer, world.engine.cell.head)
        perceiver = CameraPerceiver(sc.task.object, frames, homography=frames.homography)
        p = perceiver.perceive(0.0)
    finally:
        renderer.close()
    assert p.certain and p.configuration is not None
    assert p.configuration.relative_indices() == sc.task.initial.relative_indices()
    assert p.measured is not None
    truth = world.pose.angles
    assert (
        max(abs(((a - b + 180) % 360) - 180) for a, b in zip(p.measured, truth, strict=True)) < 1.0
    )


def test_baxter_turns_a_link_with_its_grippers() -> None:
    from planhrc.sim.physics.camera import Renderer
    from planhrc.sim.physics.stills import RestStills

    sc, world, robot = _cell()
    renderer = Renderer(world.engine)
    stills = RestStills(world, renderer, world.engine.cell.overhead)  # the storyboard's panels
    world.observers.append(stills)
    seen = world.pose
    rotation = Rotation(2, Direction.ANTICLOCKWISE, MovingSide.DOWNSTREAM)
    cmd = command_for(sc.task.initial, rotation, 1, 0, seen)
    assert cmd.relative_delta == -45.0
    out = robot.execute(cmd)
    assert out.status is MotionStatus.SUCCEEDED, out.reason
    assert abs(out.degrees_done + 45.0) < 2.0
    reached = world.true_configuration()
    assert reached is not None and sc.task.goal.satisfied_by(reached)
    report = world.report()
    assert report["max_joint_error_deg"] <= 3.0
    c = report["contacts"]
    assert c["link-link"] == 0 and c["arm-arm"] == 0 and c["max_lift_mm"] <= 5.0
    behaviours = [b.behaviour.value for b in out.behaviours]
    assert behaviours[:2] == ["grasp_and_hold", "grasp_and_move"] and "rotate" in behaviours
    assert out.end - out.start > 3.0  # simulated seconds: the arms took their time
    world.wait(0.1)
    renderer.close()
    # one still at the start, one once the link rests at the goal (none mid-turn: not at rest)
    assert [s.indices for s in stills.stills] == [
        sc.task.initial.relative_indices(),
        reached.relative_indices(),
    ]
    first, last = (s.image for s in stills.stills)
    assert first.shape == last.shape and first.shape[2] == 3 and first.size > 0
    assert np.abs(first.astype(int) - last.astype(int)).mean() > 0.5  # the link moved in it
    assert stills.image_for(reached, out.end) is last


def test_a_pose_out_of_reach_or_off_the_table_is_refused() -> None:
    sc = parse_scenario(ONE_TURN, "test")
    far = ObjectPose.of(sc.task.initial, (0.0, 0.35))
    with pytest.raises(
        InvalidValueError, match=r"l1 lies out of both arms' reach: its middle is 0.86 m from"
    ):
        CELL.check_pose(far, sc.physics, "scenario one-turn")
    off = ObjectPose.of(sc.task.initial, (0.75, -0.2))
    with pytest.raises(InvalidValueError, match=r"l\d lies .* cm beyond the edge"):
        CELL.check_pose(off, sc.physics, "scenario one-turn")


@pytest.mark.parametrize(
    ("spec", "field"),
    [({"joint_friction": -0.1}, "joint_friction"), ({"thickness": -0.02}, "thickness")],
)
def test_negative_physics_fields_are_named(spec: dict[str, float], field: str) -> None:
    with pytest.raises(InvalidValueError, match=field):
        physics_of(spec, "object.physics")


def _planhrc(
    args: list[str], cwd: Path, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "planhrc.cli.main", *args],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=cwd,
        env=env,
    )


def test_run_in_physics_reaches_the_goal_and_writes_its_video(tmp_path: Path) -> None:
    (tmp_path / "s.yaml").write_text(ONE_TURN)
    res = _planhrc(
        ["run", "s.yaml", "--world", "physics", "--video", "run.gif", "--out", "o", "--json"],
        tmp_path,
    )
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["reached"] and summary["world"].startswith("physics (MuJoCo")
    assert summary["physics"]["contacts"]["link-link"] == 0
    from PIL import Image

    with Image.open(tmp_path / "run.gif") as gif:
        assert gif.n_frames >= 20  # 5 frames per simulated second
    header = json.loads((tmp_path / "o" / "trace.jsonl").read_text().splitlines()[0])
    assert header["world"].startswith("physics")
    import jsonschema

    from planhrc.formats import schema

    written = json.loads((tmp_path / "o" / "summary.json").read_text())
    jsonschema.validate(written, schema("summary"))
    for line in (tmp_path / "o" / "trace.jsonl").read_text().splitlines():
        jsonschema.validate(json.loads(line), schema("trace"))


def test_world_physics_without_mujoco_is_one_line(tmp_path: Path) -> None:
    """A Python where ``mujoco`` cannot be imported (a path hook refuses it, as a venv without
    the extra would): one line naming what to install, exit 2."""
    hide = hiding(tmp_path)
    (tmp_path / "s.yaml").write_text(ONE_TURN)
    import os

    env = {**os.environ, "PYTHONPATH": f"{hide}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    res = _planhrc(["run", "s.yaml", "--world", "physics", "--out", "o", "--quiet"], tmp_path, env)
    assert res.returncode == 2
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "planhrc[physics]" in lines[0], res.stderr
    assert "Traceback" not in res.stderr


def test_a_scenario_can_ask_for_the_physics_world() -> None:
    sc = parse_scenario(ONE_TURN + "world: physics\n", "test")
    assert sc.world == "physics"
    with pytest.raises(InvalidValueError, match="world"):
        parse_scenario(ONE_TURN + "world: mujoco\n", "test")
    assert dataclasses.replace(sc, world="kinematic").world == "kinematic"


def test_closing_one_episodes_camera_leaves_the_next_episodes_markers_readable() -> None:
    """A soak's episodes run one after another in one process, each with its own renderer:
    freeing the first one's (its episode over) must not free the second one's marker textures,
    whose context is current then (it did: every marker unseen from the soak's second camera
    episode on)."""
    from planhrc.perception.camera import CameraPerceiver
    from planhrc.sim.physics.camera import PhysicsFrames, Renderer

    def read(world, renderer):  # type: ignore[no-untyped-def]
        frames = PhysicsFrames(renderer, world.engine.cell.head)
        return CameraPerceiver(sc.task.object, frames, homography=frames.homography).perceive(0.0)

    sc, first, _ = _cell()
    _, second, _ = _cell()
    r1, r2 = Renderer(first.engine), Renderer(second.engine)
    try:
        assert read(first, r1).certain and read(second, r2).certain  # r2's context current now
        first.renderer = r1
        first.close()
        assert r1._ctx is None
        p = read(second, r2)
        assert p.certain, p.describe()
    finally:
        r2.close()


def test_the_dashboards_live_run_in_physics_shows_the_head_camera_and_its_arms() -> None:
    """``run --world physics --dashboard``'s session: the camera panel gets the head camera's
    frames, the live tick names the arms the physics robot's plan chose, and a drag on the page
    is a human's hand in the physics."""
    pytest.importorskip("starlette", reason="the dashboard extra")
    from planhrc.dashboard.control import parse_drag
    from planhrc.dashboard.live import LiveOptions, LiveSession

    text = ONE_TURN.replace("mode: simulated, sigma_deg: 0.5", "mode: camera") + "world: physics\n"
    sc = parse_scenario(text, "test")
    session = LiveSession(
        sc,
        options=LiveOptions(speed=float("inf"), keep_monitoring=False),
    )
    ticks: list[dict[str, object]] = []
    session.bus.tick = ticks.append  # type: ignore[method-assign]
    session.start()
    summary = session.wait(300)
    assert session.error is None and summary is not None and summary.reached
    try:
        # every frame the loop read, held against MuJoCo's truth: none wrong with certainty
        assert summary.physics is not None
        audit = summary.physics["camera"]
        assert audit["frames"] >= 3 and audit["wrong_certain"] == 0, audit
        assert audit["links_measured"] >= 3 and audit["max_error_deg"] < 1.0, audit
        # the storyboard's panels are the overhead camera's stills, as in `run`: the start, the goal
        stills = session.episode.stills
        assert stills is not None
        goal = Configuration(sc.task.object, sc.task.goal.frame, sc.task.goal.full_indices())
        start, goal = (c.relative_indices() for c in (sc.task.initial, goal))
        assert [s.indices for s in stills.stills][:2] == [start, goal]  # type: ignore[attr-defined]
        assert session.camera is not None and session.camera.count >= 1
        latest = session.camera.latest
        assert latest is not None
        head = session.world.engine.cell.head  # type: ignore[attr-defined]
        assert latest.image.shape[:2] == (head.size[1], head.size[0])
        arms = {(a["hold_arm"], a["move_arm"]) for t in ticks if (a := t["activity"])}  # type: ignore[index]
        assert arms and all(h in ("left", "right") and m in ("left", "right") for h, m in arms)
        drag = parse_drag(session.scenario.task.object, {"joint": 3, "degrees": -45})
        session.controls.drags.put(drag)  # type: ignore[arg-type]
        world = session.world
        # this thread steps the world from here on: the stills' renders (GL bound to the
        # episode's thread, now ended) are left out
        world.observers.remove(stills)  # type: ignore[attr-defined]
        before = len(world.events)
        world.wait(0.2)
        while world.hands.busy:  # type: ignore[attr-defined]
            world.wait(0.5)
        (event,) = world.events[before:]
        assert event.actor == "human (dashboard)" and event.what.startswith("rotate j3 by -45.0")
        assert abs(((world.pose.relative_angles()[2] + 180) % 360) - 180) > 5.0  # it turned
    finally:
        session.world.renderer.close()  # type: ignore[attr-defined]


def test_the_human_hand_turns_a_link_to_where_it_means_and_holds_the_one_before() -> None:
    """A turn by hand about j3 (the hand on l2 holding it): j3 ends within 1 deg of the turn
    (the hands correct what the joint's friction leaves short), j1 and j2 stay within 1 deg."""
    _, world, _ = _cell()
    before = world.pose.relative_angles()
    world.rotate_joint(3, -45.0)
    world.wait(0.1)
    while world.hands.busy:
        world.wait(0.5)
    after = world.pose.relative_angles()
    moved = [((a - b + 180) % 360) - 180 for a, b in zip(after, before, strict=True)]
    assert abs(moved[2] + 45.0) <= 1.0, moved
    assert abs(moved[0]) <= 1.0 and abs(moved[1]) <= 1.0, moved
    assert world.failure is None and world.report()["contacts"]["link-link"] == 0


def test_the_human_hands_turn_the_whole_object_as_one_piece() -> None:
    """A turn of the whole object about j1 (the hands on l1 and l3): every link turns by the
    turn, the joints do not bend. The hand on l3 once aimed for where l1 lies (it followed a
    link "across" j1, which l3 does not touch) and the hands threw the object."""
    _, world, _ = _cell()
    before, rel = world.pose.angles, world.pose.relative_angles()
    world.turn_object(60.0)
    world.wait(0.1)
    while world.hands.busy:
        world.wait(0.5)
    turned = [((a - b + 180) % 360) - 180 for a, b in zip(world.pose.angles, before, strict=True)]
    bent = [
        ((a - b + 180) % 360) - 180
        for a, b in zip(world.pose.relative_angles()[1:], rel[1:], strict=True)
    ]
    assert all(abs(t - 60.0) <= 3.0 for t in turned), turned
    assert max(abs(b) for b in bent) <= 2.0, bent
    assert world.failure is None and world.report()["contacts"]["link-link"] == 0


def test_the_head_camera_sees_the_table_from_the_nearest_line_placement_uses() -> None:
    """Rays from the head camera to the table along y = view_near, |x| <= view_half_width, meet
    the table first (not Baxter's torso or arms at home) and land inside the image: what
    ``Cell.placement`` takes for seen is seen."""
    import mujoco

    from planhrc.sim.physics.scene import GROUP_SCENE

    _, world, _ = _cell()
    m, d = world.engine.model, world.engine.data
    mujoco.mj_forward(m, d)
    mount = CELL.head
    cid = m.camera(mount.name).id
    eye, rot = d.cam_xpos[cid].copy(), d.cam_xmat[cid].reshape(3, 3)
    groups = np.zeros(6, dtype=np.uint8)
    groups[1] = groups[GROUP_SCENE] = 1  # what the renderer draws
    w, h = mount.size
    for x in np.linspace(-CELL.view_half_width, CELL.view_half_width, 11):
        target = np.array([x, CELL.view_near, CELL.table_height + 0.001])
        ray = target - eye
        hit = np.array([-1], dtype=np.int32)
        dist = mujoco.mj_ray(m, d, eye, ray / np.linalg.norm(ray), groups, 1, -1, hit)
        assert abs(dist - np.linalg.norm(ray)) < 0.005, (x, m.geom(hit[0]).name)
        v = rot.T @ ray
        u, row = w / 2 + mount.focal_px * v[0] / -v[2], h / 2 - mount.focal_px * v[1] / -v[2]
        assert 0 <= u < w and 0 <= row < h, (x, u, row)


def test_a_free_space_path_passes_near_a_waypoint_just_out_of_reach() -> None:
    """A path through a waypoint 0.83 m ahead of the right shoulder at travel height (the IK
    comes 11 mm short) to one at 0.70 m: Unreachable when every waypoint must be met, planned
    when free-space waypoints need only come within 2 cm, and its last one still met."""
    from planhrc.sim.physics.arms import Unreachable
    from planhrc.sim.physics.ik import down
    from planhrc.sim.physics.robot import FREE, TRAVEL

    _, world, _ = _cell()
    arms = world.arms
    sx, sy = CELL.shoulder(Arm.RIGHT)
    far = np.array([sx, sy + 0.83, CELL.table_height + TRAVEL])
    end = np.array([sx, sy + 0.70, CELL.table_height + TRAVEL])
    start = arms.commanded(Arm.RIGHT)
    with pytest.raises(Unreachable):
        arms.line(Arm.RIGHT, start, [far, end], down(0.0))
    path = arms.line(Arm.RIGHT, start, [far, end], down(0.0), free=FREE)
    reached, _ = arms.ik[Arm.RIGHT].site(path.targets[-1])
    assert np.linalg.norm(reached - end) <= 0.003


def test_leaning_towards_the_shoulder_reaches_farther() -> None:
    """A grasp 0.80 m from the right shoulder, straight ahead: out of the IK's reach with the
    gripper upright, reached with it leant towards the shoulder by 0.5 rad."""
    import math

    from planhrc.sim.physics.arms import HOME, POSTURE
    from planhrc.sim.physics.ik import ArmIK, down
    from planhrc.sim.physics.robot import GRIP_HEIGHT, leaning

    ik = ArmIK(Arm.RIGHT, CELL, POSTURE[Arm.RIGHT])
    x, y, z = HOME[Arm.RIGHT]
    home = ik.solve(POSTURE[Arm.RIGHT], np.array([x, y, CELL.table_height + z]), down(1.57), 400)
    sx, sy = CELL.shoulder(Arm.RIGHT)
    point = (sx, sy + 0.80)
    target = np.array([*point, CELL.table_height + GRIP_HEIGHT])
    upright = ik.solve(home.q, target, down(0.0), 200)
    leant, _ = leaning(Arm.RIGHT, 0.0, 0.5, point, (sx, sy))
    assert not upright.reached and ik.solve(home.q, target, leant, 200).reached
    assert math.degrees(math.acos(-leant[2, 2])) == pytest.approx(28.6, abs=0.1)


def test_baxters_joints_are_named_and_read_as_a_real_baxter_reports_them() -> None:
    """The cell's MJCF names (robosuite's prefixes) map to a real Baxter's joint names, one to
    one; the engine reads the 18 joints' positions, velocities and efforts from MuJoCo."""
    import math

    from planhrc.sim.physics.joints import BAXTER_NAME, MJCF_NAME, baxter_joint_names

    names = baxter_joint_names()
    assert names[:7] == (
        "left_s0",
        "left_s1",
        "left_e0",
        "left_e1",
        "left_w0",
        "left_w1",
        "left_w2",
    )
    assert names[7:14] == tuple(n.replace("left", "right") for n in names[:7])
    assert names[14:] == (
        "l_gripper_l_finger_joint",
        "l_gripper_r_finger_joint",
        "r_gripper_l_finger_joint",
        "r_gripper_r_finger_joint",
    )
    assert MJCF_NAME["r_gripper_l_finger_joint"] == "baxter/right_gripper/l_finger_joint"
    assert MJCF_NAME["left_w2"] == "baxter/left_w2"
    assert {BAXTER_NAME[m] for m in MJCF_NAME.values()} == set(names)

    _, world, robot = _cell()
    model_joints = {world.engine.model.joint(j).name for j in range(world.engine.model.njnt)}
    assert set(MJCF_NAME.values()) <= model_joints
    before = world.engine.joint_states()
    assert before.names == names
    assert all(math.isfinite(v) for v in (*before.positions, *before.velocities, *before.efforts))
    home = robot.arms.home
    for k, arm in enumerate(("left", "right")):
        q = home[Arm(arm)]
        got = before.positions[7 * k : 7 * k + 7]
        assert max(abs(a - float(b)) for a, b in zip(got, q, strict=True)) < 0.05
    # robosuite's Baxter compensates gravity on its links: servos at rest on target push not
    # at all (the integration test sees them work while the arm moves)
    assert max(abs(e) for e in before.efforts[:14]) < 1.0


class _TurnsOnce:
    """A human who turns a joint once, at a set simulated time."""

    def __init__(self, at: float, joint: int, degrees: float) -> None:
        self.at, self.joint, self.degrees, self.done = at, joint, degrees, False

    def act(self, world) -> None:  # type: ignore[no-untyped-def]
        if not self.done and world.now() >= self.at:
            self.done = True
            world.rotate_joint(self.joint, self.degrees)

    def pending(self, world) -> bool:  # type: ignore[no-untyped-def]
        return not self.done


def test_a_human_turning_the_next_link_while_the_robot_turns_its_own_follows_it() -> None:
    """Figure 16 in physics: while Baxter turns l2 (l1 held) the human turns l3 about j3; the
    hand follows j3 as the robot carries it, so the robot's motion is not disturbed and both
    turns land."""
    text = ONE_TURN.replace("initial: [0, 45, 0]", "initial: [0, 45, 45]")
    sc, world, robot = _cell(text)
    world.humans.append(_TurnsOnce(world.now() + 4.0, 3, -45.0))
    rotation = Rotation(2, Direction.ANTICLOCKWISE, MovingSide.DOWNSTREAM)
    out = robot.execute(command_for(sc.task.initial, rotation, 1, 0, world.pose))
    while world.hands.busy:
        world.wait(0.5)
    assert out.status is MotionStatus.SUCCEEDED, out.reason
    (event,) = [e for e in world.events if e.actor == "human"]
    assert event.what.startswith("rotate j3 by -45.0")
    rel = world.pose.relative_angles()
    off = [abs(((a + 180) % 360) - 180) for a in rel[1:]]  # j2 and j3 both turned to 0
    assert max(off) <= 3.0, rel
    # l1's own heading (the chain's as a whole, free once the robot let go) is not asserted:
    # the hand's correction turns the free chain by some degrees (docs/physics.md)
    assert world.report()["contacts"]["link-link"] == 0


def test_a_human_turning_the_link_the_robot_holds_is_felt_as_a_disturbance() -> None:
    """While Baxter holds l1 and turns l2, the human turns l1 about j2 (the hand takes l1, the
    link a gripper holds): the holding gripper feels a lasting pull and the motion ends
    `disturbed` (or `failed` when the pull beats the pads), never `succeeded`."""
    sc, world, robot = _cell()
    world.humans.append(_TurnsOnce(world.now() + 4.0, 2, 45.0))
    rotation = Rotation(2, Direction.ANTICLOCKWISE, MovingSide.DOWNSTREAM)
    out = robot.execute(command_for(sc.task.initial, rotation, 1, 0, world.pose))
    while world.hands.busy:
        world.wait(0.5)
    assert out.status in (MotionStatus.DISTURBED, MotionStatus.FAILED), (out.status, out.reason)
    assert "someone else" in out.reason or "slipped" in out.reason, out.reason


def test_an_approach_the_wrist_cannot_follow_in_a_line_crosses_in_joint_space() -> None:
    """From home to a grasp the right arm reaches (l2 at (0.035, 0.061) m, the fingers closing
    along 90 deg the other way round): the straight line there, the IK warm-started waypoint
    after waypoint, winds the wrist into its limit; the approach then rises, crosses in joint
    space to above the grasp solved back from the grasp's own solution, and goes down. The path
    is continuous and ends on the grasp."""
    from planhrc.sim.physics.arms import CONTROL_DT, Unreachable
    from planhrc.sim.physics.grasp import GraspSite
    from planhrc.sim.physics.robot import JOINT_SPEED, Lean

    _, world, robot = _cell()
    site, lean = GraspSite(2, (0.035, 0.061), 90.0, 0.6), Lean(0.0, flip=True)
    crossed: list[bool] = []
    cross = robot._approach_from_grasp

    def spy(*args, **kwargs):  # type: ignore[no-untyped-def]
        crossed.append(True)
        return cross(*args, **kwargs)

    robot._approach_from_grasp = spy  # type: ignore[method-assign]
    travel, down = robot._approach_paths(Arm.RIGHT, site, lean, None, None)
    assert crossed == [True]
    targets = np.array(travel.targets + down.targets)
    steps = np.abs(np.diff(targets, axis=0)).max(axis=1)
    assert steps.max() <= 2 * JOINT_SPEED * CONTROL_DT, steps.max()  # no jump anywhere
    end, _ = world.arms.ik[Arm.RIGHT].site(down.targets[-1])
    assert np.linalg.norm(end[:2] - np.array(site.point)) <= 0.003

    def refuse(*args, **kwargs):  # type: ignore[no-untyped-def]
        raise Unreachable("no crossing")

    robot._approach_from_grasp = refuse  # type: ignore[method-assign]
    with pytest.raises(Unreachable):  # without the crossing: the line alone cannot get there
        robot._approach_paths(Arm.RIGHT, site, lean, None, None)


def test_a_plan_tries_the_grasps_farthest_apart_after_the_best_ones() -> None:
    """Half the grasp pairs a plan tries are the best in order; the rest are those whose
    grippers lie farthest apart (the arms' wrists meet over adjacent links when both grasp near
    the joint between them), never one twice."""
    import math

    from planhrc.sim.physics.grasp import grasp_choices, to_try

    obj = parse_scenario(ONE_TURN, "t").task.object
    pose = ObjectPose(obj, (0.0, 0.0), (0.0, 45.0, 45.0))
    choices = grasp_choices(pose, 1, 2, 2, -45.0)
    tried = to_try(choices, 8)
    assert tried[:4] == choices[:4] and len(set(map(id, tried))) == 8

    def apart(c):  # type: ignore[no-untyped-def]
        return math.dist(c.hold.point, c.move.point)

    clean = [c for c in choices[4:] if not c.problems]
    farthest = sorted(clean, key=apart, reverse=True)[:4]
    assert [apart(c) for c in tried[4:]] == [apart(c) for c in farthest]
    assert max(apart(c) for c in tried[4:]) > max(apart(c) for c in choices[:4]) + 0.02


def test_the_grippers_rise_to_travel_height_before_heading_home() -> None:
    """After a turn the grippers let go and rise straight up to travel height before the way
    home: no gripper is sent across the table low, away from where it worked (from approach
    height a joint-space way home swept a gripper through the links and threw l1 15 cm up).
    Where the servos send the grippers, that is: the arms trail their targets by up to 6 cm at
    speed (docs/physics.md)."""
    from planhrc.sim.physics.robot import TRAVEL

    sc, world, robot = _cell()
    top = CELL.table_height
    samples: list[tuple[float, float, float]] = []

    def watch(w) -> None:  # type: ignore[no-untyped-def]
        for arm in Arm:
            p, _ = w.arms.ik[arm].site(w.engine.arm_target(arm))
            samples.append((float(p[0]), float(p[1]), float(p[2]) - top))

    world.observers.append(watch)
    rotation = Rotation(2, Direction.ANTICLOCKWISE, MovingSide.DOWNSTREAM)
    out = robot.execute(command_for(sc.task.initial, rotation, 1, 0, world.pose))
    assert out.status is MotionStatus.SUCCEEDED, out.reason
    worked = np.array([s[:2] for s in samples if s[2] < 0.05])  # grasps and the arc
    assert len(worked) > 0
    for x, y, z in samples:
        if z < TRAVEL - 0.02:
            near = float(np.min(np.linalg.norm(worked - np.array([x, y]), axis=1)))
            assert near <= 0.06, f"a gripper {z * 100:.0f} cm up, {near * 100:.0f} cm from its work"
