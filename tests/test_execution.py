"""The monitor, the robot contract and the simulated robot, world and human: fault paths,
the normative check before every motion, determinism."""

from __future__ import annotations

import dataclasses
import json
import random
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from planhrc.app.episode import build_episode
from planhrc.execution.robot import Arm, MotionCommand, MotionOutcome, MotionStatus, command_for
from planhrc.execution.trace import DecisionKind as K
from planhrc.knowledge.base import MemoryKnowledgeBase
from planhrc.knowledge.state import compatible, state_of
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.orientations import OrientationSet
from planhrc.model.perception import quantize, safe_tolerance
from planhrc.model.pose import ObjectPose
from planhrc.model.rotation import Direction, MovingSide, Rotation
from planhrc.sim.episode import Episode
from planhrc.sim.human import Act, Intervention, OperatorSettings, Trigger
from planhrc.sim.robot import Fault, FaultKind, SimulatedRobot
from planhrc.sim.scenario import Scenario, parse_scenario
from planhrc.sim.soak import random_scenario, run_soak
from planhrc.sim.world import World

FAKES = Path(__file__).parent / "fakes"
THREE = """
name: t
object: {links: 3, orientations: 4}
initial: [0, 90, 90]
goal: [0, 270, 0]
perception: {mode: simulated}
"""


def scenario(extra: str = "", base: str = THREE) -> Scenario:
    """A small scenario with extra YAML appended."""
    return parse_scenario(base + extra, "test.yaml")


class CheckedRobot:
    """The simulated robot, with a check of pre(a_j) against the world's true state at each start."""

    def __init__(self, episode: Episode):
        self.inner = episode.monitor.robot
        self.episode = episode
        self.starts = 0

    def execute(self, command: MotionCommand) -> MotionOutcome:
        """Check, then delegate."""
        m = self.episode.monitor
        # within the perception tolerance of the grid: a rotation stopped part-way a few degrees
        # short of a value of O is read, with certainty, as that value (docs/spec.md §6.2)
        w = self.episode.world
        o = w.pose.object.orientations
        true = quantize(
            w.pose.object, w.now(), w.pose.angles, safe_tolerance(o, 10.0)
        ).configuration
        assert true is not None, "a motion started while the object was off the grid"
        pre = m.kb.preconditions(command.first_step)
        assert compatible(state_of(true, m.settings.formulation), pre), (command, true)
        self.starts += 1
        return self.inner.execute(command)

    def cancel(self, reason: str) -> None:
        """Delegate."""
        self.inner.cancel(reason)


def drive(sc: Scenario) -> Episode:
    """Run an episode with the normative check on every motion start."""
    ep = build_episode(sc)
    checked = CheckedRobot(ep)
    ep.monitor.robot = checked
    ep.run()
    assert checked.starts == len(ep.trace.motions)
    for d in ep.trace.decisions:
        if d.kind is K.EXECUTE:
            assert d.normative is True
    return ep


def kinds(ep: Episode) -> list[K]:
    return [d.kind for d in ep.trace.decisions if d.kind is not K.MONITOR]


# -- robot contract --------------------------------------------------------------------


def test_command_merges_steps_and_signs_the_turn() -> None:
    obj = ArticulatedObject.chain(3, OrientationSet.uniform(8))
    c = Configuration.from_angles(obj, Frame.RELATIVE, [0, 315, 0])
    cw = command_for(c, Rotation(2, Direction.CLOCKWISE), 3, 4)
    assert (cw.steps, cw.first_step, cw.held_link, cw.moving_link) == (3, 4, 1, 2)
    assert cw.relative_delta == pytest.approx(135.0) and cw.target_relative == pytest.approx(90.0)
    up = command_for(c, Rotation(3, Direction.CLOCKWISE, MovingSide.UPSTREAM), 1, 0)
    assert (up.held_link, up.moving_link, up.relative_delta) == (3, 2, pytest.approx(-45.0))


