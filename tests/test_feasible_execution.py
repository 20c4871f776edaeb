"""Physical feasibility in execution (docs/spec.md §8, issue 10): the monitor never starts a motion
that is not free of contacts, the simulated world stops a robot motion at its first contact, refuses
a human turn of a link a gripper holds, and the random human never makes a contact."""

from __future__ import annotations

import dataclasses
import math
import random
from pathlib import Path

import numpy as np
import pytest

from planhrc.app.episode import HandPlacer, build_episode, camera_perceiver
from planhrc.errors import InvalidValueError
from planhrc.execution.robot import MotionStatus, command_for
from planhrc.execution.trace import DecisionKind as K
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.geometry import Feasibility, Geometry, Region
from planhrc.model.orientations import OrientationSet
from planhrc.model.pose import ObjectPose
from planhrc.model.rotation import Direction, Rotation, replay
from planhrc.perception.objectfile import load_object_geometry
from planhrc.planning.exact import plan_exact
from planhrc.planning.feasible import check_plan
from planhrc.sim.episode import Episode
from planhrc.sim.human import OperatorSettings, RandomOperator, untangle
from planhrc.sim.robot import SimulatedRobot
from planhrc.sim.scenario import ScenarioError, load_scenario, parse_scenario
from planhrc.sim.soak import random_scenario, run_soak
from planhrc.sim.world import EventKind, World

# l3 turning up about j3 from the straight pose sweeps over the box: the one-step optimum of the
# abstract model hits it, a three-step plan (l2 down, l3 up, l2 back) goes round it.
BOX = [[0.15, 0.1], [0.19, 0.1], [0.19, 0.14], [0.15, 0.14]]
AROUND = f"""
name: around-the-box
object: {{links: 3, orientations: 4}}
initial: [0, 0, 0]
goal: [0, 0, 90]
obstacles: [{{name: box, points: {BOX}}}]
perception: {{mode: simulated}}
"""


def _episode(text: str, **changes: object) -> Episode:
    sc = dataclasses.replace(parse_scenario(text, "t.yaml"), **changes)
    return build_episode(sc)


def _seen(ep: Episode) -> set[tuple[int, ...]]:
    """Every configuration the world was in at a certain perception."""
    return {
        p.configuration.to(Frame.RELATIVE).indices
        for p in ep.trace.perceptions
        if p.configuration is not None and p.certain
    }


class BoxInspector:
    """An independent check of the obstacle, run at every tick: no point of any link (a grid
    over each link rectangle) lies inside the box by more than the 1 mm tolerance."""

    def __init__(self, box: list[list[float]]):
        self.lo = np.min(box, axis=0) + 0.001
        self.hi = np.max(box, axis=0) - 0.001
        self.ticks = 0

    def act(self, world: World) -> None:
        """Look at the true pose."""
        self.ticks += 1
        pose = world.pose
        for (x, y), angle, link in zip(pose.joints(), pose.angles, pose.object.links, strict=False):
            u = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])
            v = np.array([-u[1], u[0]])
            for s in np.linspace(0, link.length, 40):
                for w in np.linspace(-link.width / 2, link.width / 2, 5):
                    p = np.array([x, y]) + s * u + w * v
                    assert not (np.all(p > self.lo) and np.all(p < self.hi)), (world.now(), p)

    def pending(self, world: World) -> bool:
        """Never keeps the episode open."""
        return False


def test_an_obstacle_in_a_scenario_is_never_touched() -> None:
    sc = parse_scenario(AROUND, "t.yaml")
    g = sc.task.geometry
    assert g is not None and [r.name for r in g.obstacles] == ["box"]
    relaxed = plan_exact(sc.task).plan
    assert relaxed is not None and len(relaxed) == 1
    hit = check_plan(Feasibility(sc.task.object, g), sc.task.initial, relaxed)
    assert hit is not None and "obstacle 'box'" in hit.contact.describe()
    inspector = BoxInspector(BOX)
    ep = build_episode(sc, extra_humans=(inspector,))
    summary = ep.run()
    assert summary.reached and summary.contacts == 0
    assert summary.steps_executed == 3 and summary.optimum == 3
    assert summary.feasible_plans == summary.plans == 1 and inspector.ticks > 50


