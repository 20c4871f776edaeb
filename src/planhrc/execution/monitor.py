"""The monitor: Figure 5's planning-and-execution loop (Sections 4.1–4.2, docs/spec.md §5)."""

# Each ``step`` perceives, decides and acts once: execute a_j when the state is compatible with
# se_j or at least with pre(a_j); resume from a_i when it matches an expected state se_i; replan
# otherwise; wait for the human when no plan exists or the reading is uncertain; notice the goal;
# restore it when the human undoes it. Human actions are never recognised, only their effects.

from __future__ import annotations

import time as _time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from planhrc.execution.robot import MotionCommand, MotionStatus, Robot, command_for
from planhrc.execution.trace import Decision, DecisionKind, Observer
from planhrc.knowledge.base import KnowledgeBase, first_compatible
from planhrc.knowledge.state import State, compatible
from planhrc.model.chain import ChainState
from planhrc.model.configuration import Configuration, Goal
from planhrc.model.contacts import contact_tests
from planhrc.model.perception import Perceiver
from planhrc.model.physical import Geometry
from planhrc.model.pose import ObjectPose
from planhrc.model.rotation import (
    MotionModel,
    Rotation,
    merge_rotations,
)
from planhrc.model.task import Formulation, PlanningTask
from planhrc.planning.backend import BuiltinPlanner, PlannerBackend
from planhrc.planning.result import PlanResult, Status
from planhrc.planning.service import plan_and_validate

#: The reason of the decisions taken while the operator holds the robot.
PAUSED = "paused by the operator; no motion starts until resumed"


class Clock(Protocol):
    """The monitor's time: a simulator's clock, or a wall clock at the edge."""

    def now(self) -> float:
        """Seconds."""
        ...

    def wait(self, seconds: float) -> None:
        """Let time pass."""
        ...


class HelpChannel(Protocol):
    """How the monitor asks the human to intervene (a screen, a voice, the simulator)."""

    def request(self, reason: str, time: float) -> None:
        """Ask for help."""
        ...

    def withdraw(self, time: float) -> None:
        """Help is no longer needed."""
        ...


class PauseGate(Protocol):
    """The operator's hold on the robot, checked between motions (never during one)."""

    def paused(self) -> bool:
        """True while no new motion may start."""
        ...


@dataclass(frozen=True)
class MonitorSettings:
    """The planning problem's fixed parts and the loop's waiting times; ``geometry`` makes every
    plan, state and motion physical (docs/spec.md §8), None is the paper's abstract model."""

    planner: PlannerBackend
    formulation: Formulation = Formulation.RELATIVE
    motion: MotionModel | None = None
    timeout_s: float = 60.0
    validate: bool = True
    wait_s: float = 1.0
    idle_s: float = 1.0
    geometry: Geometry | None = None
    #: plans that fail without proving that none exists (a timeout, a planner error, a plan VAL
    #: rejects), in a row from one state, before the robot asks the human instead of retrying
    plan_attempts: int = 3


