"""Real ROS 2 nodes in subprocesses, each test on its own domain, loopback only (needs the ros extra).

The test process joins the graph as a probe: it listens to decisions and action feedback,
publishes the human's interventions, and calls the knowledge base's services.
"""

from __future__ import annotations

import importlib.util
import os
import random
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

import pytest

if importlib.util.find_spec("rclpy") is None:
    pytest.skip("the ros extra is not installed (pip install -e '.[ros]')", allow_module_level=True)

from planhrc.ros.network import NetworkSettings, configure, off_loopback, process_sockets

configure(os.environ, NetworkSettings())  # before rclpy loads in this process

import rclpy  # noqa: E402
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from planhrc.perception import camera_missing  # noqa: E402
from planhrc.ros.codec import dumps, loads  # noqa: E402
from planhrc.ros.core import EVENTS  # noqa: E402
from tests.cells import ONE_TURN  # noqa: E402
from tests.hidden import hiding  # noqa: E402

pytestmark = pytest.mark.integration
T = TypeVar("T")
SPEED = "10"


class Probe:
    """The test's own participant: records decisions and feedback, publishes, calls services."""

    def __init__(self, domain_id: int):
        self.context = Context()
        rclpy.init(
            context=self.context,
            domain_id=domain_id,
            signal_handler_options=SignalHandlerOptions.NO,
        )
        self.node = Node("probe", context=self.context, namespace="planhrc")
        self.lock = threading.Lock()
        self.decisions: list[dict[str, Any]] = []
        self.feedback: list[dict[str, Any]] = []
        self.dispatches: list[dict[str, Any]] = []
        self.subs = {
            topic: self.node.create_subscription(String, topic, self._keeper(store, topic), EVENTS)
            for topic, store in (
                ("decisions", self.decisions),
                ("action_feedback", self.feedback),
                ("action_dispatch", self.dispatches),
            )
        }
        self.human = self.node.create_publisher(String, "human", EVENTS)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.closed = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _keeper(self, store: list[dict[str, Any]], topic: str) -> Callable[[Any], None]:
        def keep(msg: Any) -> None:
            with self.lock:
                store.append(loads(msg.data, topic))

        return keep

    def _spin(self) -> None:
        while not self.closed.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def wait_for(self, find: Callable[[], T | None], timeout: float, what: str) -> T:
        """Poll until ``find`` returns something, or fail naming what never came."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self.lock:
                found = find()
            if found is not None:
                return found
            time.sleep(0.05)
        with self.lock:
            kinds = [d["kind"] for d in self.decisions]
            statuses = [(f["action_id"], f["status"]) for f in self.feedback]
        raise AssertionError(
            f"no {what} within {timeout} s; decisions {kinds}; feedback {statuses}"
        )

    def decision(self, kind: str, after: int = 0) -> Callable[[], int | None]:
        """Finder: the index of the first decision of a kind at or after ``after``."""
        return lambda: next(
            (i for i, d in enumerate(self.decisions) if i >= after and d["kind"] == kind), None
        )

    def status(
        self, action_id: int, status: str, source: str | None = None
    ) -> Callable[[], dict[str, Any] | None]:
        """Finder: feedback with a status for an action (from the executor if ``source``)."""
        return lambda: next(
            (
                f
                for f in self.feedback
                if f["action_id"] == action_id
                and f["status"] == status
                and f["information"].get("source") == source
            ),
            None,
        )

    def matched(self, topic: str, publishers: int, timeout: float = 30.0) -> None:
        """Wait until this many publishers of a topic are matched with the probe."""
        sub, human = self.subs.get(topic), self.human
        count = (
            (lambda: sub.get_publisher_count()) if sub else (lambda: human.get_subscription_count())
        )
        self.wait_for(
            lambda: True if count() >= publishers else None, timeout, f"{publishers} on {topic}"
        )

    def intervene(self, **doc: Any) -> None:
        """The human acts on the simulated object."""
        self.human.publish(String(data=dumps(doc)))

    def call(self, srv: Any, name: str, request: Any, timeout: float = 10.0) -> Any:
        """Call a service and wait for its response."""
        client = self.node.create_client(srv, name)
        assert client.wait_for_service(timeout_sec=timeout), f"service {name} not offered"
        future = client.call_async(request)
        deadline = time.monotonic() + timeout
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.02)
        assert future.done(), f"no answer from {name}"
        return future.result()

    def close(self) -> None:
        """Leave the graph."""
        self.closed.set()
        self.thread.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


class Nodes:
    """``planhrc ros run`` subprocesses, each logging to a file."""

    def __init__(self, domain_id: int, logs: Path):
        self.domain_id, self.logs = domain_id, logs
        self.procs: dict[str, subprocess.Popen[str]] = {}

    def start(self, label: str, *args: str) -> subprocess.Popen[str]:
        """Start one process hosting some nodes of the Figure 16 scenario."""
        cmd = [sys.executable, "-m", "planhrc.cli.main", "ros", "run", "paper-fig16"]
        cmd += ["--domain-id", str(self.domain_id), "--speed", SPEED, "--camera-hz", "20", *args]
        log = (self.logs / f"{label}.log").open("w")
        proc = subprocess.Popen(
            cmd, stdout=log, stderr=subprocess.STDOUT, text=True, start_new_session=True
        )
        self.procs[label] = proc
        return proc

    def log(self, label: str) -> str:
        """What a process printed."""
        return (self.logs / f"{label}.log").read_text()

    def stop(self, label: str, sig: signal.Signals = signal.SIGINT, timeout: float = 15.0) -> int:
        """Signal a process and wait for it to end."""
        proc = self.procs[label]
        proc.send_signal(sig)
        try:
            return proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            raise AssertionError(
                f"{label} did not shut down within {timeout} s:\n{self.log(label)}"
            ) from None

    def kill_all(self) -> None:
        """Leave nothing running."""
        for proc in self.procs.values():
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=10)


@pytest.fixture
def domain_id() -> int:
    """A domain of its own for each test."""
    return random.Random().randrange(101, 232)


@pytest.fixture
def probe(domain_id: int) -> Iterator[Probe]:
    p = Probe(domain_id)
    yield p
    p.close()


@pytest.fixture
def nodes(domain_id: int, tmp_path: Path) -> Iterator[Nodes]:
    n = Nodes(domain_id, tmp_path)
    yield n
    n.kill_all()


def _assert_loopback_only(pids: dict[str, int]) -> list[str]:
    """Every UDP/TCP socket of each process is bound to 127.0.0.1; returns what was seen."""
    seen = []
    for label, pid in pids.items():
        sockets = process_sockets(pid)
        assert any(s.protocol == "udp" for s in sockets), f"{label}: no DDS sockets found at all"
        bad = off_loopback(sockets)
        assert not bad, f"{label} holds sockets off loopback: {[s.describe() for s in bad]}"
        seen += [f"{label}: {s.describe()}" for s in sockets]
    return seen


def test_figure16_over_ros_with_human_on_topic_and_failing_driver(
    probe: Probe, nodes: Nodes
) -> None:
    nodes.start(
        "sim", "--nodes", "sim", "--forever", "--human", "topic", "--fault", "grasp_fails@1"
    )
    probe.matched("action_feedback", 1)  # the driver
    probe.matched("human", 1)  # the world
    nodes.start("core", "--nodes", "core", "--forever")
    probe.wait_for(probe.status(1, "action enabled"), 40, "acknowledgement of action 1")
    probe.intervene(act="rotate", joint=3, degrees=-90)  # while the robot grasps (Figure 16)
    failed = probe.wait_for(probe.status(1, "action failed"), 20, "the driver's failure report")
    assert failed["code"] == 10 and "grasp" in failed["information"]["reason"]
    reached = probe.wait_for(probe.decision("goal_reached"), 20, "the goal")
    with probe.lock:
        joints = {
            f["information"]["motion"]["joint"]
            for f in probe.feedback
            if "motion" in f["information"]
        }
    assert joints == {2}, "the human turned l3; the robot must only have turned j2"
    pids = {"core": nodes.procs["core"].pid, "sim": nodes.procs["sim"].pid, "probe": os.getpid()}
    _assert_loopback_only(pids)

    state = loads(
        probe.call(Trigger, "knowledge_base/get_state", Trigger.Request()).message, "state"
    )
    assert state["at_goal"] and state["configuration"]["degrees"] == [0.0, 0.0, 0.0]
    plan = loads(probe.call(Trigger, "knowledge_base/get_plan", Trigger.Request()).message, "plan")
    assert plan["plan_id"] >= 1

    probe.intervene(act="rotate", joint=2, degrees=90)  # the human perturbs the reached goal
    restore = probe.wait_for(probe.decision("restore", reached + 1), 20, "a restore decision")
    probe.wait_for(probe.decision("goal_reached", restore + 1), 20, "the goal restored")
    expected = loads(
        probe.call(Trigger, "knowledge_base/get_expected", Trigger.Request()).message, "e"
    )
    assert len(expected["expected"]) == len(expected["preconditions"]) + 1 >= 2

    def set_goal(text: str) -> Any:
        value = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=text)
        req = SetParameters.Request(parameters=[Parameter(name="goal", value=value)])
        return probe.call(SetParameters, "knowledge_base/set_parameters", req).results[0]

    bad = set_goal("relative(0,45,0)")
    assert not bad.successful and "45" in bad.reason
    with probe.lock:
        mark = len(probe.decisions)
    assert set_goal("relative(0,90,*)").successful
    planned = probe.wait_for(probe.decision("plan", mark), 20, "a plan for the new goal")
    probe.wait_for(probe.decision("goal_reached", planned + 1), 20, "the new goal")
    asked = probe.call(Trigger, "knowledge_base/plan", Trigger.Request())
    assert asked.success and "replanning" in asked.message

    assert nodes.stop("sim") == 0
    assert nodes.stop("core") == 0
    for label in ("core", "sim"):
        assert "Traceback" not in nodes.log(label), nodes.log(label)


def test_killed_driver_is_detected_and_a_new_one_is_used(probe: Probe, nodes: Nodes) -> None:
    sim = nodes.start("sim", "--nodes", "sim", "--forever", "--human", "topic")
    probe.matched("action_feedback", 1)
    nodes.start("core", "--nodes", "core", "--forever", "--ack-timeout", "1")
    probe.wait_for(probe.status(1, "action enabled"), 40, "acknowledgement of action 1")
    os.killpg(sim.pid, signal.SIGKILL)
    sim.wait(timeout=10)
    killed = time.monotonic()
    failure = probe.wait_for(
        probe.status(1, "action failed", "executor"), 15, "the executor's timeout"
    )
    assert failure["information"]["timeout"] and "within" in failure["information"]["reason"]
    assert time.monotonic() - killed < 10
    with probe.lock:
        mark = len(probe.decisions)
    probe.wait_for(probe.decision("wait", mark), 10, "waiting while nothing is perceived")
    assert nodes.procs["core"].poll() is None, "the executor must outlive its driver"

    nodes.start("sim2", "--nodes", "sim", "--forever", "--human", "topic")
    probe.matched("human", 1)
    probe.wait_for(probe.decision("goal_reached", mark), 40, "the goal with a fresh driver")
    assert nodes.stop("sim2", signal.SIGTERM) == 0
    assert nodes.stop("core", signal.SIGTERM) == 0
    assert "Traceback" not in nodes.log("core"), nodes.log("core")


@pytest.mark.parametrize(
    ("scenario", "kinds"),
    [
        ("paper-fig16", ["plan", "execute", "goal_reached", "restore", "goal_reached"]),
        ("paper-fig17", ["plan", "execute", "wait", "resume", "execute", "goal_reached"]),
    ],
)
def test_ros_run_hosts_everything_in_one_process(
    tmp_path: Path, scenario: str, kinds: list[str]
) -> None:
    """Figure 16 restores the perturbed goal; in Figure 17 the robot asks for help on the help
    topic, the scripted human completes its partial rotation, and the robot resumes."""
    trace = tmp_path / "trace.jsonl"
    cmd = [sys.executable, "-m", "planhrc.cli.main", "ros", "run", scenario, "--speed", SPEED]
    cmd += ["--domain-id", str(random.Random().randrange(101, 232)), "--time-limit", "60"]
    proc = subprocess.Popen(
        [*cmd, "--trace", str(trace)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    seen: list[str] = []
    try:
        while proc.poll() is None and not seen:
            time.sleep(0.3)
            try:
                sockets = process_sockets(proc.pid)
            except OSError:
                break
            if any(s.protocol == "udp" for s in sockets):
                assert not off_loopback(sockets), [s.describe() for s in sockets]
                seen = [s.describe() for s in sockets]
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:  # a failed check or a hang: leave no node process behind
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, out
    assert seen, "the node process was never seen holding a socket"
    assert "goal holds" in out
    events = [loads(line, "trace") for line in trace.read_text().splitlines()]
    decided = [e["kind"] for e in events if e.get("event") == "decision"]
    it = iter(decided)
    assert all(k in it for k in kinds), decided  # in this order, others in between
    assert decided[-1] == "monitor"


@pytest.mark.skipif(camera_missing() is not None, reason="the camera extra (OpenCV, numba) missing")
def test_camera_images_over_ros_reach_the_goal() -> None:
    cmd = [sys.executable, "-m", "planhrc.cli.main", "ros", "run", "paper-fig14", "--speed", "5"]
    cmd += ["--camera", "image", "--camera-hz", "4", "--time-limit", "90"]
    cmd += ["--domain-id", str(random.Random().randrange(101, 232))]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "goal_reached" in out.stdout and "goal holds" in out.stdout


PHYSICS_ONE_TURN = ONE_TURN
ARM_JOINTS = [
    f"{a}_{j}" for a in ("left", "right") for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")
]
FINGER_JOINTS = [f"{a}_gripper_{f}_finger_joint" for a in "lr" for f in "lr"]


def _physics_missing() -> str | None:
    for module in ("mujoco", "mink"):
        if importlib.util.find_spec(module) is None:
            return module
    return None


class JointWatch:
    """What the probe saw on joint_states and image: counts, names, how far the arms moved."""

    def __init__(self, probe: Probe) -> None:
        from sensor_msgs.msg import Image, JointState

        from planhrc.ros.core import READINGS

        self.lock = probe.lock
        self.count = 0
        self.names: list[str] = []
        self.first: list[float] | None = None
        self.moved = 0.0  # the largest change of an arm joint from the first message (rad)
        self.effort = 0.0  # the largest effort on an arm joint (N·m)
        self.finite = True
        self.stamps: list[float] = []
        self.images: list[tuple[int, int, str, str]] = []
        node = probe.node
        self.subs = [
            node.create_subscription(JointState, "joint_states", self.on_joints, READINGS),
            node.create_subscription(Image, "image", self.on_image, READINGS),
        ]

    def on_joints(self, msg: Any) -> None:
        import math

        with self.lock:
            self.count += 1
            self.names = list(msg.name)
            q = [float(v) for v in msg.position]
            self.finite &= all(
                math.isfinite(float(v)) for v in [*q, *msg.velocity, *msg.effort]
            ) and len(q) == len(msg.velocity) == len(msg.effort) == len(self.names)
            arms = [q[self.names.index(n)] for n in ARM_JOINTS]
            effort = [abs(float(msg.effort[self.names.index(n)])) for n in ARM_JOINTS]
            self.effort = max(self.effort, *effort)
            if self.first is None:
                self.first = arms
            self.moved = max(
                self.moved, *(abs(a - b) for a, b in zip(arms, self.first, strict=True))
            )
            self.stamps.append(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)

    def on_image(self, msg: Any) -> None:
        with self.lock:
            self.images.append((msg.width, msg.height, msg.encoding, msg.header.frame_id))


@pytest.mark.skipif(_physics_missing() is not None, reason="the physics extra (mujoco, mink)")
@pytest.mark.parametrize("camera", ["markers", "image"])
def test_ros_run_in_physics_reaches_the_goal_publishing_baxters_joints(
    probe: Probe, domain_id: int, tmp_path: Path, camera: str
) -> None:
    """``ros run --world physics``: Baxter in MuJoCo turns j2 and the goal holds; the probe
    hears Baxter's joint states (his own joint names) change while the arm moves and, with
    ``--camera image``, the head camera's frames, which perception read the goal from."""
    if camera == "image" and camera_missing() is not None:
        pytest.skip("the camera extra (OpenCV, numba) missing")
    watch = JointWatch(probe)
    (tmp_path / "one.yaml").write_text(PHYSICS_ONE_TURN)
    scenario = str(tmp_path / "one.yaml")
    cmd = [sys.executable, "-m", "planhrc.cli.main", "ros", "run", scenario, "--world"]
    cmd += ["physics", "--speed", SPEED, "--domain-id", str(domain_id), "--time-limit", "90"]
    cmd += ["--camera", camera, "--camera-hz", "1" if camera == "image" else "10"]
    t0 = time.monotonic()
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=150)
    wall = time.monotonic() - t0
    log = out.stdout + out.stderr
    assert out.returncode == 0, log
    assert "goal holds" in out.stdout and "goal_reached" in out.stdout and "Traceback" not in log
    time.sleep(0.5)  # the last messages in flight
    from planhrc.sim.physics.cell import CELL

    with watch.lock:
        assert watch.count >= 50, f"{watch.count} joint states; {log}"
        assert set(ARM_JOINTS + FINGER_JOINTS) <= set(watch.names), watch.names
        assert watch.finite
        assert watch.moved > 0.1, f"the arm joints moved by {watch.moved:.3f} rad at most"
        assert watch.effort > 1.0, f"the servos pushed {watch.effort:.3f} N·m at most"
        span = watch.stamps[-1] - watch.stamps[0]
        images = list(watch.images)
    print(f"{camera}: {wall:.1f} s wall, {watch.count} joint states over {span:.1f} s; {log}")
    if camera == "image":
        w, h = CELL.head.size
        assert (w, h, "mono8", "head_camera") in images, images[:3]
    else:
        assert not images