class Recorder:
    """Ground truth at every tick: each grid configuration the object passes through, and
    whether it was ever in contact (by the feasibility tests, applied from outside the world)."""

    def __init__(self, feasibility: Feasibility):
        self.feasibility = feasibility
        self.configs: set[tuple[int, ...]] = set()
        self.contact = False

    def act(self, world: World) -> None:
        """Look at the true pose."""
        c = world.true_configuration()
        if c is not None:
            self.configs.add(c.to(Frame.RELATIVE).indices)
        self.contact |= self.feasibility.pose_contact(world.pose) is not None

    def pending(self, world: World) -> bool:
        """Never keeps the episode open."""
        return False


def test_the_demo_plan_goes_round_the_crossing() -> None:
    # the abstract optimum passes through relative(0,0,90,135,0), where l5 lies across l1
    text = "name: d\nobject: {links: 5, orientations: 8}\ninitial: [0, 45, 315, 90, 0]\n"
    text += "goal: [0, 0, 90, 270, 45]\nperception: {mode: simulated}\n"
    crossing = (0, 0, 2, 3, 0)  # indices of relative(0,0,90,135,0)
    runs = []
    for extra in ("ignore_collisions: true\n", ""):
        sc = parse_scenario(text + extra, "d.yaml")
        task = sc.task
        rec = Recorder(Feasibility(task.object, Geometry(base=sc.start_base)))
        ep = build_episode(sc, extra_humans=(rec,))
        assert ep.run().reached
        runs.append((ep, rec))
    (_, seen_abstract), (ep, seen) = runs
    assert crossing in seen_abstract.configs and seen_abstract.contact
    assert crossing not in seen.configs and not seen.contact
    summary = ep.run()
    assert summary.contacts == 0 and summary.feasible_plans == summary.plans >= 1
    feas = Feasibility(ep.scenario.task.object, ep.scenario.task.geometry)
    for d in ep.trace.decisions:
        if d.plan:
            assert d.state is not None and check_plan(feas, d.state, d.plan) is None


def test_the_abstract_plan_is_stopped_at_its_first_contact() -> None:
    # the world keeps physical truth even when the plan ignored it
    obj = ArticulatedObject.chain(5, OrientationSet.uniform(8))
    before = Configuration.from_angles(obj, Frame.RELATIVE, [0, 0, 90, 90, 0])
    feas = Feasibility(obj, Geometry())
    w = World(ObjectPose.of(before), Goal.of(before), feasibility=feas)
    out = SimulatedRobot(w).execute(command_for(before, Rotation(4, Direction.CLOCKWISE), 4, 4))
    assert out.status is MotionStatus.OBSTRUCTED and "l5 overlaps l1" in out.reason
    assert 0 < out.degrees_done < 45 and out.steps_done == 0
    assert feas.pose_contact(w.pose) is None  # stopped short of the contact, not inside it
    assert [e.kind for e in w.events] == [EventKind.CONTACT] and w.partial is None


