"""The core nodes: perception, the knowledge base with its planner, and the executor (Figure 5)."""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from geometry_msgs.msg import PoseArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image
from std_msgs.msg import String
from std_srvs.srv import Trigger

from planhrc.errors import PlanhrcError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Goal
from planhrc.model.perception import Perception, quantize, safe_tolerance
from planhrc.perception import camera_missing
from planhrc.perception.convention import Homography
from planhrc.ros import graph
from planhrc.ros.codec import Document, dumps, parse_goal, perception_doc
from planhrc.ros.dispatch import Dispatch, Feedback
from planhrc.ros.loop import MonitorLoop
from planhrc.ros.messages import doc_of, image_pixels, measured_angles, measured_base, string_msg
from planhrc.ros.proxies import DispatchingRobot, LatestPerception, PublishedHelp

if TYPE_CHECKING:
    from planhrc.perception.analysis import SceneReader

#: Last value kept for late joiners (state, help).
LATCHED = QoSProfile(
    depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE
)
#: Events nobody may miss (dispatch, feedback, decisions, interventions).
EVENTS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
#: Readings: only the newest matters.
READINGS = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE)


def stamp_of(node: Node) -> Callable[[], float]:
    """The node's clock in seconds (system time, comparable across processes on one host)."""
    return lambda: node.get_clock().now().nanoseconds * 1e-9


def header_seconds(msg: Any) -> float:
    """A message header's stamp in seconds."""
    return float(msg.header.stamp.sec) + float(msg.header.stamp.nanosec) * 1e-9


class PerceptionNode:
    """Marker poses or camera images in, the perceived configuration (or why it is uncertain) out.

    Images are read by planhrc.perception's ArUco pipeline with the camera's homography; without
    one, the table's corner markers calibrate each frame.
    """

    def __init__(
        self,
        context: Context,
        namespace: str,
        obj: ArticulatedObject,
        tolerance_deg: float,
        homography: Homography | None = None,
    ):
        self.node = Node(graph.Node.PERCEPTION.value, context=context, namespace=namespace)
        self.object = obj
        self.tolerance = safe_tolerance(obj.orientations, tolerance_deg)
        self.readings = 0
        self.pub = self.node.create_publisher(String, graph.CONFIGURATION.name, READINGS)
        self.node.create_subscription(PoseArray, graph.MARKERS.name, self.on_markers, READINGS)
        self.reader: SceneReader | None = None
        missing = camera_missing()
        if missing is not None:
            self.node.get_logger().info(
                f"no {missing} (camera extra): the image topic is not read (markers only)"
            )
            return
        from planhrc.perception.analysis import SceneReader

        self.reader = SceneReader(obj, homography=homography, tolerance_deg=self.tolerance)
        self.node.create_subscription(Image, graph.IMAGE.name, self.on_image, READINGS)

    def on_markers(self, msg: Any) -> None:
        """Quantize one reading of the markers (docs/spec.md §6.2) and publish it."""
        stamp = header_seconds(msg)
        p = quantize(self.object, stamp, measured_angles(self.object, msg), self.tolerance)
        self._publish(dataclasses.replace(p, base=measured_base(self.object, msg)), stamp)

    def on_image(self, msg: Any) -> None:
        """Detect the markers in one frame, measure and quantize (docs/spec.md §6.2), publish."""
        assert self.reader is not None
        stamp = header_seconds(msg)
        try:
            pixels = image_pixels(msg)
        except PlanhrcError as exc:
            self.node.get_logger().error(f"image ignored: {exc}")
            return
        self._publish(self.reader.read(pixels, stamp).perception, stamp)

    def _publish(self, p: Perception, stamp: float) -> None:
        doc = perception_doc(p)
        doc["stamp"] = stamp
        self.readings += 1
        self.pub.publish(string_msg(doc))


