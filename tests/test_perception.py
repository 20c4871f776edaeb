"""Perception on the project's own rendered frames: ground truth, noise, occlusion, filtering."""

from __future__ import annotations

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2", reason="perception needs the camera extra (opencv)")

from planhrc.model.articulated import ArticulatedObject, Link  # noqa: E402
from planhrc.model.configuration import Configuration, Frame  # noqa: E402
from planhrc.model.orientations import OrientationSet  # noqa: E402
from planhrc.model.perception import LinkIssue, Perception  # noqa: E402
from planhrc.model.pose import ObjectPose  # noqa: E402
from planhrc.perception.analysis import SceneReader  # noqa: E402
from planhrc.perception.bench import bench_object, random_pose, self_overlapping  # noqa: E402
from planhrc.perception.camera import CameraPerceiver  # noqa: E402
from planhrc.perception.convention import Homography, marker_axis, marker_corners  # noqa: E402
from planhrc.perception.filtering import TemporalFilter  # noqa: E402
from planhrc.perception.render import Camera, Hand, Imaging, Scene, render  # noqa: E402

O8 = OrientationSet.uniform(8)
PAPER = ArticulatedObject.chain(5, O8)


def centred(pose: ObjectPose) -> ObjectPose:
    """The pose moved so that its bounding box is centred on the table."""
    pts = np.array(pose.joints())
    mid = -(pts.min(axis=0) + pts.max(axis=0)) / 2
    return ObjectPose(pose.object, (float(mid[0]), float(mid[1])), pose.angles)


def error(a: float | None, b: float) -> float:
    assert a is not None
    return abs((a - b + 180.0) % 360.0 - 180.0)


def test_marker_convention_axis_round_trip() -> None:
    for angle in (0.0, 33.3, 90.0, 181.0, 359.0):
        a, spread = marker_axis(marker_corners((0.1, -0.2), angle, 0.025))
        assert error(a, angle) < 1e-9 and spread < 1e-9


def test_homography_maps_both_ways() -> None:
    h = Homography.overhead((0.2, 0.1), 800.0, (1280, 720))
    pts = np.array([[0.0, 0.0], [0.3, -0.2]])
    assert np.allclose(h.to_table(h.to_image(pts)), pts)
    assert np.allclose(h.to_image([[0.2, 0.1]]), [[639.5, 359.5]])


@pytest.mark.parametrize("seed", range(6))
def test_clean_frames_every_link_within_one_degree(seed: int) -> None:
    rng = np.random.default_rng(seed)
    pose = random_pose(PAPER, rng)
    frame = render(Scene(pose), Camera.framing(pose, margin=0.1), rng=rng)
    reading = SceneReader(PAPER).read(frame.image, 0.0, frame.homography)
    p = reading.perception
    assert p.certain, p.describe()
    for measured, truth in zip(p.measured, pose.angles, strict=True):
        assert error(measured, truth) < 1.0
    truth_config = tuple(O8.nearest(a)[0] for a in pose.angles)
    assert p.configuration is not None and p.configuration.indices == truth_config
    assert p.base is not None and np.hypot(*np.subtract(p.base, pose.base)) < 0.002  # j1 seen


def test_whole_table_view_calibrates_from_corner_markers() -> None:
    config = Configuration.from_angles(PAPER, Frame.RELATIVE, [0, 45, 45, 315, 90])
    pose = centred(ObjectPose.of(config))
    frame = render(Scene(pose), Camera.overhead((0.0, 0.0), 1.7))
    reading = SceneReader(PAPER).read(frame.image)  # no homography given: the corners
    assert reading.homography is not None
    assert np.allclose(
        reading.homography.to_image([[0.3, 0.2]]), frame.homography.to_image([[0.3, 0.2]]), atol=0.5
    )
    assert reading.perception.configuration == config.to(Frame.ABSOLUTE)
    assert reading.perception.configuration.to(Frame.RELATIVE) == config


def test_tilted_camera_perspective_is_undone_by_calibration() -> None:
    config = Configuration.from_angles(PAPER, Frame.ABSOLUTE, [90, 135, 180, 135, 90])
    pose = centred(ObjectPose.of(config))
    view = np.array([[-0.85, -0.5], [0.85, -0.5], [0.85, 0.5], [-0.85, 0.5]])
    frame = render(Scene(pose), Camera.tilted(view, keystone=0.12))
    p = SceneReader(PAPER).read(frame.image).perception
    assert p.configuration == config, p.describe()
    assert max(error(m, t) for m, t in zip(p.measured, pose.angles, strict=True)) < 1.0


def test_noisy_blurred_unevenly_lit_frames_still_read() -> None:
    rng = np.random.default_rng(11)
    reader = SceneReader(PAPER)
    for _ in range(3):
        pose = random_pose(PAPER, rng)
        frame = render(
            Scene(pose), Camera.framing(pose, 0.1), imaging=Imaging(6.0, 0.8, 0.4), rng=rng
        )
        p = reader.read(frame.image, 0.0, frame.homography).perception
        assert p.certain, p.describe()
        assert max(error(m, t) for m, t in zip(p.measured, pose.angles, strict=True)) < 2.0


def test_very_noisy_frames_are_uncertain_not_wrong() -> None:
    rng = np.random.default_rng(5)
    reader = SceneReader(PAPER)
    for _ in range(3):
        pose = random_pose(PAPER, rng)
        frame = render(Scene(pose), Camera.framing(pose, 0.1), imaging=Imaging(60.0, 2.5), rng=rng)
        p = reader.read(frame.image, 0.0, frame.homography).perception
        truth = tuple(O8.nearest(a)[0] for a in pose.angles)
        assert p.configuration is None or p.configuration.indices == truth
        if not p.certain:
            assert all(i.link >= 1 for i in p.issues)