def test_the_monitor_never_starts_an_infeasible_motion() -> None:
    # hand the monitor the abstract plan at the state before its merged 180-degree turn of j4
    text = "name: d\nobject: {links: 5, orientations: 8}\ninitial: [0, 0, 90, 90, 0]\n"
    text += "goal: [0, 0, 90, 270, 45]\nperception: {mode: simulated}\n"
    ep = _episode(text)
    m = ep.monitor
    plan = plan_exact(dataclasses.replace(ep.scenario.task, geometry=None)).plan
    assert plan is not None and plan[0] == Rotation(4, Direction.CLOCKWISE)
    m.kb.store_plan(ep.scenario.task.initial, plan)
    m.plan, m.next, m.planned_once = m.kb.plan(), 0, True
    d = m.step()
    assert [x.kind for x in d] == [K.REPLAN] and not ep.trace.motions
    assert "is not feasible from this state (l5 overlaps l1" in d[0].reason
    assert m.plan is not None and m.plan != plan
    feas = Feasibility(ep.scenario.task.object, ep.scenario.task.geometry)
    assert check_plan(feas, ep.scenario.task.initial, m.plan) is None
    summary = ep.run()
    assert summary.reached and summary.contacts == 0


def test_a_human_turning_a_held_link_disturbs_the_motion() -> None:
    # while a1 turns j2 (the grippers hold l1 and l2) the human tries to turn j2 itself
    text = "name: h\nobject: {links: 3, orientations: 4}\ninitial: [0, 90, 90]\ngoal: [0, 0, 0]\n"
    text += "perception: {mode: simulated}\n"
    text += "human: {script: [{during_step: 1, fraction: 0.7, rotate: {joint: 2, degrees: 90}}, "
    text += "{on_request: 1.0, complete_partial: true}]}\n"  # then finishes the stopped turn
    ep = _episode(text)
    summary = ep.run()
    first = ep.trace.motions[0]
    assert first.status is MotionStatus.DISTURBED
    # turning j2 moves l2 and l3; l2 is in a gripper (l1 is held too, but does not move)
    assert "l2 is held by the" in first.reason and "l1 is held" not in first.reason
    conflicts = [e for e in ep.world.events if e.kind is EventKind.CONFLICT]
    # the refused turn changed nothing: the one human change is the completion asked for
    assert len(conflicts) == 1 and summary.conflicts == 1 and summary.human_events == 1
    assert conflicts[0].pose.relative_angles()[1] == pytest.approx(67.5)
    # the turn was refused, and the monitor perceived again before its next decision
    after = [p for p in ep.trace.perceptions if p.time >= first.end]
    assert after and summary.reached and summary.contacts == 0


def test_a_human_turning_a_free_link_during_a_motion_is_no_conflict() -> None:
    # Figure 16: while the robot turns l2 the human turns l3 — l3 is in no gripper
    ep = build_episode(
        dataclasses.replace(load_scenario("paper-fig16"), perception_mode="simulated")
    )
    summary = ep.run()
    assert summary.reached and summary.conflicts == 0 and summary.human_events == 2


def test_a_perceived_contact_asks_the_human_and_names_the_links() -> None:
    # l3 starts across l1 (lifted over it); asked for help, the human puts it back
    text = "name: c\nobject: {links: 3, orientations: 8, length: 0.1}\ninitial: [0, 135, 135]\n"
    text += "goal: [0, 90, 0]\nperception: {mode: simulated}\n"
    text += "human: {script: [{on_request: 1.0, rotate: {joint: 3, degrees: -135}}]}\n"
    ep = _episode(text)
    summary = ep.run()
    waits = [d for d in ep.trace.decisions if d.kind is K.WAIT]
    assert waits and "in contact (l3 overlaps l1)" in waits[0].reason
    assert ep.trace.motions[0].start > waits[0].time
    assert summary.reached and summary.contacts == 1  # the start's, from ground truth


