"""Start a scenario's nodes in this process, spin them, and shut them down cleanly.

Import this module only after :func:`planhrc.ros.network.configure` has set the environment:
it loads rclpy, and Fast DDS reads its profile when the first participant is created.
"""

from __future__ import annotations

import random
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import IO

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node as RclNode
from rclpy.signals import SignalHandlerOptions

from planhrc.execution.monitor import MonitorSettings
from planhrc.execution.trace import DecisionKind, Trace
from planhrc.knowledge.base import KnowledgeBase
from planhrc.model.geometry import Feasibility
from planhrc.model.pose import ObjectPose
from planhrc.planners.registry import get_planner
from planhrc.ros import graph
from planhrc.ros.camera import object_base, overhead_camera
from planhrc.ros.core import ExecutorNode, KnowledgeBaseNode, PerceptionNode
from planhrc.ros.loop import MonitorLoop
from planhrc.ros.proxies import WallClock
from planhrc.ros.sim import PacedWorld, QueuedHuman, RobotNode, WorldNode, run_world
from planhrc.sim.human import RandomOperator, ScriptedHuman
from planhrc.sim.robot import Fault, SimulatedRobot
from planhrc.sim.scenario import Scenario


@dataclass(frozen=True)
class RunOptions:
    """Which nodes to host and how the simulated cell behaves."""

    scenario: Scenario
    nodes: frozenset[graph.Node] = frozenset(graph.Node)
    domain_id: int = 0
    namespace: str = graph.NAMESPACE
    speed: float = 1.0
    scripted_human: bool = True
    faults: tuple[Fault, ...] = ()
    until_goal: bool = True
    time_limit_s: float | None = None
    camera_hz: float = 10.0
    images: bool = False
    ack_timeout_s: float = 2.0
    fresh_s: float = 2.0
    knowledge: KnowledgeBase | None = field(default=None, compare=False)
    trace: IO[str] | None = field(default=None, compare=False)


@dataclass
class Outcome:
    """How a run ended: whether the goal held, why it stopped, how many decisions were taken."""

    reached: bool
    reason: str
    decisions: int
    signalled: bool = False


@dataclass
class Hosted:
    """What this process hosts: ROS nodes, the world's thread, the world and the executor."""

    nodes: list[RclNode] = field(default_factory=list)
    threads: list[threading.Thread] = field(default_factory=list)
    world: PacedWorld | None = None
    executor: ExecutorNode | None = None


def _world(opts: RunOptions, stop: threading.Event) -> tuple[PacedWorld, QueuedHuman]:
    sc = opts.scenario
    task = sc.task
    pose = ObjectPose.of(task.initial, object_base(task.object, sc.base))
    feasibility = Feasibility(task.object, task.geometry) if task.geometry is not None else None
    world = PacedWorld(pose, task.goal, sc.timing.tick_s, opts.speed, stop, feasibility)
    topic_human = QueuedHuman()
    world.humans.append(topic_human)
    if opts.scripted_human and sc.script:
        world.humans.append(ScriptedHuman(sc.script))
    if sc.operator is not None:
        world.humans.append(RandomOperator(sc.operator, random.Random(f"{sc.seed}-human")))
    return world, topic_human


def _done(opts: RunOptions, world: PacedWorld | None) -> Callable[[MonitorLoop], bool]:
    """Over once the goal has held for settle_s, no human has anything left to do, and the last
    two steps both saw the goal with no change to the world in between (the colleague's rule)."""
    settle = opts.scenario.timing.settle_s
    seen = [-1]

    def done(ep: MonitorLoop) -> bool:
        events = -1 if world is None else len(world.events)
        unchanged, seen[0] = events == seen[0], events
        last = ep.decisions[-2:]
        if len(last) < 2 or any(d.kind is not DecisionKind.MONITOR for d in last):
            return False
        reached = [d.time for d in ep.decisions if d.kind is DecisionKind.GOAL_REACHED]
        held = ep.clock.now() - reached[-1] if reached else 0.0
        return held >= settle and unchanged and (world is None or world.quiet())

    return done


def _host_sim(opts: RunOptions, context: Context, stop: threading.Event, h: Hosted) -> None:
    """The simulated world (camera, human, help) and, if asked, the dual-arm driver."""
    sc, obj = opts.scenario, opts.scenario.task.object
    world, human = _world(opts, stop)
    camera = overhead_camera(obj, object_base(obj, sc.base)) if opts.images else None
    h.nodes.append(
        WorldNode(
            context, opts.namespace, world, human, sc.noise, sc.seed, opts.camera_hz, camera
        ).node
    )
    robot_node = None
    if graph.Node.ROBOT in opts.nodes:
        rng = random.Random(f"{sc.seed}-robot")
        sim = SimulatedRobot(world, sc.durations, sc.faults + opts.faults, sc.fault_rates, rng)
        robot_node = RobotNode(context, opts.namespace, sim, opts.speed)
        h.nodes.append(robot_node.node)
    args = (world, robot_node, stop)
    h.threads.append(
        threading.Thread(target=run_world, args=args, name="planhrc-world", daemon=True)
    )
    h.world = world