def test_command_on_an_uneven_orientation_set() -> None:
    obj = ArticulatedObject.chain(2, OrientationSet.from_angles([0, 30, 45, 180]))
    c = Configuration.from_angles(obj, Frame.RELATIVE, [0, 45])
    assert command_for(c, Rotation(2, Direction.CLOCKWISE), 1, 0).relative_delta == pytest.approx(
        135
    )
    assert command_for(
        c, Rotation(2, Direction.ANTICLOCKWISE), 2, 0
    ).relative_delta == pytest.approx(-45)


def _world(init: list[int], goal: list[int]) -> World:
    obj = ArticulatedObject.chain(3, OrientationSet.uniform(4))
    config = Configuration.from_angles(obj, Frame.RELATIVE, init)
    return World(ObjectPose.of(config, (-0.23, 0.0)), Goal.from_angles(obj, Frame.RELATIVE, goal))


def test_each_grasp_goes_to_the_closer_arm() -> None:
    w = _world([0, 0, 0], [0, 0, 0])  # l1 on the left of the table, l3 on the right
    robot = SimulatedRobot(w)
    assert robot.assign_arms(1, 2) == (Arm.LEFT, Arm.RIGHT)
    assert robot.assign_arms(3, 2) == (Arm.RIGHT, Arm.LEFT)
    assert robot.assign_arms(0, 1) == (None, Arm.LEFT)


def _execute(fault: Fault | None) -> tuple[World, MotionOutcome]:
    w = _world([0, 0, 0], [0, 180, 0])
    config = Configuration.from_angles(w.pose.object, Frame.RELATIVE, [0, 0, 0])
    robot = SimulatedRobot(w, faults=(fault,) if fault else ())
    return w, robot.execute(command_for(config, Rotation(2, Direction.CLOCKWISE), 2, 0))


def test_robot_success_takes_simulated_time() -> None:
    w, out = _execute(None)
    assert out.status is MotionStatus.SUCCEEDED and out.steps_done == 2
    assert [b.behaviour.value for b in out.behaviours] == [
        "grasp_and_hold",
        "grasp_and_move",
        "rotate",
    ]
    assert out.end - out.start == pytest.approx(2 + 2 + 4 + 0.5)
    assert w.pose.relative_angles()[1] == pytest.approx(180.0)
    assert w.partial is None and w.true_configuration() is not None


@pytest.mark.parametrize(
    ("fault", "status", "turned"),
    [
        (Fault(FaultKind.GRASP_FAILS, 1, 0.2), MotionStatus.FAILED, 0.0),
        (Fault(FaultKind.GRASP_FAILS, 1, 0.8), MotionStatus.FAILED, 0.0),
        (Fault(FaultKind.STOPS_PARTWAY, 1, 0.5), MotionStatus.PARTIAL, 90.0),
        (Fault(FaultKind.OBSTRUCTED, 1, 0.5), MotionStatus.CANCELLED, 0.0),
    ],
)
def test_robot_faults(fault: Fault, status: MotionStatus, turned: float) -> None:
    w, out = _execute(fault)
    assert out.status is status and out.reason
    assert out.degrees_done == pytest.approx(turned)
    assert w.pose.relative_angles()[1] == pytest.approx(turned)
    assert w.partial is not None  # remembered for the human to complete
    w.complete_partial()
    assert w.pose.relative_angles()[1] == pytest.approx(180.0)


def test_interventions_fire_at_their_trigger() -> None:
    w = _world([0, 0, 0], [0, 0, 0])
    iv = Intervention(Trigger.AT, 1.0, Act.ROTATE, joint=3, degrees=90)
    assert not iv.due(w)
    w.wait(1.0)
    assert iv.due(w)
    during = Intervention(Trigger.DURING_STEP, 1, Act.TURN, fraction=0.5, degrees=90)
    assert not during.due(w)


# -- the monitor's decisions and every fault path ---------------------------------------


def test_grasp_failure_retries_the_same_step() -> None:
    ep = drive(scenario("robot: {faults: [{kind: grasp_fails, motion: 1}]}\n"))
    assert ep.trace.motions[0].status is MotionStatus.FAILED
    executes = [d.step for d in ep.trace.decisions if d.kind is K.EXECUTE]
    assert executes[:2] == [0, 0] and kinds(ep)[-1] is K.GOAL_REACHED