@pytest.mark.parametrize(
    ("links", "initial", "goal"),
    [
        (3, "[0, 135, 135]", "[0, 90, 0]"),  # l3 across l1
        (5, "[0, 90, 135, 135, 0]", "[0, 0, 0, 0, 0]"),  # l4 across l2
        (4, "[0, 0, 180, 0]", "[0, 0, 90, 0]"),  # j3 folded flat back
    ],
)
def test_the_random_human_asked_for_help_lifts_a_crossed_object_free(
    links: int, initial: str, goal: str
) -> None:
    """A crossed start: the monitor waits and asks; the random operator lifts the links free
    (the one change it makes that is not a planar motion) and the robot then reaches the goal."""
    text = f"name: c\nobject: {{links: {links}, orientations: 8, length: 0.1}}\n"
    text += f"initial: {initial}\ngoal: {goal}\nperception: {{mode: simulated}}\n"
    text += "human: {random: {rate_per_s: 0.0, budget: 0, helps: true, help_delay_s: 1.0}}\n"
    ep = _episode(text)
    summary = ep.run()
    lifts = [e for e in ep.world.events if e.what.startswith("lift the links free")]
    feas = ep.world.feasibility
    assert feas is not None and len(lifts) == 1
    assert feas.pose_contact(lifts[0].pose) is None  # by the same check as the world's
    waits = [d for d in ep.trace.decisions if d.kind is K.WAIT]
    assert waits and "in contact" in waits[0].reason
    assert summary.reached and summary.contacts == 1  # the start's, none after


def test_untangling_leaves_a_held_or_free_object_alone() -> None:
    text = "name: c\nobject: {links: 3, orientations: 8, length: 0.1}\n"
    text += "initial: [0, 90, 0]\ngoal: [0, 0, 0]\nperception: {mode: simulated}\n"
    world = _episode(text).world
    assert not untangle(world, "human")  # free of contact: nothing to do
    crossed = _episode(text.replace("[0, 90, 0]", "[0, 135, 135]")).world
    crossed.grip(2, "left")
    assert not untangle(crossed, "human") and not any(
        e.what.startswith("lift") for e in crossed.events
    )


def test_the_random_human_never_makes_a_contact() -> None:
    # a crowded start: 71% of the single turns of this folded object would cross a link
    obj = ArticulatedObject.chain(6, OrientationSet.uniform(8))
    c = Configuration.from_angles(obj, Frame.RELATIVE, [0, 270, 270, 225, 135, 315])
    feas = Feasibility(obj, Geometry())
    assert feas.state_contact(c.absolute_degrees(), (0.0, 0.0)) is None
    w = World(ObjectPose.of(c), Goal.of(c), feasibility=feas)
    op = RandomOperator(
        OperatorSettings(rate_per_s=10.0, budget=40, active_s=1e9), random.Random(3)
    )
    w.humans.append(op)
    w.wait(30.0)
    moves = [e for e in w.events if e.kind is EventKind.CHANGE]
    assert len(moves) >= 10 and not w.contacts
    for e in moves:
        assert feas.pose_contact(e.pose) is None


def test_the_same_operator_without_geometry_would_cross() -> None:
    # the check above can fail: without feasibility the operator's moves do cross
    obj = ArticulatedObject.chain(6, OrientationSet.uniform(8))
    c = Configuration.from_angles(obj, Frame.RELATIVE, [0, 270, 270, 225, 135, 315])
    feas = Feasibility(obj, Geometry())
    w = World(ObjectPose.of(c), Goal.of(c))
    op = RandomOperator(
        OperatorSettings(rate_per_s=10.0, budget=40, active_s=1e9), random.Random(3)
    )
    w.humans.append(op)
    w.wait(30.0)
    assert any(feas.pose_contact(e.pose) is not None for e in w.events)


def test_soak_episodes_are_physical_and_free_of_contacts() -> None:
    sc, _ = random_scenario(0, 0)
    assert sc.task.geometry is not None
    report = run_soak(15, seed=4, validate=False)
    assert report.crashed == 0 and report.reached_reachable == report.reachable
    assert report.contacts == 0 and all(s.physical for s in report.summaries)
    assert sum(s.plans for s in report.summaries) == sum(s.feasible_plans for s in report.summaries)


