"""One simulated cooperation episode: a scenario's world, robot, human, perceiver, knowledge and
monitor. The knowledge base and the perceiver are given (``planhrc.app`` picks the ontology or the
camera); without them the episode uses the in-memory knowledge base and the simulated perceiver."""

from __future__ import annotations

import math
import random
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import IO, Any, Protocol

from planhrc.execution.monitor import Monitor, MonitorSettings
from planhrc.execution.robot import Robot
from planhrc.execution.trace import (
    Decision,
    DecisionKind,
    Trace,
    goal_json,
    object_json,
)
from planhrc.formats import VERSIONS
from planhrc.knowledge.base import KnowledgeBase, MemoryKnowledgeBase
from planhrc.model.configuration import Configuration
from planhrc.model.geometry import Feasibility
from planhrc.model.perception import Perceiver
from planhrc.model.pose import ObjectPose
from planhrc.model.rotation import Rotation
from planhrc.model.task import PlanningTask
from planhrc.planners.registry import get_planner
from planhrc.planning.exact import plan_exact
from planhrc.planning.feasible import plan_feasible
from planhrc.sim.human import RandomOperator, ScriptedHuman
from planhrc.sim.perceiver import SimulatedPerceiver
from planhrc.sim.robot import SimulatedRobot
from planhrc.sim.scenario import Scenario
from planhrc.sim.world import EventKind, Human, World, WorldEvent, world_json

PerceiverFactory = Callable[[World], tuple[Perceiver, str]]
"""Builds an episode's perceiver, with a label for the trace, once its world exists."""

WorldFactory = Callable[[ObjectPose, float, Feasibility | None], tuple[World, Robot, str]]
"""Builds an episode's world and robot (and a label) from the true pose and time to start at:
without one, the kinematic world and the simulated robot."""

KINEMATIC_LABEL = "kinematic (the paper's model: angles written on a timer)"

SIMULATED_LABEL = "simulated (true pose + noise through quantize)"


def simulated_perceiver(scenario: Scenario, world: World) -> tuple[Perceiver, str]:
    """The simulated perceiver: the true pose with the scenario's noise (docs/spec.md §6.4)."""
    rng = random.Random(f"{scenario.seed}-perception")
    return SimulatedPerceiver(world, scenario.noise, rng), SIMULATED_LABEL


@dataclass(frozen=True)
class StoryFrame:
    """A configuration the episode passed through, what produced it, and when it was seen."""

    config: Configuration
    step: Rotation | None
    caption: str
    time: float = 0.0


class Stills(Protocol):
    """Pictures of the cell by configuration (the physics world's renders)."""

    def image_for(self, config: Configuration, time: float) -> Any:
        """An RGB image (rows × columns × 3) of ``config`` taken by ``time``, or None."""
        ...


@dataclass(frozen=True)
class EpisodeSummary:
    """How an episode went."""

    name: str
    reached: bool
    end_reason: str
    sim_time_s: float
    wall_s: float
    decisions: dict[str, int]
    motions: int
    steps_executed: int
    optimum: int | None
    human_events: int
    decision_ms_mean: float
    decision_ms_max: float
    knowledge: str
    perceiver: str
    physical: bool = False
    contacts: int = 0
    conflicts: int = 0
    plans: int = 0
    feasible_plans: int = 0
    decision_ms_median: float = 0.0
    decision_ms_p95: float = 0.0
    world: str = KINEMATIC_LABEL
    physics: dict[str, Any] | None = None

    def as_dict(self) -> dict[str, Any]:
        """JSON-able."""
        return dict(self.__dict__)


