"""The composition root of a simulated episode: which knowledge base and which perceiver.

The ontology (owlready2) and the camera (OpenCV) are optional extras, so they are imported where
they are chosen, by plain imports inside the functions that choose them: a machine without an
extra still runs episodes with the in-memory knowledge base and the simulated perceiver, and the
layering contract (``tests/test_layers.py``) sees every one of these imports.
"""

from __future__ import annotations

import dataclasses
import itertools
import random
from dataclasses import dataclass
from typing import IO

from planhrc.errors import UnsupportedError
from planhrc.execution.robot import Robot
from planhrc.knowledge.base import KnowledgeBase, MemoryKnowledgeBase
from planhrc.model.configuration import Configuration
from planhrc.model.geometry import Feasibility
from planhrc.model.perception import Perceiver
from planhrc.model.pose import ObjectPose
from planhrc.sim.episode import Episode, WorldFactory, shortest_plan, simulated_perceiver
from planhrc.sim.episode import build_episode as assemble
from planhrc.sim.scenario import Scenario
from planhrc.sim.world import Human, World

CAMERA_LABEL = "camera (rendered images + ArUco, OpenCV)"
HEAD_CAMERA_LABEL = "head camera (MuJoCo renders + ArUco, OpenCV)"


def ontology_knowledge_base(scenario: Scenario) -> KnowledgeBase:
    """The OWL knowledge base of ``planhrc.ontology`` (owlready2); ImportError when missing."""
    from planhrc.ontology.kb import OntologyKnowledgeBase

    task = scenario.task
    return OntologyKnowledgeBase(
        task.object,
        formulation=task.formulation,
        motion=task.moves,
        ignore_collisions=task.geometry is None,
    )


def default_knowledge_base(scenario: Scenario) -> tuple[KnowledgeBase, str]:
    """The ontology when ``planhrc.ontology`` imports and builds, else the in-memory one (why)."""
    try:
        return ontology_knowledge_base(scenario), "ontology (owlready2)"
    except ImportError as exc:
        return MemoryKnowledgeBase(scenario.task.formulation), f"memory (no ontology: {exc})"
    except Exception as exc:  # an optional integration's failure is reported, not hidden
        return MemoryKnowledgeBase(scenario.task.formulation), f"memory (ontology failed: {exc})"


def camera_perceiver(scenario: Scenario, world: World) -> Perceiver:
    """``planhrc.perception.camera.CameraPerceiver`` on rendered images of the world's true pose,
    with the scenario's ``occlusion`` drawn as a human hand over a link (docs/spec.md §6.4)."""
    from planhrc.perception.camera import CameraPerceiver  # needs OpenCV
    from planhrc.perception.render import Hand, Scene

    hands = HandPlacer(scenario.noise.occlusion, random.Random(f"{scenario.seed}-hand"))

    def scene() -> Scene:
        hand = hands.place(world.pose)
        return Scene(world.pose, None if hand is None else Hand(*hand))

    return CameraPerceiver.simulated(
        scenario.task.object, scene, seed=scenario.seed, tolerance_deg=scenario.noise.tolerance_deg
    )


@dataclass
class HandPlacer:
    """Where a hand covers the camera's view in a frame: with the chance that at least one of
    the n markers is hidden when each is hidden with probability ``occlusion`` (as in simulated
    perception), a hand over a random link; the fingers point away from the robot's side."""

    occlusion: float
    rng: random.Random

    def place(self, pose: ObjectPose) -> tuple[tuple[float, float], float] | None:
        """Palm centre and finger direction (degrees), or None for a frame without a hand."""
        n = pose.object.n
        if self.occlusion <= 0 or self.rng.random() >= 1 - (1 - self.occlusion) ** n:
            return None
        cx, cy = pose.link_centres()[self.rng.randrange(n)]
        return (cx, cy - 0.02), 90.0 + self.rng.uniform(-30, 30)


def make_perceiver(scenario: Scenario, world: World) -> tuple[Perceiver, str]:
    """The scenario's perceiver: ``simulated``, ``camera``, or ``auto`` (camera when it can)."""
    if scenario.perception_mode == "simulated":
        return simulated_perceiver(scenario, world)
    try:
        return camera_perceiver(scenario, world), CAMERA_LABEL
    except ImportError as exc:
        if scenario.perception_mode == "camera":
            raise UnsupportedError(
                f"perception mode 'camera' needs planhrc.perception.camera and OpenCV "
                f"(pip install planhrc[camera]): {exc}"
            ) from None
        simulated, _ = simulated_perceiver(scenario, world)
        return simulated, f"simulated (camera perception unavailable: {exc})"


def placed_in_cell(scenario: Scenario) -> Scenario:
    """The scenario with its object where the physics cell's arms reach it best, unless its
    file places it (``object.base``): the kinematic world's default centres the straight
    object on the table, which can leave a folded one's far end beyond Baxter's reach. The
    poses weighed: the start, the goal, and the state after each motion of the shortest plan
    between them (its equal steps merged, as the robot carries them out: the monitor looks
    then; the demo's 180 deg turn of j4 swung l5 out of the head camera's view while start and
    goal were in it)."""
    if scenario.base is not None:
        return scenario
    from planhrc.model.rotation import merge_rotations, replay
    from planhrc.sim.physics.cell import CELL

    start = ObjectPose.of(scenario.task.initial, scenario.start_base)
    goal = scenario.task.goal
    also: tuple[ObjectPose, ...] = ()
    plan = shortest_plan(scenario.task)
    if plan:
        states = replay(scenario.task.initial, plan)
        ends = itertools.accumulate(n for _, n in merge_rotations(plan))
        also = tuple(ObjectPose.of(states[i], scenario.start_base) for i in ends)
    elif goal.is_full:  # no plan: the goal itself (a plan's last state is the goal)
        final = Configuration(goal.object, goal.frame, goal.full_indices())
        also = (ObjectPose.of(final, scenario.start_base),)
    base = CELL.placement(start, also)
    task = scenario.task
    if task.geometry is not None:
        task = dataclasses.replace(task, geometry=dataclasses.replace(task.geometry, base=base))
    return dataclasses.replace(scenario, base=base, task=task)