def test_camera_mode_draws_the_hand_of_the_occlusion() -> None:
    pytest.importorskip("cv2", reason="camera perception needs OpenCV (planhrc[camera])")
    from planhrc.perception.render import NO_DEGRADATION, SKIN, Camera, Scene, render

    def perceive(occlusion: float) -> tuple[object, object]:
        text = AROUND.replace("{mode: simulated}", f"{{mode: camera, occlusion: {occlusion}}}")
        sc = parse_scenario(text, "t.yaml")
        perceiver = camera_perceiver(sc, build_episode(sc).world)
        reading = perceiver.perceive(0.0)  # type: ignore[attr-defined]
        return reading, perceiver.frames  # type: ignore[attr-defined]

    reading, frames = perceive(1.0)
    assert min(frames.last.visibility) < 0.5  # type: ignore[attr-defined]
    assert not reading.certain  # type: ignore[attr-defined]
    scene = frames.scene()  # type: ignore[attr-defined]
    assert scene.hand is not None
    camera = Camera.framing(scene.pose, margin=0.1)
    with_hand = render(scene, camera, imaging=NO_DEGRADATION).image
    without = render(Scene(scene.pose), camera, imaging=NO_DEGRADATION).image
    skin = np.all(with_hand == np.array(SKIN, dtype=np.uint8), axis=2)
    assert skin.sum() > 2000 and not np.all(without == np.array(SKIN, dtype=np.uint8), axis=2).any()
    reading, frames = perceive(0.0)
    assert reading.certain and frames.scene().hand is None  # type: ignore[attr-defined]


def test_hands_follow_the_occlusion_rate() -> None:
    obj = ArticulatedObject.chain(4, OrientationSet.uniform(8))
    pose = ObjectPose.of(Configuration.from_angles(obj, Frame.RELATIVE, [0, 0, 0, 0]))
    placer = HandPlacer(0.1, random.Random(0))
    shown = sum(placer.place(pose) is not None for _ in range(4000)) / 4000
    assert shown == pytest.approx(1 - 0.9**4, abs=0.03)
    assert HandPlacer(0.0, random.Random(0)).place(pose) is None


def test_anchored_upstream_scenario_is_refused_in_one_line() -> None:
    text = "name: a\nobject: {links: 3, orientations: 4, anchored: true}\nupstream: true\n"
    text += "initial: [0, 90, 90]\ngoal: [0, 0, 0]\n"
    with pytest.raises(ScenarioError) as err:
        parse_scenario(text, "a.yaml")
    message = str(err.value)
    assert message.startswith("a.yaml: upstream: an anchored object has no upstream rotations")
    assert "drag the fixture" in message and "\n" not in message
    abstract = parse_scenario(text + "ignore_collisions: true\n", "a.yaml")
    assert abstract.task.geometry is None and abstract.task.moves.has_upstream


def test_scenario_geometry_keys() -> None:
    text = AROUND.replace(
        "object: {links: 3, orientations: 4}", "object: {links: 3, orientations: 4, max_fold: 120}"
    )
    text += "table: [[-0.5, -0.4], [0.5, -0.4], [0.5, 0.4], [-0.5, 0.4]]\n"
    g = parse_scenario(text, "t.yaml").task.geometry
    assert g is not None and g.max_fold == (None, 120.0, 120.0) and g.table is not None
    assert g.base == pytest.approx((-0.2325, 0.0))
    per_joint = AROUND.replace("orientations: 4}", "orientations: 4, max_fold: {j3: 90}}")
    assert parse_scenario(per_joint, "t.yaml").task.geometry.max_fold == (None, None, 90.0)  # type: ignore[union-attr]
    for bad, fragment in [
        ("orientations: 4, max_fold: 180}", "object.max_fold"),
        ("orientations: 4, max_fold: {j1: 90}}", "j1 of a free object is its heading"),
    ]:
        with pytest.raises(ScenarioError, match=fragment):
            parse_scenario(AROUND.replace("orientations: 4}", bad), "t.yaml")
    with pytest.raises(ScenarioError, match="ignore_collisions: true is the paper's abstract"):
        parse_scenario(AROUND + "ignore_collisions: true\n", "t.yaml")
    # an obstacle over the start: the planner says so, and the robot never moves
    over = AROUND.replace(str(BOX), "[[0.0, -0.01], [0.02, -0.01], [0.02, 0.01]]")
    ep = _episode(over)
    ep.run()
    assert not ep.trace.motions
    assert any("obstacle" in d.reason for d in ep.trace.decisions if d.kind is K.WAIT)


