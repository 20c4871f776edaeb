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
from typing import IO, TYPE_CHECKING

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node as RclNode
from rclpy.signals import SignalHandlerOptions

from planhrc.errors import InvalidValueError
from planhrc.execution.monitor import MonitorSettings
from planhrc.execution.trace import DecisionKind, Trace
from planhrc.knowledge.base import KnowledgeBase
from planhrc.model.geometry import Feasibility
from planhrc.model.pose import ObjectPose
from planhrc.perception.convention import Homography
from planhrc.planners.registry import get_planner
from planhrc.ros import graph
from planhrc.ros.camera import object_base, overhead_camera
from planhrc.ros.core import ExecutorNode, KnowledgeBaseNode, PerceptionNode
from planhrc.ros.loop import MonitorLoop
from planhrc.ros.proxies import WallClock
from planhrc.ros.sim import PacedWorld, QueuedHuman, RobotNode, WorldNode, run_world
from planhrc.sim.episode import WorldFactory
from planhrc.sim.human import RandomOperator, ScriptedHuman
from planhrc.sim.robot import Fault, SimulatedRobot
from planhrc.sim.scenario import Scenario
from planhrc.sim.world import World

if TYPE_CHECKING:
    from planhrc.ros.physics import CellPublisher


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
    joint_hz: float = 50.0
    knowledge: KnowledgeBase | None = field(default=None, compare=False)
    trace: IO[str] | None = field(default=None, compare=False)
    #: The physics cell's world and robot (``planhrc.app.episode.physics_world``), needed to
    #: host the world node when the scenario's world is ``physics``.
    world_for: WorldFactory | None = field(default=None, compare=False)

    @property
    def physics(self) -> bool:
        """True when the cell is Baxter in MuJoCo rather than the kinematic world."""
        return self.scenario.world == "physics"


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
    world: World | None = None
    executor: ExecutorNode | None = None
    robot: RobotNode | None = None
    cell: CellPublisher | None = None
    head_homography: Homography | None = None  # of the co-hosted physics world's head camera
    stopped_by: list[str] = field(default_factory=list)
    failure: str | None = None  # why the physics could not go on
    world_error: BaseException | None = None
    wall: tuple[float, float] = (0.0, 0.0)  # the world thread's start and end (monotonic)


def _world(opts: RunOptions, stop: threading.Event) -> tuple[PacedWorld, QueuedHuman]:
    sc = opts.scenario
    task = sc.task
    pose = ObjectPose.of(task.initial, object_base(task.object, sc.base))
    feasibility = Feasibility(task.object, task.geometry) if task.geometry is not None else None
    world = PacedWorld(pose, task.goal, sc.timing.tick_s, opts.speed, stop, feasibility)
    return world, _humans(opts, world)


def _humans(opts: RunOptions, world: World) -> QueuedHuman:
    """The human topic's hands, the scenario's script and its random operator, in the world."""
    sc = opts.scenario
    topic_human = QueuedHuman()
    world.humans.append(topic_human)
    if opts.scripted_human and sc.script:
        world.humans.append(ScriptedHuman(sc.script))
    if sc.operator is not None:
        world.humans.append(RandomOperator(sc.operator, random.Random(f"{sc.seed}-human")))
    return topic_human


def _done(opts: RunOptions, world: World | None) -> Callable[[MonitorLoop], bool]:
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
    if opts.physics:
        _host_physics(opts, context, stop, h)
        return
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
    h.world, h.robot = world, robot_node
    _world_thread(h, world, robot_node, stop)


def _host_physics(opts: RunOptions, context: Context, stop: threading.Event, h: Hosted) -> None:
    """Baxter in MuJoCo: the world node and the driver over the physics cell, its state
    published from the world's thread (``planhrc.ros.physics``)."""
    from planhrc.ros.physics import PLANNING_S, CellPublisher
    from planhrc.sim.pacing import WallClockPacer
    from planhrc.sim.physics.camera import PhysicsFrames, Renderer
    from planhrc.sim.physics.robot import PhysicsRobot
    from planhrc.sim.physics.world import PhysicsWorld

    sc = opts.scenario
    task = sc.task
    if opts.world_for is None:
        raise InvalidValueError("the physics world needs its cell (RunOptions.world_for)")
    pose = ObjectPose.of(task.initial, sc.start_base)
    feasibility = Feasibility(task.object, task.geometry) if task.geometry is not None else None
    world, robot, _ = opts.world_for(pose, 0.0, feasibility)
    assert isinstance(world, PhysicsWorld) and isinstance(robot, PhysicsRobot)
    # the pacer first: the humans then act at the tick's wall time; stop.wait, not sleep, so
    # that a shutdown lets the last motion's release and return home run at once
    world.humans.append(WallClockPacer(opts.speed, sleep=stop.wait))
    human = _humans(opts, world)
    frames = None
    if opts.images:
        # made here, its GL context on the first frame: in the world's thread, which renders
        world.renderer = Renderer(world.engine)
        frames = PhysicsFrames(world.renderer, world.engine.cell.head)
        h.head_homography = frames.homography
    world_node = WorldNode(context, opts.namespace, world, human, sc.noise, sc.seed, None)
    h.nodes.append(world_node.node)
    robot_node = None
    if graph.Node.ROBOT in opts.nodes:
        robot_node = RobotNode(context, opts.namespace, robot, opts.speed, PLANNING_S)
        h.nodes.append(robot_node.node)
    h.cell = CellPublisher(world_node, world, robot_node, opts.joint_hz, opts.camera_hz, frames)
    world.observers.append(h.cell)
    h.world, h.robot = world, robot_node
    _world_thread(h, world, robot_node, stop)


