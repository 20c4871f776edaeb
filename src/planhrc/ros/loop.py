"""The monitor's loop as the executor node runs it, and the snapshots the knowledge base serves.

The knowledge-base node and the executor share one KnowledgeBase in one process (as ROSPlan's
dispatcher queries its KB); requests from ROS (a new goal, plan now) are applied between steps.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from planhrc.execution.monitor import Clock, HelpChannel, Monitor, MonitorSettings
from planhrc.execution.robot import MotionOutcome, Robot
from planhrc.execution.trace import Decision, DecisionKind, Observer, decision_json
from planhrc.knowledge.base import KnowledgeBase, MemoryKnowledgeBase
from planhrc.knowledge.state import state_of
from planhrc.model.configuration import Configuration, Goal
from planhrc.model.perception import Perceiver, Perception
from planhrc.ros.codec import Document, configuration_doc, goal_doc, rotation_doc, state_doc

_NEW_PLAN = (DecisionKind.PLAN, DecisionKind.REPLAN, DecisionKind.RESTORE)


@dataclass
class Snapshot:
    """What the knowledge base can answer without waiting for the monitor: the last published docs."""

    state: Document = field(default_factory=dict)
    plan: Document = field(default_factory=dict)
    expected: Document = field(default_factory=dict)


class Hold:
    """The operator's pause, read by the monitor between motions (its PauseGate)."""

    def __init__(self) -> None:
        self._held = threading.Event()

    def paused(self) -> bool:
        """True while no new motion may start."""
        return self._held.is_set()

    def hold(self, held: bool) -> bool:
        """Hold or release; False when that was already so."""
        if held == self._held.is_set():
            return False
        if held:
            self._held.set()
        else:
            self._held.clear()
        return True


class MonitorLoop:
    """One monitor on one goal at a time, fed by ROS; publishes every decision and snapshot."""

    def __init__(
        self,
        goal: Goal,
        perceiver: Perceiver,
        robot: Robot,
        clock: Clock,
        settings: MonitorSettings,
        help_channel: HelpChannel | None,
        publish_decision: Callable[[Document], None],
        publish_state: Callable[[Document], None],
        extra: Observer | None = None,
        knowledge: KnowledgeBase | None = None,
        on_new_plan: Callable[[int], None] | None = None,
    ):
        self.kb: KnowledgeBase = knowledge or MemoryKnowledgeBase(settings.formulation)
        self.perceiver, self.robot, self.clock = perceiver, robot, clock
        self.settings, self.help = settings, help_channel
        self.publish_decision, self.publish_state = publish_decision, publish_state
        self.extra = extra
        self.on_new_plan = on_new_plan
        self.snapshot = Snapshot()
        self.plan_id = 0
        self.decisions: list[Decision] = []
        self.last: Perception | None = None
        self._lock = threading.Lock()
        self._pending_goal: Goal | None = None
        self._replan = False
        self.hold = Hold()
        self.monitor = self._monitor(goal)

    def _monitor(self, goal: Goal) -> Monitor:
        m = Monitor(
            goal,
            self.kb,
            self.perceiver,
            self.robot,
            self.clock,
            self.settings,
            self,
            self.help,
            gate=self.hold,
        )
        self.monitor = m
        self._publish_snapshot()
        return m

    # Requests from ROS callbacks (any thread).
    def request_goal(self, goal: Goal) -> None:
        """Pursue a new goal from the next step on."""
        with self._lock:
            self._pending_goal = goal

    def request_plan(self) -> None:
        """Drop the current plan: the next step plans from the perceived state."""
        with self._lock:
            self._replan = True

    def step(self) -> tuple[Decision, ...]:
        """Apply pending requests, then one pass round Figure 5."""
        with self._lock:
            goal, self._pending_goal = self._pending_goal, None
            replan, self._replan = self._replan, False
        if goal is not None:
            self._monitor(goal)
        elif replan:
            self.monitor.request_replan()
        return self.monitor.step()

    def run(self, stop: threading.Event, done: Callable[[MonitorLoop], bool] | None = None) -> None:
        """Step until stopped (or until ``done`` says the episode is over)."""
        while not stop.is_set():
            self.step()
            if done is not None and done(self):
                stop.set()

    # Observer.
    def on_perception(self, perception: Perception) -> None:
        """Keep the reading for the state snapshot."""
        self.last = perception
        if self.extra is not None:
            self.extra.on_perception(perception)
        self._publish_snapshot()

    def on_decision(self, decision: Decision) -> None:
        """Publish the decision (with the plan id it belongs to)."""
        if decision.kind in _NEW_PLAN and decision.plan:
            self.plan_id += 1
            if self.on_new_plan is not None:
                self.on_new_plan(self.plan_id)
        self.decisions.append(decision)
        doc = decision_json(decision)
        doc["plan_id"] = self.plan_id
        self.publish_decision(doc)
        if self.extra is not None:
            self.extra.on_decision(decision)
        self._publish_snapshot()

    def on_motion(self, outcome: MotionOutcome) -> None:
        """Forward the motion to the extra observer (the driver already reported it)."""
        if self.extra is not None:
            self.extra.on_motion(outcome)
        self._publish_snapshot()

    def _publish_snapshot(self) -> None:
        m = getattr(self, "monitor", None)
        if m is None:
            return
        self.snapshot = Snapshot(self._state_doc(m), self._plan_doc(m), self._expected_doc(m))
        self.publish_state(self.snapshot.state)

    def _state_doc(self, m: Monitor) -> Document:
        p = self.last
        config: Configuration | None = None if p is None else p.configuration
        doc: dict[str, Any] = {
            "time": self.clock.now(),
            "goal": goal_doc(m.goal),
            "goal_facts": state_doc(self.kb.goal_state()),
            "at_goal": m.at_goal,
            "plan_id": self.plan_id,
            "plan_length": 0 if m.plan is None else len(m.plan),
            "next_step": m.next if m.plan is not None else None,
            "perception": None if p is None else p.describe(),
            "configuration": None if config is None else configuration_doc(config),
            "facts": []
            if config is None
            else state_doc(state_of(config, self.settings.formulation)),
        }
        return doc

    def _plan_doc(self, m: Monitor) -> Document:
        """The knowledge base's plan (kept after the goal is reached) and the monitor's next step."""
        steps = [rotation_doc(r) for r in self.kb.plan()]
        return {
            "plan_id": self.plan_id,
            "steps": steps,
            "next_step": m.next if m.plan is not None else None,
            "active": m.plan is not None,
        }

    def _expected_doc(self, m: Monitor) -> Document:
        """se_1..se_(N+1) and pre(a_1)..pre(a_N) of the knowledge base's plan."""
        n = len(self.kb.plan())
        return {
            "plan_id": self.plan_id,
            "expected": [state_doc(s) for s in self.kb.expected()] if n else [],
            "preconditions": [state_doc(self.kb.preconditions(j)) for j in range(n)],
        }