def test_obstructed_arm_cancels_and_retries() -> None:
    ep = drive(scenario("robot: {faults: [{kind: obstructed, motion: 1}]}\n"))
    assert ep.trace.motions[0].status is MotionStatus.CANCELLED
    assert "obstructed" in ep.trace.motions[0].reason and kinds(ep)[-1] is K.GOAL_REACHED


def test_stop_on_a_whole_step_resumes_from_the_matching_state() -> None:
    # j2 90 -> 270 is two merged steps, by 0 (through 180 j2 would fold flat back); stopping
    # half-way leaves it exactly on 0 = se2
    extra = "robot: {faults: [{kind: stops_partway, motion: 1, fraction: 0.5}]}\n"
    ep = drive(scenario(extra, THREE.replace("goal: [0, 270, 0]", "goal: [0, 270, 90]")))
    assert ep.trace.motions[0].status is MotionStatus.PARTIAL
    resume = next(d for d in ep.trace.decisions if d.kind is K.RESUME)
    assert resume.step == 1 and kinds(ep)[-1] is K.GOAL_REACHED


def test_stop_off_the_grid_waits_for_the_human_then_resumes() -> None:
    extra = (
        "robot: {faults: [{kind: stops_partway, motion: 1, fraction: 0.3}]}\n"
        "human: {script: [{on_request: 3, complete_partial: true}]}\n"
    )
    ep = drive(scenario(extra))
    k = kinds(ep)
    assert k[:3] == [K.PLAN, K.EXECUTE, K.WAIT] and k[-1] is K.GOAL_REACHED
    assert any(e.what.startswith("complete") for e in ep.world.events)
    assert any(not p.certain for p in ep.trace.perceptions)


def test_no_plan_waits_for_the_human_then_replans() -> None:
    # a free object cannot turn l1 itself: the goal needs the human
    extra = "human: {script: [{on_request: 2, turn: {degrees: 90}}]}\n"
    ep = drive(scenario(extra, THREE.replace("goal: [0, 270, 0]", "goal: [90, 0, 0]")))
    k = kinds(ep)
    assert k[0] is K.WAIT and "no plan exists" in ep.trace.decisions[0].reason
    assert K.REPLAN in k and k[-1] is K.GOAL_REACHED


def test_no_plan_and_no_help_waits_without_acting() -> None:
    sc = scenario(
        "timing: {time_limit_s: 20}\n", THREE.replace("goal: [0, 270, 0]", "goal: [90, 0, 0]")
    )
    ep = build_episode(sc)
    summary = ep.run()
    assert not summary.reached and summary.end_reason == "time limit"
    assert set(kinds(ep)) == {K.WAIT} and not ep.trace.motions
    assert ep.world.help_reason is not None and "no plan" in ep.world.help_reason


def test_no_plan_and_nobody_left_to_help_ends_after_the_help_wait() -> None:
    """Waiting longer than help_wait_s for a human who has nothing left to do changes nothing."""
    sc = scenario(
        "timing: {help_wait_s: 5}\n", THREE.replace("goal: [0, 270, 0]", "goal: [90, 0, 0]")
    )
    summary = build_episode(sc).run()
    assert not summary.reached and summary.sim_time_s < 10
    assert summary.end_reason.startswith("no help came within 5 s of asking: no plan exists")


def test_a_pending_answer_to_the_request_keeps_the_episode_open() -> None:
    extra = "timing: {help_wait_s: 2}\nhuman: {script: [{on_request: 4, turn: {degrees: 90}}]}\n"
    ep = drive(scenario(extra, THREE.replace("goal: [0, 270, 0]", "goal: [90, 0, 0]")))
    assert kinds(ep)[-1] is K.GOAL_REACHED  # the human answered after 4 s, past help_wait_s


def _planner(tmp_path: Path, script: str, *extra: str) -> str:
    argv = [sys.executable, str(FAKES / script), "{domain}", "{problem}", "{plan}", *extra]
    return "command:" + " ".join(argv)