def _world_thread(
    h: Hosted, world: World, robot_node: RobotNode | None, stop: threading.Event
) -> None:
    """The world's thread: a physics failure or an error stops the run and says why."""

    def run() -> None:
        h.wall = (time.monotonic(), 0.0)
        try:
            failure = run_world(world, robot_node, stop)
            if failure is not None:
                h.failure = failure
                h.stopped_by.append(f"the physics failing: {failure}")
                stop.set()
        except BaseException as exc:  # reported by run_nodes, which then shuts down
            h.world_error = exc
            stop.set()
        finally:
            h.wall = (h.wall[0], time.monotonic())
            renderer = getattr(world, "renderer", None)
            if renderer is not None:  # its GL context is bound to this thread
                renderer.close()

    h.threads.append(threading.Thread(target=run, name="planhrc-world", daemon=True))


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
    h = Hosted()
    stopped_by = h.stopped_by

    def on_signal(signum: int, _frame: object) -> None:
        stopped_by.append(signal.Signals(signum).name)
        stop.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    context = Context()
    rclpy.init(
        context=context, domain_id=opts.domain_id, signal_handler_options=SignalHandlerOptions.NO
    )
    executor = SingleThreadedExecutor(context=context)
    try:
        if graph.Node.WORLD in opts.nodes:
            _host_sim(opts, context, stop, h)
        if graph.Node.PERCEPTION in opts.nodes:
            obj = opts.scenario.task.object
            hom = _homography(opts, h) if opts.images else None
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
    if h.world_error is not None:
        raise h.world_error
    if h.executor is not None and h.executor.error is not None:
        raise h.executor.error
    if h.cell is not None:
        log(_published(h))
    return _outcome(h.executor, stopped_by, h.failure)


def _homography(opts: RunOptions, h: Hosted) -> Homography:
    """The camera perception reads: the overhead camera, or in physics Baxter's head camera
    (the co-hosted world's, else computed from the cell rebuilt from the scenario)."""
    sc, obj = opts.scenario, opts.scenario.task.object
    if not opts.physics:
        return overhead_camera(obj, object_base(obj, sc.base)).homography
    if h.head_homography is not None:
        return h.head_homography
    from planhrc.ros.physics import head_homography

    return head_homography(sc)


def _published(h: Hosted) -> str:
    """What the world thread published, and at what rate (wall and simulated)."""
    assert h.cell is not None and h.world is not None
    wall = max(1e-9, h.wall[1] - h.wall[0])
    n = h.cell.published
    sim = h.world.now()
    renewals = 0 if h.robot is None else h.robot.renewals
    return (
        f"world thread: {sim:.1f} simulated s in {wall:.1f} wall s; published "
        f"{n['joint_states']} joint states ({n['joint_states'] / wall:.0f}/s wall, "
        f"{n['joint_states'] / max(sim, 1e-9):.0f}/s simulated), {n['markers']} marker "
        f"readings, {n['images']} images; {renewals} renewals of action enabled"
    )


def _shut_down(
    h: Hosted, executor: SingleThreadedExecutor, context: Context, stop: threading.Event
) -> None:
    """Stop the threads (a physics motion in progress cancelled: the arms let go and go home
    unpaced), then the executor, then the nodes and the context; never hang."""
    if h.robot is not None:
        h.robot.cancel_current("the driver is shutting down")
    stop.set()
    for node in h.nodes:
        executor.remove_node(node)
    executor.shutdown(timeout_sec=5.0)
    threads = h.threads + ([h.executor.thread] if h.executor and h.executor.thread else [])
    for t in threads:
        if t.ident is not None:
            t.join(timeout=10.0)
    if h.cell is not None:  # a world thread still going after 10 s publishes no more
        h.cell.closed = True
    _flush(h.nodes, 2.0)
    for node in h.nodes:
        node.destroy_node()
    rclpy.try_shutdown(context=context)


def _flush(nodes: list[RclNode], seconds: float) -> None:
    """Wait, ``seconds`` at most in all, until every reliable publisher's samples are
    acknowledged by the readers matched to it: a node destroyed at once takes the samples not yet
    delivered with it (under load, the driver's last feedback, the cancellation, was lost)."""
    from rclpy.duration import Duration

    deadline = time.monotonic() + seconds
    for node in nodes:
        for publisher in list(node.publishers):
            left = deadline - time.monotonic()
            if left <= 0:
                return
            try:
                publisher.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
            except Exception:  # a publisher already gone has nothing left to deliver
                continue


def _outcome(
    executor_node: ExecutorNode | None, stopped_by: list[str], failure: str | None = None
) -> Outcome:
    signalled = bool(stopped_by) and stopped_by[0].startswith("SIG")
    why = f"stopped by {stopped_by[0]}" if stopped_by else "the goal holds and nothing is pending"
    if executor_node is None or executor_node.loop is None:
        return Outcome(failure is None, why, 0, signalled)
    decisions = executor_node.loop.decisions
    held = (DecisionKind.GOAL_REACHED, DecisionKind.MONITOR)
    reached = failure is None and bool(decisions) and decisions[-1].kind in held
    return Outcome(reached, why, len(decisions), signalled)