def _host_core(
    opts: RunOptions, context: Context, stop: threading.Event, h: Hosted, log: Callable[[str], None]
) -> None:
    """The executor and the knowledge base sharing one MonitorLoop; the monitor starts at once."""
    sc, ns, obj = opts.scenario, opts.namespace, opts.scenario.task.object
    ex = ExecutorNode(
        context, ns, obj, stop, fresh_s=opts.fresh_s, ack_timeout_s=opts.ack_timeout_s
    )
    kb_node = KnowledgeBaseNode(context, ns, obj, sc.task.goal)
    h.nodes += [ex.node, kb_node.node]
    settings = MonitorSettings(
        get_planner(sc.planner),
        sc.task.formulation,
        sc.task.motion,
        sc.timeout_s,
        sc.validate,
        sc.timing.wait_s,
        sc.timing.idle_s,
        sc.task.geometry,
    )

    def decided(doc: dict[str, object]) -> None:
        ex.publish_decision(doc)
        log(f"t={float(str(doc['t'])):7.1f}  {doc['kind']:<12} {doc['reason']}")

    def new_plan(plan_id: int) -> None:
        ex.robot.plan_id = plan_id

    loop = MonitorLoop(
        sc.task.goal,
        ex.perceiver,
        ex.robot,
        WallClock(time.monotonic, opts.speed, stop),
        settings,
        ex.help,
        decided,
        kb_node.publish_state,
        extra=Trace(opts.trace) if opts.trace is not None else None,
        knowledge=opts.knowledge,
        on_new_plan=new_plan,
    )
    kb_node.loop = loop
    ex.start(loop, _done(opts, h.world) if opts.until_goal else None)
    h.executor = ex


def run_nodes(opts: RunOptions, log: Callable[[str], None]) -> Outcome:
    """Host the chosen nodes until the goal holds (if asked), a signal, or the time limit."""
    stop = threading.Event()
    stopped_by: list[str] = []

    def on_signal(signum: int, _frame: object) -> None:
        stopped_by.append(signal.Signals(signum).name)
        stop.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    context = Context()
    rclpy.init(
        context=context, domain_id=opts.domain_id, signal_handler_options=SignalHandlerOptions.NO
    )
    h = Hosted()
    executor = SingleThreadedExecutor(context=context)
    try:
        if graph.Node.WORLD in opts.nodes:
            _host_sim(opts, context, stop, h)
        if graph.Node.PERCEPTION in opts.nodes:
            obj = opts.scenario.task.object
            seen_by = (
                overhead_camera(obj, object_base(obj, opts.scenario.base)) if opts.images else None
            )
            hom = None if seen_by is None else seen_by.homography
            tolerance = opts.scenario.noise.tolerance_deg
            h.nodes.append(PerceptionNode(context, opts.namespace, obj, tolerance, hom).node)
        if graph.Node.EXECUTOR in opts.nodes:
            _host_core(opts, context, stop, h, log)
        for node in h.nodes:
            executor.add_node(node)
        for t in h.threads:
            t.start()
        names = ", ".join(n.get_name() for n in h.nodes)
        log(f"hosting {names} in /{opts.namespace} on ROS domain {opts.domain_id}")
        deadline = None if opts.time_limit_s is None else time.monotonic() + opts.time_limit_s
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.1)
            if deadline is not None and time.monotonic() > deadline:
                stopped_by.append("time limit")
                stop.set()
    finally:
        _shut_down(h, executor, context, stop)
    if h.executor is not None and h.executor.error is not None:
        raise h.executor.error
    return _outcome(h.executor, stopped_by)


def _shut_down(
    h: Hosted, executor: SingleThreadedExecutor, context: Context, stop: threading.Event
) -> None:
    """Stop the threads, then the executor, then the nodes and the context; never hang."""
    stop.set()
    for node in h.nodes:
        executor.remove_node(node)
    executor.shutdown(timeout_sec=5.0)
    threads = h.threads + ([h.executor.thread] if h.executor and h.executor.thread else [])
    for t in threads:
        if t.ident is not None:
            t.join(timeout=10.0)
    for node in h.nodes:
        node.destroy_node()
    rclpy.try_shutdown(context=context)


def _outcome(executor_node: ExecutorNode | None, stopped_by: list[str]) -> Outcome:
    signalled = bool(stopped_by) and stopped_by[0].startswith("SIG")
    why = f"stopped by {stopped_by[0]}" if stopped_by else "the goal holds and nothing is pending"
    if executor_node is None or executor_node.loop is None:
        return Outcome(True, why, 0, signalled)
    decisions = executor_node.loop.decisions
    held = (DecisionKind.GOAL_REACHED, DecisionKind.MONITOR)
    reached = bool(decisions) and decisions[-1].kind in held
    return Outcome(reached, why, len(decisions), signalled)