def test_failed_plans_are_retried_then_the_robot_asks_with_the_reason(tmp_path: Path) -> None:
    """A planner error is no proof that no plan exists: the robot plans again from the same
    state, and asks the human after plan_attempts failures in a row, saying why."""
    counter = tmp_path / "calls"
    text = yaml.safe_dump({"planner": _planner(tmp_path, "fails_first.py", str(counter), "99"),
                           "timing": {"help_wait_s": 5}})  # fmt: skip
    ep = build_episode(scenario(text))
    summary = ep.run()
    reasons = [d.reason for d in ep.trace.decisions]
    assert "attempt 1 of 3; planning again" in reasons[0]
    assert "attempt 2 of 3; planning again" in reasons[1]
    assert "the planner failed 3 times in a row (the last: error:" in reasons[2]
    assert reasons[2].endswith("asking the human to intervene")
    assert int(counter.read_text()) == 3  # no plan is tried again from the same state
    assert summary.end_reason.startswith("no help came within 5 s of asking: the planner failed 3")


def test_a_plan_found_on_a_retry_is_followed(tmp_path: Path) -> None:
    counter = tmp_path / "calls"
    text = yaml.safe_dump({"planner": _planner(tmp_path, "fails_first.py", str(counter), "2")})
    ep = drive(scenario(text))
    assert kinds(ep)[:3] == [K.WAIT, K.WAIT, K.REPLAN] and kinds(ep)[-1] is K.GOAL_REACHED
    assert ep.world.help_since is None and int(counter.read_text()) == 3