def test_object_file_geometry(tmp_path: Path) -> None:
    f = tmp_path / "obj.yaml"
    f.write_text(
        "links: 4\norientations: 8\nmax_fold: {j2: 135}\n"
        "obstacles: [{name: cup, points: [[0.3, 0.3], [0.35, 0.3], [0.35, 0.35]]}]\n"
    )
    obj, g = load_object_geometry(f)
    assert obj.n == 4 and g is not None
    assert g.max_fold == (None, 135.0, None, None) and g.obstacles[0] == Region(
        "cup", ((0.3, 0.3), (0.35, 0.3), (0.35, 0.35))
    )
    f.write_text("links: 4\norientations: 8\nignore_collisions: true\n")
    assert load_object_geometry(f)[1] is None
    f.write_text("links: 4\norientations: 8\ntable: [[0, 0], [1, 0]]\n")
    with pytest.raises(InvalidValueError, match=r"obj.yaml: table must be a list of at least 3"):
        load_object_geometry(f)


def test_ros_human_topic_and_ontology_refuse_upstream_turns_of_an_anchored_object() -> None:
    pytest.importorskip("rclpy", reason="the ROS 2 nodes need the ros extra (rclpy)")
    pytest.importorskip("owlready2", reason="the ontology needs the ontology extra (owlready2)")
    from planhrc.errors import UnsupportedError
    from planhrc.model.rotation import MotionModel
    from planhrc.ontology.kb import OntologyKnowledgeBase
    from planhrc.ros.sim import intervention_of

    doc = {"act": "rotate", "joint": 2, "degrees": 90, "upstream": True}
    with pytest.raises(InvalidValueError, match="anchored object has no upstream rotations"):
        intervention_of(doc, 3, anchored=True, physical=True)
    assert intervention_of(doc, 3, anchored=True, physical=False).upstream
    obj = ArticulatedObject.chain(3, OrientationSet.uniform(4), anchored=True)
    motion = MotionModel.for_object(obj, upstream=True)
    with pytest.raises(UnsupportedError, match=r"drag the fixture.*ignore_collisions=True"):
        OntologyKnowledgeBase(obj, motion=motion)
    OntologyKnowledgeBase(obj, motion=motion, ignore_collisions=True).close()


def test_reordered_plans_keep_every_step() -> None:
    # regression (found by tests/test_feasibility.py): the planner's reorderings of the
    # collision-ignoring optimum once dropped the unfolding steps, and a 3-step plan that misses
    # the goal came back as optimal
    from fractions import Fraction

    from planhrc.model.orientations import JointLimits
    from planhrc.model.task import PlanningTask
    from planhrc.pddl.encoding import Encoding
    from planhrc.planning.backend import BuiltinPlanner

    limits = [None, None, None, JointLimits(Fraction(216), Fraction(72)), None, None]
    obj = ArticulatedObject.chain(6, OrientationSet.uniform(5), anchored=True, limits=limits)
    init = Configuration(obj, Frame.RELATIVE, (0, 0, 0, 3, 0, 0))
    goal = Goal(obj, Frame.RELATIVE, (None, None, 2, 1, None, None))
    task = PlanningTask(obj, init, goal, geometry=Geometry())
    result = BuiltinPlanner().solve(Encoding.native(task), 5.0)
    assert result.has_plan and goal.satisfied_by(replay(init, result.plan)[-1])