@pytest.mark.skipif(_physics_missing() is not None, reason="the physics extra (mujoco, mink)")
def test_ros_run_in_physics_stops_mid_motion_on_sigint(
    probe: Probe, domain_id: int, tmp_path: Path
) -> None:
    """Ctrl-C while Baxter turns the link: the motion is cancelled (the arms let go and go home
    at once, unpaced), the driver says so, and the process ends promptly with no traceback."""
    (tmp_path / "one.yaml").write_text(PHYSICS_ONE_TURN)
    cmd = [sys.executable, "-m", "planhrc.cli.main", "ros", "run", str(tmp_path / "one.yaml")]
    cmd += ["--world", "physics", "--speed", "1", "--domain-id", str(domain_id)]
    log = (tmp_path / "run.log").open("w")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, text=True)
    try:
        probe.wait_for(probe.status(1, "action enabled"), 60, "acknowledgement of action 1")
        time.sleep(1.0)  # into the motion: at speed 1 it takes ten seconds or so
        signalled = time.monotonic()
        proc.send_signal(signal.SIGINT)
        code = proc.wait(timeout=30)
        took = time.monotonic() - signalled
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    out = (tmp_path / "run.log").read_text()
    assert code == 0 and "stopped by SIGINT" in out and "Traceback" not in out, out
    assert took < 15, f"{took:.1f} s to shut down"
    final = probe.wait_for(probe.status(1, "action failed"), 5, "the driver's cancellation")
    assert "shutting down" in final["information"]["reason"], final


