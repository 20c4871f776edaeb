"""Conversions between planhrc values and ROS 2 messages; pure functions (docs/ros.md).

Marker convention for geometry_msgs/PoseArray (frame ``table``, metres): ``poses[m]`` is the
pose of the fiducial marker with id ``m``, for every id from 0 to the largest one read.
A marker sits at the middle of its link, flat on the table, its x-axis along the link from jk
to j(k+1) (planhrc.perception.convention), so its yaw is the link's absolute angle θa_k.
A marker that was not seen is a pose whose quaternion is all zeros (not a rotation).

Images (sensor_msgs/Image) carry ``bgr8``, ``rgb8`` or ``mono8`` pixels; they become the
BGR or grey numpy arrays the ArUco pipeline reads.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from geometry_msgs.msg import Point, Pose, PoseArray, Quaternion
from sensor_msgs.msg import Image
from std_msgs.msg import String

from planhrc.errors import InvalidValueError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.pose import ObjectPose
from planhrc.ros.codec import Document, dumps, loads

TABLE_FRAME = "table"


def yaw_quaternion(degrees: float) -> Quaternion:
    """The rotation about the table's z-axis by an angle."""
    half = math.radians(degrees) / 2
    return Quaternion(x=0.0, y=0.0, z=math.sin(half), w=math.cos(half))


def quaternion_yaw(q: Any) -> float | None:
    """The yaw in degrees [0, 360) of a quaternion, or None for the all-zero "unseen" one."""
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if norm < 0.5:
        return None
    siny = 2.0 * (q.w * q.z + q.x * q.y)
    cosy = 1.0 - 2.0 * (q.y * q.y + q.z * q.z) / (norm * norm)
    return math.degrees(math.atan2(siny / (norm * norm), cosy)) % 360.0


def _unseen() -> Pose:
    return Pose(
        position=Point(x=0.0, y=0.0, z=0.0), orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=0.0)
    )


def markers_of_pose(pose: ObjectPose, visible: Sequence[bool] | None = None) -> PoseArray:
    """The PoseArray a perfect camera would report for an object pose (hidden links unseen)."""
    obj = pose.object
    size = max(link.marker_id for link in obj.links) + 1
    poses = [_unseen() for _ in range(size)]
    for k, (link, centre, angle) in enumerate(
        zip(obj.links, pose.link_centres(), pose.angles, strict=True)
    ):
        if visible is not None and not visible[k]:
            continue
        poses[link.marker_id] = Pose(
            position=Point(x=float(centre[0]), y=float(centre[1]), z=0.0),
            orientation=yaw_quaternion(angle),
        )
    msg = PoseArray()
    msg.header.frame_id = TABLE_FRAME
    msg.poses = poses
    return msg


def measured_angles(obj: ArticulatedObject, markers: Any) -> tuple[float | None, ...]:
    """θa of l1..ln from a PoseArray under the marker convention (None: marker not seen)."""
    out: list[float | None] = []
    for link in obj.links:
        m = link.marker_id
        out.append(quaternion_yaw(markers.poses[m].orientation) if m < len(markers.poses) else None)
    return tuple(out)


def measured_base(obj: ArticulatedObject, markers: Any) -> tuple[float, float] | None:
    """Where j1 is: half a length of l1 behind l1's marker (None when that marker is unseen)."""
    m = obj.links[0].marker_id
    if m >= len(markers.poses):
        return None
    pose = markers.poses[m]
    yaw = quaternion_yaw(pose.orientation)
    if yaw is None:
        return None
    half, t = obj.links[0].length / 2, math.radians(yaw)
    return (pose.position.x - half * math.cos(t), pose.position.y - half * math.sin(t))


def string_msg(doc: Document) -> String:
    """A JSON document in a std_msgs/String."""
    return String(data=dumps(doc))


def doc_of(msg: Any, what: str) -> Document:
    """The JSON document a std_msgs/String carries."""
    return loads(str(msg.data), what)


#: Channels of the image encodings accepted.
ENCODINGS = {"bgr8": 3, "rgb8": 3, "mono8": 1}


def image_msg(pixels: npt.NDArray[np.uint8], encoding: str = "bgr8") -> Image:
    """A camera frame (H×W×3 BGR or RGB, or H×W grey) as a sensor_msgs/Image."""
    channels = ENCODINGS.get(encoding)
    if channels is None:
        raise InvalidValueError(f"image encoding {encoding!r}; known: {', '.join(ENCODINGS)}")
    a = np.ascontiguousarray(pixels, dtype=np.uint8)
    if a.ndim != (3 if channels == 3 else 2) or (channels == 3 and a.shape[2] != 3):
        raise InvalidValueError(f"{encoding} needs {channels} channel(s), got shape {a.shape}")
    msg = Image()
    msg.height, msg.width = int(a.shape[0]), int(a.shape[1])
    msg.encoding, msg.is_bigendian = encoding, 0
    msg.step = int(a.shape[1] * channels)
    msg.data = a.tobytes()
    return msg


def image_pixels(msg: Any) -> npt.NDArray[np.uint8]:
    """The pixels of a sensor_msgs/Image: BGR (from bgr8 or rgb8) or grey (mono8)."""
    channels = ENCODINGS.get(str(msg.encoding))
    if channels is None:
        raise InvalidValueError(f"image encoding {msg.encoding!r}; known: {', '.join(ENCODINGS)}")
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    raw = np.frombuffer(bytes(msg.data), dtype=np.uint8)
    if step < w * channels or raw.size < h * step:
        raise InvalidValueError(
            f"image of {w}x{h} {msg.encoding} with step {step} has {raw.size} bytes"
        )
    rows = raw[: h * step].reshape(h, step)[:, : w * channels]
    if channels == 1:
        return rows.reshape(h, w).copy()
    pixels = rows.reshape(h, w, 3)
    return (pixels[:, :, ::-1] if msg.encoding == "rgb8" else pixels).copy()
