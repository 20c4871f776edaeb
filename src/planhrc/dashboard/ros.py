"""The dashboard as one more ROS 2 node: watches a running ``planhrc ros run``, steers it too."""

# It listens to the perception, decisions, dispatch, feedback, help and state topics, turns each
# message into the trace's own event form (so the page draws it with the same code), and offers
# the same controls through the system's services and topics: the executor's pause and resume,
# the knowledge base's goal parameter, the simulated world's human topic.

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

# rclpy reads the DDS settings when it loads: the caller runs planhrc.ros.network.configure first
import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import Image
from std_msgs.msg import String
from std_srvs.srv import Trigger

from planhrc.dashboard.bus import EventBus
from planhrc.dashboard.camera import CameraTap
from planhrc.dashboard.control import Refusal, parse_drag, parse_goal
from planhrc.errors import PlanhrcError
from planhrc.execution.trace import goal_json, motion_json, object_json, perception_json
from planhrc.formats import VERSIONS
from planhrc.perception import camera_missing
from planhrc.ros import graph
from planhrc.ros.codec import dumps, goal_of, loads, outcome_of, perception_of
from planhrc.ros.core import EVENTS, LATCHED, READINGS
from planhrc.ros.messages import image_pixels
from planhrc.sim.scenario import Scenario

#: Camera frames per second the dashboard reads from the image topic (each is an ArUco pass).
CAMERA_HZ = 2.0