@dataclass
class Episode:
    """The wired components of one episode; ``run`` drives it to its end."""

    scenario: Scenario
    world: World
    monitor: Monitor
    trace: Trace
    knowledge_label: str
    perceiver_label: str
    world_label: str = KINEMATIC_LABEL
    frames: list[StoryFrame] = field(default_factory=list)
    stills: Stills | None = None  # the storyboard's panels rendered, where the world can
    _causes: list[tuple[float, str, Rotation | None]] = field(default_factory=list)
    _started: float = field(default_factory=time.perf_counter)

    def run(
        self,
        on_step: Callable[[Decision], None] | None = None,
        stop: Callable[[], bool] | None = None,
    ) -> EpisodeSummary:
        """Step the monitor until the goal holds and the human is done, a limit, or ``stop()``."""
        t0 = self._started = time.perf_counter()
        timing = self.scenario.timing
        seen = [0, 0, 0]  # world events, motions, perceptions already looked at
        held_since: float | None = None
        end = "time limit"
        self._frame(self.scenario.task.initial, None, "t=0s initial", self.world.now())
        while True:
            if len(self.trace.decisions) >= timing.max_decisions:
                end = "decision limit"
                break
            if self.world.now() >= timing.time_limit_s:
                break
            if time.perf_counter() - t0 >= timing.wall_limit_s:
                end = "wall-clock limit"
                break
            if stop is not None and stop():
                end = "stopped"
                break
            if self.world.failure is not None:
                end = f"the simulation stopped: {self.world.failure}"
                break
            quiet = self.world.quiet()
            events_before = len(self.world.events)
            motions_before = len(self.trace.motions)
            decisions = self.monitor.step()
            quiet = quiet and len(self.world.events) == events_before
            for e in self.world.events[seen[0] :]:
                self.trace.add(world_json(e))
            if len(self.trace.motions) > motions_before:  # the true pose, for ``run --resume``
                pose = WorldEvent(
                    self.world.now(), "robot", "pose after the motion", self.world.pose
                )
                self.trace.add(world_json(pose))
            for d in decisions:
                if on_step is not None:
                    on_step(d)
            self._story(seen)
            last = decisions[-1]
            unanswered = self._unanswered(quiet)
            if unanswered is not None:
                end = unanswered
                break
            if last.kind in (DecisionKind.GOAL_REACHED, DecisionKind.MONITOR):
                held_since = last.time if held_since is None else held_since
                if quiet and self.world.now() - held_since >= timing.settle_s:
                    end = "goal reached and held"
                    break
            else:
                held_since = None
        return self._summary(end, time.perf_counter() - t0)

    def _unanswered(self, quiet: bool) -> str | None:
        """Why the episode ends when the robot asked for help ``help_wait_s`` ago and no human
        has anything left that could answer (else None): waiting longer changes nothing."""
        since, wait = self.world.help_since, self.scenario.timing.help_wait_s
        if since is None or not quiet or self.world.now() - since < wait:
            return None
        stuck = self.monitor.stuck is not None
        why = self.monitor.stuck_why if stuck else self.world.help_reason
        return f"no help came within {wait:g} s of asking: {why}"

    def summary(self, end: str) -> EpisodeSummary:
        """How the episode went so far (``end``: why it stopped, e.g. it was interrupted)."""
        return self._summary(end, time.perf_counter() - self._started)

    def _frame(
        self, config: Configuration, step: Rotation | None, caption: str, time: float = 0.0
    ) -> None:
        rel = config.relative_indices()
        if not self.frames or self.frames[-1].config.relative_indices() != rel:
            self.frames.append(StoryFrame(config, step, caption, time))

    def _story(self, seen: list[int]) -> None:
        """Storyboard frames: each newly seen configuration, captioned with what caused it."""
        for e in self.world.events[seen[0] :]:
            if e.actor.startswith("human") and e.kind is EventKind.CHANGE:
                self._causes.append((e.time, "human", None))
        for m in self.trace.motions[seen[1] :]:
            r = m.command.rotation
            arms = "/".join(b.arm.letter for b in m.behaviours[:2] if b.arm is not None)
            times = f" x{m.command.steps}" if m.command.steps > 1 else ""
            done = "" if m.status.value == "succeeded" else f" {m.status.value}"
            sign = "+" if r.direction.sign > 0 else "-"
            self._causes.append((m.end, f"robot j{r.joint}{sign}{times} {arms}{done}", r))
        for p in self.trace.perceptions[seen[2] :]:
            if p.configuration is None or not p.certain:
                continue
            causes = [c for c in self._causes if c[0] <= p.time + 1e-9]
            if causes:
                self._causes = [c for c in self._causes if c[0] > p.time + 1e-9]
            labels = list(dict.fromkeys(c[1] for c in causes))
            step = next((c[2] for c in reversed(causes) if c[2] is not None), None)
            caption = f"t={p.time:.0f}s " + (" + ".join(labels) or "seen")
            self._frame(p.configuration, step, caption, p.time)
        seen[:] = [len(self.world.events), len(self.trace.motions), len(self.trace.perceptions)]

    def _summary(self, end: str, wall: float) -> EpisodeSummary:
        decisions = self.trace.decisions
        kinds = Counter(d.kind.value for d in decisions)
        optimum = shortest_plan(self.scenario.task)
        verdicts = self.monitor.feasible_plans
        ms = [d.wall_s * 1000 for d in decisions]
        return EpisodeSummary(
            name=self.scenario.name,
            reached=end == "goal reached and held",
            end_reason=end,
            sim_time_s=round(self.world.now(), 3),
            wall_s=round(wall, 4),
            decisions={k.value: kinds.get(k.value, 0) for k in DecisionKind},
            motions=len(self.trace.motions),
            steps_executed=sum(m.steps_done for m in self.trace.motions),
            optimum=None if optimum is None else len(optimum),
            human_events=sum(
                1
                for e in self.world.events
                if e.actor.startswith("human") and e.kind is EventKind.CHANGE
            ),
            decision_ms_mean=round(sum(ms) / len(ms), 3) if ms else 0.0,
            decision_ms_max=round(max(ms), 3) if ms else 0.0,
            knowledge=self.knowledge_label,
            perceiver=self.perceiver_label,
            physical=self.scenario.task.geometry is not None,
            contacts=len(self.world.contacts),
            conflicts=sum(1 for e in self.world.events if e.kind is EventKind.CONFLICT),
            plans=len(verdicts),
            feasible_plans=sum(1 for v in verdicts if v),
            decision_ms_median=round(percentile(ms, 50), 3),
            decision_ms_p95=round(percentile(ms, 95), 3),
            world=self.world_label,
            physics=self.world.report(),
        )


