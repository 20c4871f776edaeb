"""Soak testing: many seeded random episodes with random goals, faults and interventions."""

from __future__ import annotations

import dataclasses
import random
import statistics
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from planhrc.errors import InvalidValueError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.geometry import Feasibility, Geometry
from planhrc.model.geometry_spec import centred_base
from planhrc.model.orientations import JointLimits, OrientationSet
from planhrc.model.rotation import MotionModel
from planhrc.model.task import Formulation, PlanningTask
from planhrc.planning.exact import plan_exact
from planhrc.planning.feasible import plan_feasible
from planhrc.sim.episode import Episode, EpisodeSummary, build_episode
from planhrc.sim.human import OperatorSettings
from planhrc.sim.perceiver import PerceptionNoise
from planhrc.sim.robot import FaultRates
from planhrc.sim.scenario import Scenario, Timing


def random_scenario(
    seed: int, index: int, validate: bool = True, physical: bool = True
) -> tuple[Scenario, bool]:
    """A random episode and whether its goal is reachable (by the robot, or with the human's help).

    ``physical`` (the default) draws start and goal free of contacts and plans with the geometry
    (docs/spec.md §8.5); an anchored object then never gets upstream rotations."""
    rng = random.Random(f"soak-{seed}-{index}")
    m = rng.choice([3, 4, 6, 8, 12])
    n = rng.randint(2, 6)
    anchored = rng.random() < 0.15
    limits: list[JointLimits | None] | None = None
    if m % 4 == 0 and rng.random() < 0.1:
        limits = [None] + [JointLimits.parse("-90:90")] * (n - 1)
    obj = ArticulatedObject.chain(n, OrientationSet.uniform(m), anchored=anchored, limits=limits)
    formulation = (
        Formulation.ABSOLUTE if limits is None and rng.random() < 0.2 else Formulation.RELATIVE
    )
    upstream = rng.random() < 0.15 and not (physical and anchored)
    geometry = Geometry(base=centred_base(obj))
    feas = Feasibility(obj, geometry) if physical else None
    init = _draw(obj, rng, feas)
    goal_rel = list(_draw(obj, rng, feas).indices)
    helps = rng.random() < 0.95
    roll = rng.random()
    if not anchored and roll < 0.7:
        goal_rel[0] = init.indices[0]
    goal = Goal.of(Configuration(obj, Frame.RELATIVE, tuple(goal_rel))).to(formulation.frame)
    if rng.random() < 0.2:
        targets = list(goal.targets)
        for k in rng.sample(range(n), rng.randint(1, max(1, n - 1))):
            targets[k] = None
        if any(t is not None for t in targets):
            goal = Goal(obj, goal.frame, tuple(targets))
    task = PlanningTask(
        obj,
        init,
        goal,
        formulation,
        MotionModel.for_object(obj, upstream),
        f"soak-{index}",
        geometry if physical else None,
    )
    if feas is None:
        reachable = helps or plan_exact(task).solved
    else:
        reachable = helps or plan_feasible(task, feas, 10.0).plan is not None
    scenario = Scenario(
        name=f"soak-{seed}-{index}",
        description="random soak episode",
        task=task,
        validate=validate,
        fault_rates=FaultRates(rng.uniform(0, 0.15), rng.uniform(0, 0.15), rng.uniform(0, 0.1))
        if helps
        else FaultRates(),
        perception_mode="simulated",
        noise=PerceptionNoise(rng.uniform(0, 2.0), rng.uniform(0, 0.05)),
        operator=OperatorSettings(
            rng.uniform(0.005, 0.05), rng.randint(0, 3) if helps else 0, 90.0, helps, 2.0
        ),
        timing=Timing(time_limit_s=900.0, max_decisions=3000),
        seed=rng.randrange(2**31),
    )
    return scenario, reachable


def _draw(obj: ArticulatedObject, rng: random.Random, feas: Feasibility | None) -> Configuration:
    """A random relative configuration, redrawn until it is free of contacts (when physical)."""
    while True:
        c = Configuration(obj, Frame.RELATIVE, tuple(rng.choice(r.positions) for r in obj.ranges))
        if feas is None or feas.state_contact(c.absolute_degrees(), feas.geometry.base) is None:
            return c


