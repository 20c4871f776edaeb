"""A scenario's physics cell: the scene compiled once, the engine at the start pose, the world,
Baxter, and the head camera as the perceiver's frames."""

from __future__ import annotations

import mujoco
import numpy as np

from planhrc.model.configuration import Goal
from planhrc.model.geometry import Feasibility, Geometry
from planhrc.model.material import ObjectPhysics
from planhrc.model.pose import ObjectPose
from planhrc.sim.physics.arms import CONTROL_DT, Arms
from planhrc.sim.physics.cell import CELL, Cell
from planhrc.sim.physics.engine import Engine
from planhrc.sim.physics.robot import PhysicsRobot
from planhrc.sim.physics.scene import build_scene
from planhrc.sim.physics.world import PhysicsWorld
from planhrc.sim.robot import Durations, Fault

PHYSICS_LABEL = f"physics (MuJoCo {mujoco.__version__}, Baxter)"

DEFAULT_DURATIONS = Durations()

#: Simulated seconds the cell settles before an episode starts (the links come to rest).
SETTLE_S = 0.3


def make_engine(
    pose: ObjectPose,
    physics: ObjectPhysics,
    geometry: Geometry | None = None,
    cell: Cell = CELL,
) -> Engine:
    """The compiled cell with the object at ``pose``, the arms at home and the fingers open."""
    model = build_scene(pose, physics, cell, geometry).compile()
    engine = Engine(model, pose.object, physics, cell)
    engine.set_object_pose(pose)
    return engine


def make_world(
    engine: Engine,
    goal: Goal,
    tick_s: float,
    start: float = 0.0,
    feasibility: Feasibility | None = None,
    durations: Durations = DEFAULT_DURATIONS,
    faults: tuple[Fault, ...] = (),
) -> tuple[PhysicsWorld, PhysicsRobot]:
    """The world over a fresh engine (arms placed at home, settled) and the robot in it."""
    arms = Arms(engine, engine.cell)
    for arm, q in arms.home.items():
        engine.place_arm(arm, q)
        engine.set_gripper(arm, False)
    engine.step(int(np.ceil(SETTLE_S / engine.model.opt.timestep)))
    engine.save_start()
    world = PhysicsWorld(engine, arms, goal, max(tick_s, CONTROL_DT), start, feasibility)
    return world, PhysicsRobot(world, durations, faults)
