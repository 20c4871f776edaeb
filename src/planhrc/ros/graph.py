"""The node graph: every node, topic and service planhrc offers on ROS 2, with its type.

Plain data with no ROS import, so ``planhrc ros topics`` and the docs work without the extra.
All names live under the namespace ``/planhrc`` (``--namespace`` changes it).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

NAMESPACE = "planhrc"


class Node(StrEnum):
    """The nodes; ``core`` and ``sim`` are the usual process groups."""

    PERCEPTION = "perception"
    KNOWLEDGE_BASE = "knowledge_base"
    EXECUTOR = "executor"
    WORLD = "world"
    ROBOT = "robot"


CORE = (Node.PERCEPTION, Node.KNOWLEDGE_BASE, Node.EXECUTOR)
SIM = (Node.WORLD, Node.ROBOT)


class Kind(StrEnum):
    """Topic or service."""

    TOPIC = "topic"
    SERVICE = "service"


@dataclass(frozen=True)
class Endpoint:
    """One topic or service: its name under the namespace, type, who offers and who uses it."""

    name: str
    kind: Kind
    type: str
    offered_by: tuple[Node, ...]
    used_by: tuple[Node, ...]
    content: str
    latched: bool = False

    def full_name(self, namespace: str = NAMESPACE) -> str:
        """``/planhrc/action_dispatch``."""
        return f"/{namespace}/{self.name}" if namespace else f"/{self.name}"


STRING = "std_msgs/msg/String"
TRIGGER = "std_srvs/srv/Trigger"

MARKERS = Endpoint(
    "markers",
    Kind.TOPIC,
    "geometry_msgs/msg/PoseArray",
    (Node.WORLD,),
    (Node.PERCEPTION,),
    "marker poses in the table frame; poses[m] is marker id m, all-zero quaternion = unseen",
)
IMAGE = Endpoint(
    "image",
    Kind.TOPIC,
    "sensor_msgs/msg/Image",
    (Node.WORLD,),
    (Node.PERCEPTION,),
    "camera frames (bgr8, rgb8 or mono8) read by the ArUco pipeline when OpenCV is installed; "
    "the world publishes them with --camera image (kinematic: the overhead camera, frame_id "
    "camera; physics: Baxter's head camera rendered by MuJoCo, frame_id head_camera)",
)
JOINT_STATES = Endpoint(
    "joint_states",
    Kind.TOPIC,
    "sensor_msgs/msg/JointState",
    (Node.WORLD,),
    (),
    "--world physics: Baxter's joints as a real Baxter names them (left_s0 .. left_w2, "
    "right_s0 .. right_w2, l_gripper_l_finger_joint ..): position, velocity, effort from "
    "MuJoCo, at --joint-states-hz in simulated time",
)
CONFIGURATION = Endpoint(
    "configuration",
    Kind.TOPIC,
    STRING,
    (Node.PERCEPTION,),
    (Node.EXECUTOR,),
    "JSON perception: stamp, configuration (indices, degrees) or null, measured θa, issues",
)
HUMAN = Endpoint(
    "human",
    Kind.TOPIC,
    STRING,
    (),
    (Node.WORLD,),
    'JSON intervention on the simulated object: {"act": "rotate", "joint": 3, "degrees": 90}, '
    "turn, move, complete_partial",
)
HELP = Endpoint(
    "help",
    Kind.TOPIC,
    STRING,
    (Node.EXECUTOR,),
    (Node.WORLD,),
    'JSON request for the human: {"reason": "...", "time": t}; reason null withdraws it',
    latched=True,
)
DISPATCH = Endpoint(
    "action_dispatch",
    Kind.TOPIC,
    STRING,
    (Node.EXECUTOR,),
    (Node.ROBOT,),
    "JSON ROSPlan ActionDispatch: action_id, plan_id, name rotate|cancel_action, parameters",
)
FEEDBACK = Endpoint(
    "action_feedback",
    Kind.TOPIC,
    STRING,
    (Node.ROBOT, Node.EXECUTOR),
    (Node.EXECUTOR,),
    "JSON ROSPlan ActionFeedback: action enabled | achieved | failed | precondition false; "
    "the executor adds 'failed' when a driver times out",
)
STATE = Endpoint(
    "state",
    Kind.TOPIC,
    STRING,
    (Node.KNOWLEDGE_BASE,),
    (),
    "JSON current state: configuration, facts, goal, at_goal, plan and next step",
    latched=True,
)
DECISIONS = Endpoint(
    "decisions",
    Kind.TOPIC,
    STRING,
    (Node.EXECUTOR,),
    (),
    "JSON decision: kind (plan, execute, resume, replan, wait, goal_reached, monitor, "
    "restore), reason, states, step",
)
GET_STATE = Endpoint(
    "knowledge_base/get_state",
    Kind.SERVICE,
    TRIGGER,
    (Node.KNOWLEDGE_BASE,),
    (),
    "message = JSON current state (as on the state topic)",
)
GET_PLAN = Endpoint(
    "knowledge_base/get_plan",
    Kind.SERVICE,
    TRIGGER,
    (Node.KNOWLEDGE_BASE,),
    (),
    "message = JSON plan: plan_id, steps (joint, direction, moving), next step",
)
GET_EXPECTED = Endpoint(
    "knowledge_base/get_expected",
    Kind.SERVICE,
    TRIGGER,
    (Node.KNOWLEDGE_BASE,),
    (),
    "message = JSON expected states se_1..se_N+1 and preconditions pre(a_j) as facts",
)
PLAN = Endpoint(
    "knowledge_base/plan",
    Kind.SERVICE,
    TRIGGER,
    (Node.KNOWLEDGE_BASE,),
    (),
    "drop the current plan so the executor replans from the perceived state",
)
SET_GOAL = Endpoint(
    "knowledge_base/set_parameters",
    Kind.SERVICE,
    "rcl_interfaces/srv/SetParameters",
    (Node.KNOWLEDGE_BASE,),
    (),
    "set parameter goal = 'relative(0,*,90)' (string); rejected with a reason if invalid",
)

PAUSE = Endpoint(
    "executor/pause",
    Kind.SERVICE,
    TRIGGER,
    (Node.EXECUTOR,),
    (),
    "the operator's pause: the robot finishes its current motion, then starts none",
)
RESUME = Endpoint(
    "executor/resume",
    Kind.SERVICE,
    TRIGGER,
    (Node.EXECUTOR,),
    (),
    "end the operator's pause",
)

ENDPOINTS: tuple[Endpoint, ...] = (
    MARKERS,
    IMAGE,
    JOINT_STATES,
    CONFIGURATION,
    HUMAN,
    HELP,
    DISPATCH,
    FEEDBACK,
    STATE,
    DECISIONS,
    GET_STATE,
    GET_PLAN,
    GET_EXPECTED,
    PLAN,
    SET_GOAL,
    PAUSE,
    RESUME,
)