@dataclass
class SoakReport:
    """What many episodes did."""

    episodes: int = 0
    reachable: int = 0
    reached_reachable: int = 0
    unreachable_reached: int = 0
    crashed: int = 0
    refused: int = 0  # episodes the world refused at load (the physics cell: out of reach)
    contacts: int = 0  # states or motions in contact, from the worlds' ground truth
    conflicts: int = 0  # human turns of held links the worlds refused
    crashes: list[str] = field(default_factory=list)
    refusals: list[str] = field(default_factory=list)
    missed: list[str] = field(default_factory=list)
    summaries: list[EpisodeSummary] = field(default_factory=list)
    wall_s: float = 0.0

    def physics(self) -> dict[str, float | int] | None:
        """The physics worlds' census over the episodes (None when none ran in physics)."""
        runs = [x.physics for x in self.summaries if x.physics is not None]
        if not runs:
            return None
        return {
            "link_link_contacts": sum(int(r["contacts"]["link-link"]) for r in runs),
            "arm_arm_contacts": sum(int(r["contacts"]["arm-arm"]) for r in runs),
            "arm_object_contacts": sum(int(r["contacts"]["arm-object"]) for r in runs),
            "max_lift_mm": max(float(r["contacts"]["max_lift_mm"]) for r in runs),
            "max_joint_error_deg": max(float(r["max_joint_error_deg"]) for r in runs),
            "simulation_failures": sum(1 for r in runs if r["failure"]),
            **_camera_totals([r["camera"] for r in runs if r.get("camera")]),
        }

    def totals(self) -> dict[str, float]:
        """Aggregates for the report."""
        s = self.summaries
        if not s:
            return {}
        with_opt = [x for x in s if x.optimum]
        ratio = [x.steps_executed / x.optimum for x in with_opt if x.reached and x.optimum]
        ms = [x.decision_ms_mean for x in s]
        return {
            "motions_per_episode": statistics.fmean(x.motions for x in s),
            "steps_per_episode": statistics.fmean(x.steps_executed for x in s),
            "optimum_per_episode": statistics.fmean(x.optimum or 0 for x in s),
            "steps_over_optimum": statistics.fmean(ratio) if ratio else 0.0,
            "replans_per_episode": statistics.fmean(x.decisions["replan"] for x in s),
            "resumes_per_episode": statistics.fmean(x.decisions["resume"] for x in s),
            "waits_per_episode": statistics.fmean(x.decisions["wait"] for x in s),
            "restores_per_episode": statistics.fmean(x.decisions["restore"] for x in s),
            "human_events_per_episode": statistics.fmean(x.human_events for x in s),
            "decision_ms_mean": statistics.fmean(ms),
            "decision_ms_p95_worst": max(x.decision_ms_p95 for x in s),
            "decision_ms_max": max(x.decision_ms_max for x in s),
            "sim_s_per_episode": statistics.fmean(x.sim_time_s for x in s),
        }


def _camera_totals(audits: list[dict[str, Any]]) -> dict[str, float | int]:
    """The head camera's frames over the episodes (empty when no episode read it)."""
    if not audits:
        return {}
    measured = sum(int(a["links_measured"]) for a in audits)
    within = sum(int(a["links_within_1deg"]) for a in audits)
    return {
        "camera_frames": sum(int(a["frames"]) for a in audits),
        "camera_certain_frames": sum(int(a["certain"]) for a in audits),
        "camera_wrong_certain": sum(int(a["wrong_certain"]) for a in audits),
        "camera_links_measured": measured,
        "camera_within_1deg_rate": round(within / measured, 4) if measured else 0.0,
        "camera_max_error_deg": max(float(a["max_error_deg"]) for a in audits),
    }


@dataclass(frozen=True)
class Skipped:
    """An episode that gave no summary: refused at load (``refused``) or raised (``crashed``)."""

    kind: str
    reason: str

    def as_dict(self) -> dict[str, str]:
        """JSON-able, for the soak's per-episode lines."""
        return {self.kind: self.reason}


def run_soak(
    episodes: int,
    seed: int,
    validate: bool = True,
    progress: Callable[[int, EpisodeSummary | Skipped], None] | None = None,
    physical: bool = True,
    world: str = "kinematic",
    build: Callable[[Scenario], Episode] | None = None,
    perception: str | None = None,
) -> SoakReport:
    """Run the episodes; an episode that raises is counted and reported, never fatal.
    ``world``: the world every episode runs in; ``build`` makes the episode (the composition
    root's, for the physics world), else the kinematic world's ``build_episode``;
    ``perception``: the perception mode of every episode (``simulated`` unless given)."""
    report = SoakReport()
    t0 = time.perf_counter()
    for i in range(episodes):
        report.episodes += 1
        outcome: EpisodeSummary | Skipped
        try:
            scenario, reachable = random_scenario(seed, i, validate, physical)
            if world != scenario.world:
                scenario = dataclasses.replace(scenario, world=world)
            if perception is not None and perception != scenario.perception_mode:
                scenario = dataclasses.replace(scenario, perception_mode=perception)
            try:
                episode = (build or build_episode)(scenario)
            except InvalidValueError as exc:
                # the physics cell refuses the scenario at load, as `run` would (an object no
                # placement keeps in both arms' reach): not a crash, not a miss; the kinematic
                # world refusing a drawn scenario is a bug of the draw, a crash
                if world != "physics":
                    raise
                report.refused += 1
                report.refusals.append(f"episode {i}: {exc}")
                if progress is not None:
                    progress(i, Skipped("refused", str(exc)))
                continue
            try:
                summary = episode.run()
            finally:
                episode.world.close()
        except Exception as exc:  # a soak counts and reports every failure, never dies
            report.crashed += 1
            tb = traceback.format_exception_only(type(exc), exc)[-1].strip()
            report.crashes.append(f"episode {i}: {tb}")
            outcome = Skipped("crashed", tb)
        else:
            outcome = summary
            report.summaries.append(summary)
            report.contacts += summary.contacts
            report.conflicts += summary.conflicts
            if reachable:
                report.reachable += 1
                if summary.reached:
                    report.reached_reachable += 1
                else:
                    report.missed.append(f"episode {i}: {summary.end_reason}")
            elif summary.reached:
                report.unreachable_reached += 1
        if progress is not None:
            progress(i, outcome)
    report.wall_s = time.perf_counter() - t0
    return report
