"""The paper's cooperation examples (Figures 14–17) and the demo, driven end to end, and the
scenario files' schema errors."""

from __future__ import annotations

import pytest

from planhrc.app.episode import build_episode
from planhrc.execution.robot import MotionStatus
from planhrc.execution.trace import DecisionKind as K
from planhrc.sim.episode import Episode
from planhrc.sim.scenario import (
    ScenarioError,
    load_scenario,
    parse_scenario,
    shipped_scenarios,
)


def run(name: str, **changes: object) -> Episode:
    """A shipped scenario with the fast simulated perceiver and the in-memory knowledge base."""
    import dataclasses

    scenario = dataclasses.replace(load_scenario(name), perception_mode="simulated", **changes)
    episode = build_episode(scenario)
    summary = episode.run()
    assert summary.reached, summary
    return episode


def kinds(episode: Episode) -> list[K]:
    """The decisions, without the repeated 'goal still holds' ones."""
    return [d.kind for d in episode.trace.decisions if d.kind is not K.MONITOR]


def test_shipped_scenarios_are_listed() -> None:
    assert {"paper-fig14", "paper-fig16", "paper-fig17", "demo"} <= set(shipped_scenarios())


def test_fig14_no_intervention() -> None:
    ep = run("paper-fig14")
    assert kinds(ep) == [K.PLAN, K.EXECUTE, K.EXECUTE, K.GOAL_REACHED]
    assert not [e for e in ep.world.events if e.actor.startswith("human")]
    # three plan steps, two motions: the two equal steps about j3 are merged into one rotation
    assert [m.command.steps for m in ep.trace.motions] == [1, 2]
    assert all(m.status is MotionStatus.SUCCEEDED for m in ep.trace.motions)
    for m in ep.trace.motions:
        hold, move, rotate = m.behaviours
        assert hold.arm is not None and move.arm is hold.arm.other and rotate.arm is move.arm


def test_fig16_human_during_action_then_restore() -> None:
    ep = run("paper-fig16")
    assert kinds(ep) == [K.PLAN, K.EXECUTE, K.GOAL_REACHED, K.RESTORE, K.EXECUTE, K.GOAL_REACHED]
    first = ep.trace.motions[0]
    human = [e for e in ep.world.events if e.actor == "human"]
    assert first.start < human[0].time < first.end  # the human acted while the robot moved
    # the human's action made the state compatible with the goal: a2 was never executed
    assert [d.step for d in ep.trace.decisions if d.kind is K.EXECUTE] == [0, 0]
    restore = next(d for d in ep.trace.decisions if d.kind is K.RESTORE)
    assert "goal was lost" in restore.reason and len(restore.plan) == 1


def test_fig17_partial_rotation_completed_by_human_then_resume() -> None:
    ep = run("paper-fig17")
    assert kinds(ep)[:2] == [K.PLAN, K.EXECUTE]
    assert ep.trace.motions[0].status is MotionStatus.PARTIAL
    waits = [d for d in ep.trace.decisions if d.kind is K.WAIT]
    assert waits and all("uncertain" in d.reason for d in waits)
    resume = next(d for d in ep.trace.decisions if d.kind is K.RESUME)
    assert resume.step == 3  # se4: the human finished j2 and made a3 too
    assert kinds(ep)[-3:] == [K.RESUME, K.EXECUTE, K.GOAL_REACHED]
    assert K.REPLAN not in kinds(ep)


def test_demo_replans_and_restores() -> None:
    ep = run("demo")
    k = kinds(ep)
    assert k[0] is K.PLAN and K.REPLAN in k and K.RESTORE in k and k[-1] is K.GOAL_REACHED
    assert ep.scenario.task.object.n == 5
    assert ep.scenario.task.object.links[0].length == pytest.approx(0.155)
    # every plan physically feasible, and nothing touched in the world's ground truth
    assert ep.scenario.task.geometry is not None and not ep.world.contacts
    assert len(ep.monitor.feasible_plans) >= 2 and all(ep.monitor.feasible_plans)


BASE = """
object: {links: 3, orientations: 4}
initial: [0, 90, 90]
goal: [0, 0, 0]
"""


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        (BASE + "gaol: 1\n", "unknown key 'gaol'; valid keys:"),
        (
            BASE.replace("links: 3", "links: three"),
            "object.links: 'three' is not of type 'integer'",
        ),
        ("object: {links: 3, orientations: 4}\ninitial: [0, 0, 0]\n", "'goal' is a required"),
        (BASE.replace("goal: [0, 0, 0]", "goal: [0, 0, 45]"), "goal: j3: angle 45 is not in"),
        (
            BASE + "human: {script: [{at: 1, during_step: 1, turn: {degrees: 90}}]}\n",
            "exactly one trigger",
        ),
        (
            BASE + "human: {script: [{at: 1, rotate: {joint: 9, degrees: 90}}]}\n",
            "rotate.joint: j9",
        ),
        (BASE + "robot: {faults: [{kind: explodes, motion: 1}]}\n", "robot.faults[0].kind"),
        (BASE + "perception: {mode: radar}\n", "perception.mode: 'radar' is not one of"),
        ("object: [\n", "not valid YAML"),
    ],
)
def test_scenario_errors_are_one_line_and_name_the_key(text: str, fragment: str) -> None:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(text, "s.yaml")
    message = str(err.value)
    assert fragment in message and "\n" not in message and message.startswith("s.yaml: ")


def test_unknown_scenario_names_the_shipped_ones() -> None:
    with pytest.raises(ScenarioError, match=r"shipped: .*paper-fig14"):
        load_scenario("no-such-scenario")