def test_hand_over_a_marker_makes_that_link_uncertain() -> None:
    config = Configuration.from_angles(PAPER, Frame.RELATIVE, [0, 45, 45, 315, 90])
    pose = ObjectPose.of(config)
    c = pose.link_centres()[2]
    frame = render(Scene(pose, Hand(c, 0.0)), Camera.framing(pose, 0.1))
    assert frame.visibility[2] < 0.5 and min(frame.visibility[:2]) == 1.0
    p = SceneReader(PAPER).read(frame.image, 1.5, frame.homography).perception
    assert not p.certain and p.configuration is None and p.time == 1.5
    assert [i.link for i in p.issues] == [3]
    assert "marker 2 not visible" in p.issues[0].reason
    assert p.measured[2] is None and p.measured[0] is not None


def test_reading_outside_tolerance_is_reported() -> None:
    pose = ObjectPose(PAPER, (0.0, 0.0), (0.0, 45.0, 112.0, 45.0, 0.0))  # l3 is 22° from O
    frame = render(Scene(pose), Camera.framing(pose, 0.1))
    p = SceneReader(PAPER, tolerance_deg=10.0).read(frame.image, 0.0, frame.homography).perception
    assert p.configuration is None
    assert [i.link for i in p.issues] == [3] and "tolerance" in p.issues[0].reason


def test_marker_of_the_wrong_size_is_not_trusted() -> None:
    pose = ObjectPose.of(Configuration.from_angles(PAPER, Frame.ABSOLUTE, [0, 45, 90, 45, 0]))
    frame = render(Scene(pose), Camera.framing(pose, 0.1))
    wide = ArticulatedObject(tuple(Link(0.155, 0.06, k) for k in range(5)), O8)
    p = SceneReader(wide).read(frame.image, 0.0, frame.homography).perception
    assert p.configuration is None and len(p.issues) == 5
    assert all("expected 5.1 cm" in i.reason for i in p.issues)


def test_twenty_links_in_frame() -> None:
    obj = bench_object(20)
    rng = np.random.default_rng(2)
    pose = random_pose(obj, rng)
    assert not self_overlapping(pose)
    frame = render(Scene(pose), Camera.framing(pose, 0.1), rng=rng)
    p = SceneReader(obj).read(frame.image, 0.0, frame.homography).perception
    seen = [m for m in p.measured if m is not None]
    assert len(seen) >= 19
    assert p.configuration is None or p.configuration.indices == tuple(
        obj.orientations.nearest(a)[0] for a in pose.angles
    )


def _certain(t: float, config: Configuration) -> Perception:
    return Perception(t, config, tuple(float(a) for a in config.absolute_degrees()))


def test_temporal_filter_needs_k_agreeing_frames() -> None:
    a = Configuration.from_angles(PAPER, Frame.ABSOLUTE, [0, 45, 90, 45, 0])
    b = Configuration.from_angles(PAPER, Frame.ABSOLUTE, [0, 45, 135, 45, 0])
    f = TemporalFilter(3)
    assert not f.push(_certain(0, a)).certain
    assert not f.push(_certain(1, a)).certain
    assert f.push(_certain(2, a)).configuration == a
    changed = f.push(_certain(3, b))
    assert not changed.certain and [i.link for i in changed.issues] == [3]
    hidden = Perception(4, None, (None,) * 5, (LinkIssue(2, "marker 1 not visible"),))
    assert f.push(hidden) is hidden
    f.push(_certain(5, b))
    assert not f.push(_certain(6, b)).certain  # the hidden frame is still in the window
    assert f.push(_certain(7, b)).configuration == b


def test_camera_perceiver_follows_the_simulated_scene() -> None:
    config = Configuration.from_angles(PAPER, Frame.RELATIVE, [0, 45, 45, 315, 90])
    pose = ObjectPose.of(config, base=(0.1, -0.05))
    state = {"scene": Scene(pose)}
    perceiver = CameraPerceiver.simulated(PAPER, lambda: state["scene"], seed=1)
    p = perceiver.perceive(2.0)
    assert p.certain and p.time == 2.0
    assert p.configuration is not None and p.configuration.to(Frame.RELATIVE) == config
    state["scene"] = Scene(pose, Hand(pose.link_centres()[4], 90.0))
    assert [i.link for i in perceiver.perceive(3.0).issues] == [5]
    turned = pose.rotated(3, 45.0)
    poses = iter([turned, pose, turned])
    flicker = CameraPerceiver.simulated(PAPER, lambda: next(poses), seed=2)
    p = flicker.perceive(4.0)
    assert not p.certain and {i.link for i in p.issues} == {3, 4, 5}


def test_a_link_between_two_values_of_a_fine_o_is_uncertain_not_snapped() -> None:
    # O of 24 values is 15 deg apart: a tolerance of 10 deg would accept a link stopped at 7.4 deg
    # as 0 with certainty. The reader keeps the tolerance under half a gap (safe_tolerance).
    obj = ArticulatedObject.chain(3, OrientationSet.uniform(24))
    pose = ObjectPose(obj, (0.0, 0.0), (0.0, 7.4, 0.0))
    frame = render(Scene(pose), Camera.framing(pose, 0.1))
    p = SceneReader(obj, tolerance_deg=10.0).read(frame.image, 0.0, frame.homography).perception
    assert p.configuration is None and not p.certain
    assert [i.link for i in p.issues] == [2] and "tolerance" in p.issues[0].reason