class ExecutorNode:
    """Runs the monitor in its own thread; dispatches motions and reads feedback, with deadlines."""

    def __init__(
        self,
        context: Context,
        namespace: str,
        obj: ArticulatedObject,
        stop: threading.Event,
        *,
        fresh_s: float = 2.0,
        ack_timeout_s: float = 2.0,
    ):
        self.node = Node(graph.Node.EXECUTOR.value, context=context, namespace=namespace)
        n = self.node
        self.stop = stop
        self.dispatch_pub = n.create_publisher(String, graph.DISPATCH.name, EVENTS)
        self.feedback_pub = n.create_publisher(String, graph.FEEDBACK.name, EVENTS)
        self.decision_pub = n.create_publisher(String, graph.DECISIONS.name, EVENTS)
        self.help_pub = n.create_publisher(String, graph.HELP.name, LATCHED)
        stamp = stamp_of(n)
        self.perceiver = LatestPerception(obj, stamp, fresh_s, stop)
        self.robot = DispatchingRobot(
            self._dispatch,
            self._report,
            stamp,
            stop,
            ack_timeout_s=ack_timeout_s,
            drivers=self.dispatch_pub.get_subscription_count,
        )
        self.help = PublishedHelp(lambda doc: self.help_pub.publish(string_msg(doc)))
        n.create_subscription(String, graph.CONFIGURATION.name, self.on_configuration, READINGS)
        n.create_subscription(String, graph.FEEDBACK.name, self.on_feedback, EVENTS)
        n.create_service(Trigger, "~/pause", self._hold(True))
        n.create_service(Trigger, "~/resume", self._hold(False))
        self.loop: MonitorLoop | None = None
        self.thread: threading.Thread | None = None
        self.error: BaseException | None = None

    def _hold(self, held: bool) -> Callable[[Any, Any], Any]:
        """The pause and resume services: the monitor holds after its current motion."""

        def serve(request: Any, response: Any) -> Any:
            if self.loop is None:
                response.success, response.message = False, "the executor has not started"
                return response
            changed = self.loop.hold.hold(held)
            word = "paused" if held else "running"
            response.success = True
            response.message = word if changed else f"already {word}"
            return response

        return serve

    def _dispatch(self, d: Dispatch) -> None:
        self.node.get_logger().info(f"dispatch {d.name} #{d.action_id}: {dumps(d.parameters)}")
        self.dispatch_pub.publish(string_msg(d.doc()))

    def _report(self, fb: Feedback) -> None:
        self.node.get_logger().warning(
            f"action {fb.action_id} failed: {fb.information.get('reason')}"
        )
        self.feedback_pub.publish(string_msg(fb.doc()))

    def publish_decision(self, doc: Document) -> None:
        """One decision on the decisions topic."""
        self.decision_pub.publish(string_msg(doc))

    def on_configuration(self, msg: Any) -> None:
        """A perception arrived."""
        try:
            self.perceiver.offer(doc_of(msg, "configuration"))
        except PlanhrcError as exc:
            self.node.get_logger().error(f"bad configuration message ignored: {exc}")

    def on_feedback(self, msg: Any) -> None:
        """A driver's feedback arrived."""
        try:
            self.robot.on_feedback(Feedback.of(doc_of(msg, "action_feedback")))
        except PlanhrcError as exc:
            self.node.get_logger().error(f"bad action_feedback message ignored: {exc}")

    def start(self, loop: MonitorLoop, done: Callable[[MonitorLoop], bool] | None) -> None:
        """Start the monitor's thread."""
        self.loop = loop

        def monitor() -> None:
            try:
                loop.run(self.stop, done)
            except BaseException as exc:  # reported by the system, which then shuts down
                self.error = exc
                self.stop.set()

        self.thread = threading.Thread(target=monitor, name="planhrc-monitor", daemon=True)
        self.thread.start()


class KnowledgeBaseNode:
    """The goal (a parameter), the current state, plan and expected states, and planning requests."""

    def __init__(self, context: Context, namespace: str, obj: ArticulatedObject, goal: Goal):
        self.node = Node(graph.Node.KNOWLEDGE_BASE.value, context=context, namespace=namespace)
        n = self.node
        self.object = obj
        self.loop: MonitorLoop | None = None
        self.state_pub = n.create_publisher(String, graph.STATE.name, LATCHED)
        n.declare_parameter("goal", goal.describe())
        n.add_on_set_parameters_callback(self.on_parameters)
        n.create_service(Trigger, "~/get_state", self._serve(lambda e: e.snapshot.state))
        n.create_service(Trigger, "~/get_plan", self._serve(lambda e: e.snapshot.plan))
        n.create_service(Trigger, "~/get_expected", self._serve(lambda e: e.snapshot.expected))
        n.create_service(Trigger, "~/plan", self.on_plan)

    def publish_state(self, doc: Document) -> None:
        """The current state on the latched state topic."""
        self.state_pub.publish(string_msg(doc))

    def on_parameters(self, params: list[Parameter[Any]]) -> SetParametersResult:
        """Accept a new goal only if it is valid for the object."""
        for p in params:
            if p.name != "goal":
                continue
            try:
                goal = parse_goal(self.object, str(p.value))
            except PlanhrcError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
            if self.loop is not None:
                self.loop.request_goal(goal)
            self.node.get_logger().info(f"new goal {goal.describe()}")
        return SetParametersResult(successful=True)

    def _serve(self, pick: Callable[[MonitorLoop], Document]) -> Callable[[Any, Any], Any]:
        def serve(request: Any, response: Any) -> Any:
            if self.loop is None:
                response.success, response.message = False, "the executor has not started"
                return response
            response.success, response.message = True, dumps(pick(self.loop))
            return response

        return serve

    def on_plan(self, request: Any, response: Any) -> Any:
        """Ask the executor to plan from the perceived state at its next step."""
        if self.loop is None:
            response.success, response.message = False, "the executor has not started"
            return response
        self.loop.request_plan()
        response.success = True
        response.message = "replanning from the perceived state at the next step"
        return response
