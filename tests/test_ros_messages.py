"""Marker poses in geometry_msgs/PoseArray round-trip to measured link angles (needs the ros extra)."""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

if importlib.util.find_spec("geometry_msgs") is None:
    pytest.skip("the ros extra is not installed (pip install -e '.[ros]')", allow_module_level=True)

from planhrc.model.articulated import ArticulatedObject, Link
from planhrc.model.orientations import OrientationSet
from planhrc.model.perception import quantize
from planhrc.model.pose import ObjectPose
from planhrc.ros.messages import (
    TABLE_FRAME,
    doc_of,
    image_msg,
    image_pixels,
    markers_of_pose,
    measured_angles,
    measured_base,
    quaternion_yaw,
    string_msg,
    yaw_quaternion,
)


def _close(a: float, b: float) -> bool:
    return abs((a - b + 180.0) % 360.0 - 180.0) < 1e-6


@given(st.floats(-720, 720, allow_nan=False))
def test_yaw_round_trips(deg: float) -> None:
    yaw = quaternion_yaw(yaw_quaternion(deg))
    assert yaw is not None and _close(yaw, deg)


@given(
    st.integers(1, 9),
    st.data(),
)
@settings(max_examples=60, deadline=None)
def test_pose_array_round_trips_link_angles(n: int, data: st.DataObject) -> None:
    obj = ArticulatedObject.chain(n, OrientationSet.uniform(8))
    angles = tuple(data.draw(st.floats(0, 359.999)) for _ in range(n))
    base = (data.draw(st.floats(-0.5, 0.5)), data.draw(st.floats(-0.5, 0.5)))
    seen = [data.draw(st.booleans()) for _ in range(n)]
    msg = markers_of_pose(ObjectPose(obj, base, angles), seen)
    assert msg.header.frame_id == TABLE_FRAME and len(msg.poses) == n
    back = measured_angles(obj, msg)
    for a, b, s in zip(angles, back, seen, strict=True):
        assert (b is None) if not s else (b is not None and _close(a, b))
    j1 = measured_base(obj, msg)  # where j1 is, from l1's marker
    assert (j1 is None) if not seen[0] else (j1 is not None and math.dist(j1, base) < 1e-6)


def test_marker_ids_index_the_array_and_positions_are_link_centres() -> None:
    o = OrientationSet.uniform(4)
    obj = ArticulatedObject((Link(marker_id=5), Link(marker_id=2)), o)
    pose = ObjectPose(obj, (0.1, 0.2), (90.0, 0.0))
    msg = markers_of_pose(pose)
    assert len(msg.poses) == 6
    assert quaternion_yaw(msg.poses[0].orientation) is None  # no link carries marker 0
    c5, c2 = pose.link_centres()
    assert math.isclose(msg.poses[5].position.x, c5[0]) and math.isclose(
        msg.poses[5].position.y, c5[1]
    )
    assert math.isclose(msg.poses[2].position.x, c2[0])
    p = quantize(obj, 0.0, measured_angles(obj, msg))
    assert p.configuration is not None and p.configuration.describe() == "absolute(90,0)"


def test_short_array_means_unseen() -> None:
    obj = ArticulatedObject.chain(3, OrientationSet.uniform(4))
    msg = markers_of_pose(ObjectPose(obj, (0.0, 0.0), (0.0, 90.0, 90.0)))
    msg.poses = msg.poses[:2]
    assert measured_angles(obj, msg)[2] is None


def test_json_in_string() -> None:
    doc = {"a": [1, None, "x"], "b": {"c": 2.5}}
    assert doc_of(string_msg(doc), "test") == doc


@given(
    st.integers(1, 12), st.integers(1, 12), st.sampled_from(["bgr8", "rgb8", "mono8"]), st.data()
)
@settings(max_examples=40, deadline=None)
def test_image_round_trips(h: int, w: int, encoding: str, data: st.DataObject) -> None:
    shape = (h, w) if encoding == "mono8" else (h, w, 3)
    seed = data.draw(st.integers(0, 2**32 - 1))
    pixels = np.random.default_rng(seed).integers(0, 256, shape, dtype=np.uint8)
    msg = image_msg(pixels, encoding)
    back = image_pixels(msg)
    if encoding == "rgb8":  # read back as BGR, what OpenCV expects
        back = back[:, :, ::-1]
    assert np.array_equal(back, pixels)


def test_image_rows_may_be_padded() -> None:
    pixels = np.arange(2 * 3, dtype=np.uint8).reshape(2, 3)
    msg = image_msg(pixels, "mono8")
    msg.step, msg.data = 4, bytes([0, 1, 2, 99, 3, 4, 5, 99])
    assert np.array_equal(image_pixels(msg), pixels)


def test_the_world_thread_ends_with_the_reason_an_unsound_world_gives() -> None:
    """The physics world stands still once unsound (``failure``): the world's thread stops at
    once with the reason, which then stops the run, instead of spinning on a frozen clock."""
    import threading

    from planhrc.model.configuration import Configuration, Frame, Goal
    from planhrc.ros.sim import run_world
    from planhrc.sim.world import World

    obj = ArticulatedObject.chain(3, OrientationSet.uniform(4))
    start = Configuration.from_angles(obj, Frame.RELATIVE, [0, 90, 0])
    world = World(ObjectPose.of(start), Goal.of(start), tick_s=0.1)
    world.failure = "MuJoCo warned of a bad inertia"
    assert run_world(world, None, threading.Event()) == "MuJoCo warned of a bad inertia"
    assert world.now() == 0.0