def test_a_planner_that_always_times_out_ends_the_run_in_a_few_decisions(tmp_path: Path) -> None:
    """The real command: ``planhrc run`` of a scenario whose planner times out on every call."""
    text = yaml.safe_dump(
        {
            "object": {"links": 3, "orientations": 4},
            "initial": [0, 90, 90],
            "goal": [0, 0, 0],
            "planner": _planner(tmp_path, "hang.py"),
            "timeout_s": 0.2,
            "perception": {"mode": "simulated"},
        }
    )
    (tmp_path / "s.yaml").write_text(text)
    res = subprocess.run(
        [sys.executable, "-m", "planhrc.cli.main", "run", str(tmp_path / "s.yaml"), "--quiet",
         "--kb", "memory", "--out", str(tmp_path / "out"), "--json"],
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert res.returncode == 1, res.stderr
    summary = json.loads(res.stdout)
    assert summary["end_reason"].startswith(
        "no help came within 30 s of asking: the planner failed"
    )
    assert "timeout" in summary["end_reason"] and sum(summary["decisions"].values()) <= 40


def test_a_failed_plan_does_not_record_a_stale_perception() -> None:
    # the knowledge base holds one entry per certain perception, at the time it was taken
    sc = scenario(
        "timing: {time_limit_s: 5}\n", THREE.replace("goal: [0, 270, 0]", "goal: [90, 0, 0]")
    )
    ep = build_episode(sc)
    ep.run()
    kb = ep.monitor.kb
    assert isinstance(kb, MemoryKnowledgeBase)
    assert [t for t, _ in kb.history] == [p.time for p in ep.trace.perceptions if p.certain]


def test_uncertain_perception_never_acts() -> None:
    ep = build_episode(
        scenario("perception: {mode: simulated, occlusion: 1.0}\ntiming: {time_limit_s: 10}\n")
    )
    ep.run()
    assert set(kinds(ep)) == {K.WAIT} and not ep.trace.motions
    assert all("uncertain" in d.reason for d in ep.trace.decisions)


def test_normative_check_lets_a_changed_state_proceed() -> None:
    # late in a1 the human turns j2 further: se2 no longer matches, pre(a2) (about j3) holds
    # (the goal folds j2 flat back: a test of the abstract model, so collisions are ignored)
    extra = "human: {script: [{during_step: 1, fraction: 0.95, rotate: {joint: 2, degrees: 90}}]}\n"
    extra += "ignore_collisions: true\n"
    ep = drive(scenario(extra, THREE.replace("goal: [0, 270, 0]", "goal: [0, 180, 0]")))
    second = [d for d in ep.trace.decisions if d.kind is K.EXECUTE][1]
    assert second.step == 1 and "meets pre(a2), the normative check" in second.reason
    assert K.REPLAN in kinds(ep) and kinds(ep)[-1] is K.GOAL_REACHED


def test_plan_done_but_goal_not_met_replans() -> None:
    # as the last motion releases the links the human undoes j2: the plan ends short of the goal
    # (earlier in that motion the grippers hold l2 and l3, and the world refuses the turn)
    extra = "human: {script: [{during_step: 2, fraction: 0.97, rotate: {joint: 2, degrees: 90}}]}\n"
    ep = drive(scenario(extra, THREE.replace("goal: [0, 270, 0]", "goal: [0, 0, 0]")))
    replan = next(d for d in ep.trace.decisions if d.kind is K.REPLAN)
    assert "plan is done" in replan.reason and kinds(ep)[-1] is K.GOAL_REACHED


def test_random_episodes_respect_the_normative_check() -> None:
    for i in range(25):
        sc, reachable = random_scenario(3, i, validate=False)
        ep = drive(sc)
        if reachable:
            assert ep.trace.decisions[-1].kind in (K.GOAL_REACHED, K.MONITOR), sc.name


def test_episodes_are_deterministic() -> None:
    sc = dataclasses.replace(
        scenario(
            "robot: {random_faults: {grasp_fails: 0.2, stops_partway: 0.2, obstructed: 0.1}}\n"
        ),
        operator=OperatorSettings(rate_per_s=0.1, budget=3, active_s=60),
        seed=11,
    )
    a, b = build_episode(sc), build_episode(sc)
    a.run(), b.run()
    key = [(d.time, d.kind, d.reason) for d in a.trace.decisions]
    assert key == [(d.time, d.kind, d.reason) for d in b.trace.decisions]
    assert [e.what for e in a.world.events] == [e.what for e in b.world.events]


def test_random_operator_helps_with_a_partial_rotation() -> None:
    from planhrc.sim.human import RandomOperator

    w, _ = _execute(Fault(FaultKind.STOPS_PARTWAY, 1, 0.3))
    op = RandomOperator(OperatorSettings(budget=0, help_delay_s=1.0), random.Random(0))
    w.humans.append(op)
    w.request("uncertain", w.now())
    w.wait(1.5)
    assert w.pose.relative_angles()[1] == pytest.approx(180.0)


def test_soak_reaches_every_reachable_goal() -> None:
    report = run_soak(30, seed=7, validate=False)
    assert report.crashed == 0, report.crashes
    assert report.reached_reachable == report.reachable, report.missed
    assert report.totals()["steps_over_optimum"] >= 1.0


def test_a_soak_counts_a_scenario_the_physics_cell_refuses_apart_from_crashes() -> None:
    """The physics cell refuses at load an object no placement keeps in reach: the soak counts
    it as refused, with the reason (not a crash, not a miss); in the kinematic world the same
    refusal of a drawn scenario is a crash (a bug of the draw)."""
    from planhrc.errors import InvalidValueError

    def refuse(scenario: Scenario) -> Episode:
        raise InvalidValueError(f"scenario {scenario.name}: l2 lies out of both arms' reach")

    seen: list[tuple[int, dict[str, object]]] = []
    report = run_soak(
        3,
        seed=7,
        validate=False,
        world="physics",
        build=refuse,
        progress=lambda i, outcome: seen.append((i, outcome.as_dict())),
    )
    assert (report.refused, report.crashed, report.reachable) == (3, 0, 0)
    assert report.refusals[0].startswith("episode 0: scenario soak-7-0: l2 lies out of")
    # each episode's line (``soak --out``) says why it was refused, not just its number
    assert [i for i, _ in seen] == [0, 1, 2]
    assert seen[1][1] == {"refused": "scenario soak-7-1: l2 lies out of both arms' reach"}
    crashes: list[dict[str, object]] = []
    kinematic = run_soak(
        2, seed=7, validate=False, build=refuse, progress=lambda i, o: crashes.append(o.as_dict())
    )
    assert (kinematic.refused, kinematic.crashed) == (0, 2)
    assert list(crashes[0]) == ["crashed"] and "out of both arms' reach" in str(crashes[0])