class RosBackend:
    """Events and controls of a ROS 2 system, for the page (a dashboard Backend)."""

    simulation = True  # a drag goes to the world node's human topic; refused if none listens

    def __init__(self, scenario: Scenario, namespace: str, domain_id: int, timeout_s: float = 5.0):
        self.scenario = scenario
        self.object = scenario.task.object
        self.namespace = namespace.strip("/")
        self.timeout_s = timeout_s
        self.bus = EventBus()
        self.context = Context()
        rclpy.init(
            context=self.context,
            domain_id=domain_id,
            signal_handler_options=SignalHandlerOptions.NO,
        )
        self.node = Node("dashboard", context=self.context, namespace=self.namespace)
        base = scenario.start_base
        self.bus.publish(
            {
                "event": "episode",
                "schema_version": VERSIONS["trace"],
                "name": f"{scenario.name} (ROS 2, /{self.namespace})",
                "object": object_json(self.object, base),
                "goal_targets": goal_json(scenario.task.goal),
                "goal": scenario.task.goal.describe(),
            }
        )
        self._goal_text = scenario.task.goal.describe()
        self._help: str | None = None
        self._activity: dict[str, Any] | None = None
        self._t = 0.0
        self._lock = threading.Lock()
        topics: list[tuple[graph.Endpoint, Callable[[dict[str, Any]], None], Any]] = [
            (graph.CONFIGURATION, self._on_perception, READINGS),
            (graph.DECISIONS, self._on_decision, EVENTS),
            (graph.DISPATCH, self._on_dispatch, EVENTS),
            (graph.FEEDBACK, self._on_feedback, EVENTS),
            (graph.HELP, self._on_help, LATCHED),
            (graph.STATE, self._on_state, LATCHED),
        ]
        for endpoint, handler, qos in topics:
            self.node.create_subscription(
                String, endpoint.name, self._reader(endpoint, handler), qos
            )
        self.human = self.node.create_publisher(String, graph.HUMAN.name, EVENTS)
        self.camera: CameraTap | None = None
        self._frame_at = -1.0
        self._scene: Any = None
        if camera_missing() is None:  # the camera extra reads the image topic
            from planhrc.perception.analysis import SceneReader

            self._scene = SceneReader(self.object, tolerance_deg=scenario.noise.tolerance_deg)
            self.camera = CameraTap()
            self.node.create_subscription(Image, graph.IMAGE.name, self._on_image, READINGS)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._closed = threading.Event()
        self._thread = threading.Thread(
            target=self._spin, name="planhrc-dashboard-ros", daemon=True
        )
        self._thread.start()

    # Topics → the trace's events (callbacks run in the spin thread, one at a time).
    def _reader(
        self, endpoint: graph.Endpoint, handler: Callable[[dict[str, Any]], None]
    ) -> Callable[[Any], None]:
        def read(msg: Any) -> None:
            try:
                handler(loads(msg.data, endpoint.name))
            except (PlanhrcError, KeyError, TypeError, ValueError) as exc:
                self.bus.publish(
                    {"event": "error", "reason": f"bad {endpoint.name} message: {exc}"}
                )

        return read

    def _on_perception(self, doc: dict[str, Any]) -> None:
        p = perception_of(self.object, doc)
        self._t = max(self._t, p.time)
        self.bus.publish(perception_json(p))

    def _on_decision(self, doc: dict[str, Any]) -> None:
        self._t = max(self._t, float(doc.get("t", 0.0)))
        self.bus.publish({k: v for k, v in doc.items() if k != "seq"})

    def _on_dispatch(self, doc: dict[str, Any]) -> None:
        params = doc.get("parameters", {})
        if doc.get("name") == "rotate" and "held_link" in params:
            self._activity = {
                "held": int(params["held_link"]),
                "moving": int(params["moving_link"]),
                "hold_arm": None,
                "move_arm": None,
                "joint": int(params.get("joint", 0)),
            }
            self._tick()

    def _on_feedback(self, doc: dict[str, Any]) -> None:
        info = doc.get("information", {})
        if doc.get("status") in ("action achieved", "action failed") and "motion" in info:
            self._activity = None
            self.bus.publish(motion_json(outcome_of(info)))
            self._tick()

    def _on_image(self, msg: Any) -> None:
        """At most ``CAMERA_HZ`` frames a second: detect the markers, keep the frame for the page."""
        now = time.monotonic()
        if self.camera is None or now - self._frame_at < 1.0 / CAMERA_HZ:
            return
        self._frame_at = now
        try:
            pixels = image_pixels(msg)
        except PlanhrcError as exc:
            self.bus.publish({"event": "error", "reason": f"bad image message: {exc}"})
            return
        reading = self._scene.read(pixels, self._t)
        self.camera.keep(pixels, reading.markers, reading.perception)
        self._tick()

    def _on_help(self, doc: dict[str, Any]) -> None:
        reason = doc.get("reason")
        self._help = None if reason is None else str(reason)
        self._tick()

    def _on_state(self, doc: dict[str, Any]) -> None:
        goal_doc = doc.get("goal")
        if goal_doc is None:
            return
        goal = goal_of(self.object, goal_doc)
        if goal.describe() != self._goal_text:
            self._goal_text = goal.describe()
            t = float(doc.get("time", self._t))
            self.bus.publish({"event": "goal", "t": t, "by": "knowledge base", **goal_json(goal)})

    def _tick(self) -> None:
        self.bus.tick(
            {
                "t": self._t,
                "angles": None,
                "activity": self._activity,
                "help": self._help,
                "paused": None,
                "camera": None,
            }
        )

    def _spin(self) -> None:
        while not self._closed.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    # Controls (called from a worker thread of the web server).
    def _trigger(self, name: str) -> tuple[bool, str]:
        client: Any = self.node.create_client(Trigger, name)
        try:
            if not client.wait_for_service(timeout_sec=self.timeout_s):
                return False, f"service {name} is not offered (is the executor running?)"
            response = self._wait(client.call_async(Trigger.Request()))
            if response is None:
                return False, f"no answer from {name} within {self.timeout_s:g} s"
            return bool(response.success), str(response.message)
        finally:
            self.node.destroy_client(client)

    def _wait(self, future: Any) -> Any:
        deadline = time.monotonic() + self.timeout_s
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.02)
        return future.result() if future.done() else None

    def _hold(self, held: bool) -> bool | Refusal:
        endpoint = graph.PAUSE if held else graph.RESUME
        ok, message = self._trigger(f"/{self.namespace}/{endpoint.name}")
        if not ok:
            return Refusal(message, 503)
        return not message.startswith("already")

    def pause(self) -> bool | Refusal:
        """The executor's pause service."""
        return self._hold(True)

    def resume(self) -> bool | Refusal:
        """The executor's resume service."""
        return self._hold(False)

    def set_goal(self, body: Any) -> str | Refusal:
        """Checked here as the CLI checks it, then set as the knowledge base's goal parameter."""
        goal = parse_goal(self.object, body)
        if isinstance(goal, Refusal):
            return goal
        name = f"/{self.namespace}/{graph.SET_GOAL.name}"
        client: Any = self.node.create_client(SetParameters, name)
        try:
            if not client.wait_for_service(timeout_sec=self.timeout_s):
                return Refusal(
                    f"service {name} is not offered (is the knowledge base running?)", 503
                )
            value = ParameterValue(
                type=ParameterType.PARAMETER_STRING, string_value=goal.describe()
            )
            request = SetParameters.Request(parameters=[Parameter(name="goal", value=value)])
            response = self._wait(client.call_async(request))
        finally:
            self.node.destroy_client(client)
        if response is None:
            return Refusal(f"no answer from {name} within {self.timeout_s:g} s", 504)
        result = response.results[0]
        if not result.successful:
            return Refusal(f"the knowledge base refused the goal: {result.reason}", 409)
        return goal.describe()

    def drag(self, body: Any) -> str | Refusal:
        """A human turn on the simulated world's human topic."""
        drag = parse_drag(self.object, body)
        if isinstance(drag, Refusal):
            return drag
        if self.human.get_subscription_count() == 0:
            return Refusal("no simulated world listens on the human topic", 409)
        self.human.publish(
            String(data=dumps({"act": "rotate", "joint": drag.joint, "degrees": drag.degrees}))
        )
        return drag.describe()

    def camera_png(self) -> tuple[int, bytes] | None:
        """The latest frame of the image topic with its markers (with ``--camera image``)."""
        return None if self.camera is None else self.camera.png()

    def close(self) -> None:
        """Leave the graph."""
        self._closed.set()
        self._thread.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@dataclass
class Attached:
    """A ROS backend for the dashboard and how to leave the graph."""

    backend: RosBackend

    def close(self) -> None:
        """Leave the graph."""
        self.backend.close()


def attach(scenario: Scenario, namespace: str, domain_id: int) -> Attached:
    """Join the ROS 2 graph of a running ``planhrc ros run`` as the ``dashboard`` node."""
    return Attached(RosBackend(scenario, namespace, domain_id))