class Monitor:
    """Drives one goal to completion and keeps it there; deterministic under clock and seed."""

    def __init__(
        self,
        goal: Goal,
        knowledge: KnowledgeBase,
        perceiver: Perceiver,
        robot: Robot,
        clock: Clock,
        settings: MonitorSettings,
        observer: Observer,
        help_channel: HelpChannel | None = None,
        timer: Callable[[], float] = _time.perf_counter,
        gate: PauseGate | None = None,
    ):
        self.goal = goal
        self.kb = knowledge
        self.perceiver = perceiver
        self.robot = robot
        self.clock = clock
        self.settings = settings
        self.observer = observer
        self.help = help_channel
        self.timer = timer
        self.gate = gate
        self.motion = settings.motion or MotionModel.for_object(goal.object)
        self.at_goal = False
        self.plan: tuple[Rotation, ...] | None = None  # the knowledge base's plan, when followed
        self.next = 0
        self.perceived: State | None = None  # the state of the last certain perception
        self.seen: ObjectPose | None = None  # the pose measured by that perception
        self.stuck: State | None = None
        self.stuck_why = ""  # why the robot waits for the human from ``stuck``
        self.failures = 0  # failed plans in a row from ``failed_from``
        self.failed_from: State | None = None
        self.refused = 0  # motions the robot refused in a row (nothing moved) from refused_from
        self.refused_from: State | None = None
        self.planned_once = False
        g = settings.geometry
        # one state and one motion tested per decision: the cheaper of the two implementations
        self.feasibility = contact_tests(goal.object, g, 1) if g is not None else None
        self.base = g.base if g is not None else (0.0, 0.0)  # where j1 was last seen
        self.feasible_plans: list[bool | None] = []  # the physical verdict of every plan made
        knowledge.set_goal(goal, settings.formulation)

    def set_goal(self, goal: Goal) -> None:
        """A new goal enters the knowledge base; the next pass plans for it (Section 4.1)."""
        self.goal = goal
        self.kb.set_goal(goal, self.settings.formulation)
        self.request_replan()
        self.planned_once = False

    def request_replan(self) -> None:
        """Drop the current plan: the next pass plans afresh from the perceived state."""
        self.plan = None
        self.at_goal = False
        self.stuck = None

    def step(self) -> tuple[Decision, ...]:
        """Perceive, decide and act once (one pass round Figure 5)."""
        t0 = self.timer()
        now = self.clock.now()
        p = self.perceiver.perceive(now)
        self.observer.on_perception(p)
        if self.gate is not None and self.gate.paused():
            d = self._decide(DecisionKind.WAIT, PAUSED, p.configuration if p.certain else None, t0)
            self.clock.wait(self.settings.wait_s)
            return (d,)
        if p.configuration is None or not p.certain:
            reason = f"perception uncertain ({p.describe()}); re-perceiving, asking the human"
            return (self._wait(reason, None, t0),)
        config = p.configuration
        if p.base is not None:
            self.base = p.base
        self.seen = _measured_pose(config, p.measured, self.base)
        if self.feasibility is not None:
            contact = self.feasibility.state_contact(config.absolute_degrees(), self.base)
            if contact is not None:
                reason = (
                    f"the perceived configuration is in contact ({contact.describe()}); "
                    "no motion is safe from it: asking the human for help"
                )
                return (self._wait(reason, config, t0),)
        s = self.perceived = self.kb.perceive(config, now)
        if compatible(s, self.kb.goal_state()):
            kind = DecisionKind.MONITOR if self.at_goal else DecisionKind.GOAL_REACHED
            self.at_goal = True
            self.plan = None
            d = self._decide(kind, "the state is compatible with the goal; monitoring", config, t0)
            self.clock.wait(self.settings.idle_s)
            return (d,)
        if self.at_goal:
            self.at_goal = False
            return (
                self._plan(
                    config, DecisionKind.RESTORE, "the goal was lost after being reached", t0
                ),
            )
        if self.plan is None:
            if self.stuck is not None and s == self.stuck:
                return (
                    self._wait(
                        f"waiting for the human: from this state {self.stuck_why}", config, t0
                    ),
                )
            kind = DecisionKind.REPLAN if self.planned_once else DecisionKind.PLAN
            return (
                self._plan(
                    config,
                    kind,
                    "a new goal" if kind is DecisionKind.PLAN else "no current plan",
                    t0,
                ),
            )
        return self._follow(s, config, t0)

    def _follow(self, s: State, config: Configuration, t0: float) -> tuple[Decision, ...]:
        """Step 4 of Figure 5 (docs/spec.md §5.4): execute a_j, resume from a_i, or replan."""
        assert self.plan is not None
        j, n = self.next, len(self.plan)
        expected = self.kb.expected()
        if j < n and compatible(s, expected[j]):
            return self._execute(j, f"the state is compatible with se{j + 1}", config, s, t0)
        if j < n and compatible(s, self.kb.preconditions(j)):
            reason = (
                f"the state differs from se{j + 1} but meets pre(a{j + 1}), the normative check"
            )
            return self._execute(j, reason, config, s, t0)
        i = first_compatible(s, expected)
        if i is not None and i < n:
            self.next = i
            d = self._decide(
                DecisionKind.RESUME,
                f"the state is compatible with se{i + 1} (expected se{j + 1}); resuming from a{i + 1}",
                config,
                t0,
                step=i,
                expected=self.kb.expected_configurations()[i],
            )
            return (d, *self._execute(i, f"resumed at se{i + 1}", config, s, self.timer()))
        why = (
            "the plan is done but the goal is not met"
            if j >= n
            else (f"the state is compatible with no expected state (expected se{j + 1})")
        )
        return (self._plan(config, DecisionKind.REPLAN, why, t0),)

    def _execute(
        self, j: int, reason: str, config: Configuration, s: State, t0: float
    ) -> tuple[Decision, ...]:
        """Run a_j, merged with the equal steps that follow it, on the robot."""
        assert self.plan is not None
        rotation, m = merge_rotations(self.plan[j:])[0]
        normative = compatible(s, self.kb.preconditions(j))
        if not normative:  # never start a motion from a state failing its normative check
            return (self._plan(config, DecisionKind.REPLAN, f"pre(a{j + 1}) does not hold", t0),)
        if not _applicable(config, rotation, m):
            why = f"a{j + 1} would take j{rotation.joint} past its limit from this state"
            return (self._plan(config, DecisionKind.REPLAN, why, t0),)
        # from the perceived state, with the pose it was measured at
        command: MotionCommand = command_for(config, rotation, m, j, self.seen)
        if self.feasibility is not None:
            upstream = command.moving_link < command.held_link
            contact = self.feasibility.motion_contact(
                config.absolute_degrees(),
                self.base,
                rotation.joint,
                command.moving_degrees,
                upstream,
            )
            if contact is not None:  # like a failed normative check: never start it
                why = f"{command.describe()} is not feasible from this state ({contact.describe()})"
                return (self._plan(config, DecisionKind.REPLAN, why, t0),)
        merged = f" (a{j + 1}..a{j + m} merged)" if m > 1 else ""
        d = self._decide(
            DecisionKind.EXECUTE,
            f"{reason}; executing {command.describe()}{merged}",
            config,
            t0,
            step=j,
            expected=self.kb.expected_configurations()[j],
            normative=normative,
        )
        outcome = self.robot.execute(command)
        self.observer.on_motion(outcome)
        self.next = j + m if outcome.status is MotionStatus.SUCCEEDED else j
        if outcome.status is MotionStatus.FAILED and not outcome.behaviours:
            self._refused(outcome.reason)  # nothing moved: the robot found no way to do it
        else:
            self.refused = 0
        return (d,)

    def _refused(self, reason: str) -> None:
        """A motion the robot refused before moving (unreachable, no clear path): tried again
        after a wait, and after ``plan_attempts`` refusals in a row from the same perceived
        state the robot asks the human, saying why (docs/spec.md §5)."""
        if self.refused_from != self.perceived:
            self.refused, self.refused_from = 0, self.perceived
        self.refused += 1
        if self.refused >= self.settings.plan_attempts:
            self.plan = None
            self.stuck = self.perceived
            self.stuck_why = (
                f"the robot refused the motion {self.refused} times in a row (the last: {reason})"
            )
            self.refused = 0
        else:
            self.clock.wait(self.settings.wait_s)

    def _plan(self, config: Configuration, kind: DecisionKind, why: str, t0: float) -> Decision:
        """Plan from the perceived state to the same goal and store plan and expected states."""
        self.planned_once = True
        result, note, source = self._solve(config)
        if not result.has_plan or result.valid is False or result.feasible is False:
            return self._failed(result, why, config, t0)
        self.stuck, self.failures = None, 0
        self.kb.store_plan(config, result.plan, result.actions)
        self.plan = self.kb.plan()
        self.next = 0
        self.feasible_plans.append(result.feasible)
        val = {True: "VAL: valid", False: "VAL: invalid", None: "VAL: no verdict"}[result.valid]
        if result.feasible:
            val += "; physically feasible"
            if not result.status.solved:
                val += ", the best found within the time limit (not proven shortest)"
        reason = f"{why}; {len(result.plan)} steps by {result.planner} ({val}{note}; {source} PDDL)"
        final = self.kb.expected_configurations()[-1]
        return self._decide(kind, reason, config, t0, plan=self.plan, expected=final, source=source)

    def _failed(self, result: PlanResult, why: str, config: Configuration, t0: float) -> Decision:
        """A plan that failed: proof that none exists (or a task the planner cannot take) makes
        the robot ask the human at once; another failure is retried from the same state, and
        asks the human after ``plan_attempts`` in a row (docs/spec.md §5)."""
        if result.feasible is False and result.physical is not None:
            verdict = f"the plan is not feasible: {result.physical.describe()}"
        elif result.has_plan:
            verdict = "VAL rejected the plan"
        else:
            verdict = f"{result.status.value}: {result.reason or 'no plan'}"
        if self.failed_from != self.perceived:
            self.failures, self.failed_from = 0, self.perceived
        self.failures += 1
        self.plan = None
        final = result.status in (Status.UNSOLVABLE, Status.UNSUPPORTED) and not result.has_plan
        attempts = self.settings.plan_attempts
        if not final and self.failures < attempts:
            self.stuck = None  # the next pass plans again from what it perceives
            d = self._decide(
                DecisionKind.WAIT,
                f"{why}; planning failed ({verdict}), attempt {self.failures} of {attempts}; "
                "planning again",
                config,
                t0,
            )
            self.clock.wait(self.settings.wait_s)
            return d
        # the state planned from, as perceived: not written to the knowledge base again
        self.stuck = self.perceived
        if final:
            self.stuck_why = f"no plan exists ({verdict})"
        else:
            self.stuck_why = (
                f"the planner failed {self.failures} times in a row (the last: {verdict})"
            )
        return self._wait(f"{why}; {self.stuck_why}; asking the human to intervene", config, t0)

    def _solve(self, config: Configuration) -> tuple[PlanResult, str, str]:
        """Plan on the physical task (when there is a geometry): a planner whose plan is not
        feasible is followed by the built-in planner, which returns only feasible plans."""
        s = self.settings
        geometry = s.geometry.with_base(self.base) if s.geometry is not None else None
        task = PlanningTask(
            self.goal.object, config, self.goal, s.formulation, self.motion, "monitor", geometry
        )
        encoding = self.kb.encoding(task)  # the knowledge base says what to plan with
        result = plan_and_validate(encoding, s.planner, s.timeout_s, s.validate)
        if result.feasible is not False or isinstance(s.planner, BuiltinPlanner):
            return result, "", encoding.kind
        assert result.physical is not None
        first = f"; {result.planner}'s plan was not feasible ({result.physical.describe()})"
        again = plan_and_validate(encoding, BuiltinPlanner(), s.timeout_s, s.validate)
        return again, first, encoding.kind

    def _wait(self, reason: str, config: Configuration | None, t0: float) -> Decision:
        """Ask the human, then let time pass before perceiving again."""
        d = self._decide(DecisionKind.WAIT, reason, config, t0)
        if self.help is not None:
            self.help.request(reason, d.time)
        self.clock.wait(self.settings.wait_s)
        return d

    def _withdraw(self) -> None:
        if self.help is not None:
            self.help.withdraw(self.clock.now())

    def _decide(
        self,
        kind: DecisionKind,
        reason: str,
        config: Configuration | None,
        t0: float,
        step: int | None = None,
        expected: Configuration | None = None,
        plan: tuple[Rotation, ...] = (),
        normative: bool | None = None,
        source: str | None = None,
    ) -> Decision:
        d = Decision(
            self.clock.now(),
            kind,
            reason,
            config,
            step,
            expected,
            plan,
            self.timer() - t0,
            normative,
            source,
        )
        self.observer.on_decision(d)
        if kind is not DecisionKind.WAIT:
            self._withdraw()
        return d


def _measured_pose(
    config: Configuration, measured: tuple[float | None, ...], base: tuple[float, float]
) -> ObjectPose:
    """The pose a certain perception measured (its angles before quantization; a link it did
    not measure at the configuration's value)."""
    exact = config.absolute_degrees()
    if len(measured) != len(exact):
        return ObjectPose(config.object, base, exact)
    angles = tuple(e if m is None else m for m, e in zip(measured, exact, strict=True))
    return ObjectPose(config.object, base, angles)


def _applicable(config: Configuration, rotation: Rotation, steps: int) -> bool:
    """True when ``steps`` repetitions of the rotation keep every joint within its range."""
    room = ChainState(config).room(rotation)  # the joints it moves, not a state per step
    return room is None or room >= steps