def percentile(values: list[float], q: float) -> float:
    """The q-th percentile (nearest rank) of the values; 0 for none."""
    if not values:
        return 0.0
    ordered = sorted(values)
    rank = max(1, math.ceil(q / 100 * len(ordered)))
    return ordered[rank - 1]


def shortest_plan(task: PlanningTask) -> tuple[Rotation, ...] | None:
    """The optimum the episode is measured against: the shortest feasible plan of a physical
    task (docs/spec.md §8.6), the collision-ignoring optimum of the abstract model."""
    if task.geometry is None:
        return plan_exact(task).plan
    return plan_feasible(task, Feasibility(task.object, task.geometry), 10.0).plan


def build_episode(
    scenario: Scenario,
    knowledge: KnowledgeBase | None = None,
    perceiver: Perceiver | None = None,
    stream: IO[str] | None = None,
    extra_humans: tuple[Human, ...] = (),
    knowledge_label: str | None = None,
    start: tuple[ObjectPose, float] | None = None,
    perceiver_for: PerceiverFactory | None = None,
    world_for: WorldFactory | None = None,
) -> Episode:
    """Wire a scenario's components; knowledge base and perceiver are injectable.

    ``perceiver_for``: builds the perceiver (and its label) once the world exists, e.g. a camera
    looking at it; without it and without ``perceiver``, the simulated perceiver.
    ``start``: the true pose and simulated time to begin at (a resumed run), else the initial.
    ``world_for``: builds the world and robot (the physics cell), else the kinematic ones.
    """
    task = scenario.task
    obj = task.object
    geometry = task.geometry
    feasibility = Feasibility(obj, geometry) if geometry is not None else None
    pose, now = start or (ObjectPose.of(task.initial, scenario.start_base), 0.0)
    robot: Robot
    if world_for is not None:
        world, robot, w_label = world_for(pose, now, feasibility)
    else:
        world = World(pose, task.goal, scenario.timing.tick_s, start=now, feasibility=feasibility)
        robot = SimulatedRobot(
            world,
            scenario.durations,
            scenario.faults,
            scenario.fault_rates,
            random.Random(f"{scenario.seed}-robot"),
        )
        w_label = KINEMATIC_LABEL
    world.humans.append(ScriptedHuman(scenario.script))
    if scenario.operator is not None:
        world.humans.append(
            RandomOperator(scenario.operator, random.Random(f"{scenario.seed}-human"))
        )
    world.humans.extend(extra_humans)
    if knowledge is None:
        knowledge, kb_label = MemoryKnowledgeBase(task.formulation), "memory"
    else:
        kb_label = knowledge_label or type(knowledge).__name__
    if perceiver is None and perceiver_for is not None:
        perceiver, p_label = perceiver_for(world)
    elif perceiver is None:
        perceiver, p_label = simulated_perceiver(scenario, world)
    else:
        p_label = type(perceiver).__name__
    trace = Trace(stream)
    settings = MonitorSettings(
        get_planner(scenario.planner),
        task.formulation,
        task.moves,
        scenario.timeout_s,
        scenario.validate,
        scenario.timing.wait_s,
        scenario.timing.idle_s,
        geometry,
    )
    monitor = Monitor(task.goal, knowledge, perceiver, robot, world, settings, trace, world)
    trace.add(
        {
            "event": "episode",
            "schema_version": VERSIONS["trace"],  # of the lines after this header
            "name": scenario.name,
            "seed": scenario.seed,
            "initial": task.initial.describe(),
            "goal": task.goal.describe(),
            "object": object_json(obj, scenario.start_base),
            "goal_targets": goal_json(task.goal),
            "formulation": task.formulation.value,
            "planner": scenario.planner,
            "physical": geometry is not None,
            "knowledge": kb_label,
            "perceiver": p_label,
            "world": w_label,
            "script": [iv.describe() for iv in scenario.script],
        }
    )
    return Episode(scenario, world, monitor, trace, kb_label, p_label, w_label)