def physics_world(scenario: Scenario) -> WorldFactory:
    """The MuJoCo cell of ``planhrc.sim.physics`` as the episode's world and robot (Baxter);
    one line naming what to install when the ``physics`` extra is missing."""
    from planhrc.sim.physics.assets import require_engine
    from planhrc.sim.physics.cell import CELL

    pose = ObjectPose.of(scenario.task.initial, scenario.start_base)
    CELL.check_pose(pose, scenario.physics, f"scenario {scenario.name}")
    require_engine()
    from planhrc.sim.physics.cellbuild import PHYSICS_LABEL, make_engine, make_world

    def build(
        pose: ObjectPose, now: float, feasibility: Feasibility | None
    ) -> tuple[World, Robot, str]:
        engine = make_engine(pose, scenario.physics, scenario.task.geometry)
        world, robot = make_world(
            engine,
            scenario.task.goal,
            scenario.timing.tick_s,
            now,
            feasibility,
            scenario.durations,
            scenario.faults,
        )
        return world, robot, PHYSICS_LABEL

    return build


def head_camera_perceiver(scenario: Scenario, world: World) -> tuple[Perceiver, str]:
    """The physics cell's head camera through the ArUco pipeline (docs/spec.md §6)."""
    from planhrc.perception.audit import PerceptionAudit
    from planhrc.perception.camera import CameraPerceiver  # needs OpenCV
    from planhrc.sim.physics.camera import PhysicsFrames, Renderer
    from planhrc.sim.physics.world import PhysicsWorld

    assert isinstance(world, PhysicsWorld)
    renderer = Renderer(world.engine)
    world.renderer = renderer
    frames = PhysicsFrames(renderer, world.engine.cell.head)
    audit = world.camera_audit = PerceptionAudit()
    perceiver = CameraPerceiver(
        scenario.task.object,
        frames,
        homography=frames.homography,
        tolerance_deg=scenario.noise.tolerance_deg,
        # every frame held against MuJoCo's truth at the frame's time (frames are rendered
        # at the call, before the world moves on): the summary's wrong confident readings
        on_frame=lambda reading: audit.score(reading.perception, world.pose),
    )
    return perceiver, HEAD_CAMERA_LABEL


def make_world_perceiver(scenario: Scenario, world: World) -> tuple[Perceiver, str]:
    """The perceiver for the scenario's world: in physics the head camera (or the simulated
    perceiver on MuJoCo's true pose, with ``perception: simulated``)."""
    if scenario.world != "physics":
        return make_perceiver(scenario, world)
    if scenario.perception_mode == "simulated":
        return simulated_perceiver(scenario, world)
    try:
        return head_camera_perceiver(scenario, world)
    except ImportError as exc:
        raise UnsupportedError(
            f"the physics world's head camera needs OpenCV (pip install 'planhrc[camera]'): {exc}"
        ) from None


def build_episode(
    scenario: Scenario,
    knowledge: KnowledgeBase | None = None,
    perceiver: Perceiver | None = None,
    stream: IO[str] | None = None,
    extra_humans: tuple[Human, ...] = (),
    knowledge_label: str | None = None,
    start: tuple[ObjectPose, float] | None = None,
) -> Episode:
    """A scenario's episode in its world (kinematic, or the physics cell) with its perception
    mode honoured (camera when it asks or can); the knowledge base is the in-memory one unless
    given (see ``default_knowledge_base``)."""
    world_for = None
    if scenario.world == "physics":
        scenario = placed_in_cell(scenario)
        world_for = physics_world(scenario)
    episode = assemble(
        scenario,
        knowledge,
        perceiver,
        stream,
        extra_humans,
        knowledge_label,
        start,
        perceiver_for=None
        if perceiver is not None
        else lambda w: make_world_perceiver(scenario, w),
        world_for=world_for,
    )
    if perceiver is None and episode.perceiver_label in (CAMERA_LABEL, HEAD_CAMERA_LABEL):
        _leave_out_rendering(episode)
    return episode


def _leave_out_rendering(episode: Episode) -> None:
    """The monitor's clock without the simulator's rendering of the camera images: a decision's
    time (trace, summary) is the loop's own, as it would be with a real camera's frames."""
    from planhrc.perception.camera import CameraPerceiver

    camera = episode.monitor.perceiver
    assert isinstance(camera, CameraPerceiver)
    frames = camera.frames
    rendered = getattr(frames, "render_s", None)
    if isinstance(rendered, float):
        clock = episode.monitor.timer
        episode.monitor.timer = lambda: clock() - float(getattr(frames, "render_s", 0.0))


def attach_stills(episode: Episode) -> None:
    """The storyboard's panels from the physics cell's overhead camera (a still each time the
    object rests in a new configuration); the drawn panels where no GL context can be had.
    Called in the thread that steps the world: the renderer's GL context is bound to it."""
    from planhrc.sim.physics.camera import Renderer
    from planhrc.sim.physics.stills import RestStills
    from planhrc.sim.physics.world import PhysicsWorld

    world = episode.world
    assert isinstance(world, PhysicsWorld)
    if world.renderer is None:
        world.renderer = Renderer(world.engine)
    try:
        stills = RestStills(world, world.renderer, world.engine.cell.overhead)
    except UnsupportedError:  # no GL backend: the storyboard is drawn instead
        return
    world.observers.append(stills)
    episode.stills = stills