def test_ros_run_in_physics_bad_environment_is_one_line(tmp_path: Path) -> None:
    """No MuJoCo (a path hook refuses it, as a venv without the extra would), no OpenGL backend
    for --camera image (MUJOCO_GL names one the machine lacks), a speed that is not finite:
    one line naming what to do, exit 2, no traceback, no node started."""
    (tmp_path / "one.yaml").write_text(PHYSICS_ONE_TURN)
    hide = hiding(tmp_path)
    path = os.environ.get("PYTHONPATH", "")
    base = [sys.executable, "-m", "planhrc.cli.main", "ros", "run", str(tmp_path / "one.yaml")]
    base += ["--domain-id", str(random.Random().randrange(101, 232)), "--time-limit", "5"]
    cases: list[tuple[list[str], dict[str, str], str]] = [
        (["--world", "physics"], {"PYTHONPATH": f"{hide}{os.pathsep}{path}"}, "planhrc[physics]"),
        (["--joint-states-hz", "inf"], {}, "--joint-states-hz"),
        (["--speed", "inf"], {}, "must be a finite number"),
    ]
    import ctypes.util

    if _physics_missing() is None and ctypes.util.find_library("OSMesa") is None:
        osmesa = {"MUJOCO_GL": "osmesa"}
        cases.append((["--world", "physics", "--camera", "image"], osmesa, "libosmesa6"))
    for args, env, want in cases:
        res = subprocess.run(
            [*base, *args], capture_output=True, text=True, timeout=120, env={**os.environ, **env}
        )
        lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
        assert res.returncode == 2, (args, res.stdout, res.stderr)
        assert len(lines) == 1 and want in lines[0], (args, res.stderr)
        assert "hosting" not in res.stdout and "Traceback" not in res.stderr
