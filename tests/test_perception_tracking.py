"""Markers followed from the frame before: the same readings, and never a missing marker guessed."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest

cv2 = pytest.importorskip("cv2", reason="perception needs the camera extra (opencv)")

from planhrc.model.articulated import ArticulatedObject  # noqa: E402
from planhrc.model.configuration import Configuration, Frame  # noqa: E402
from planhrc.model.orientations import OrientationSet  # noqa: E402
from planhrc.model.pose import ObjectPose  # noqa: E402
from planhrc.perception import tracking  # noqa: E402
from planhrc.perception.analysis import SceneReader  # noqa: E402
from planhrc.perception.bench import random_pose  # noqa: E402
from planhrc.perception.camera import CAMERA_LIKE, CameraPerceiver  # noqa: E402
from planhrc.perception.corners import fit_corners, refine_corners  # noqa: E402
from planhrc.perception.detect import MarkerObservation  # noqa: E402
from planhrc.perception.render import Camera, Hand, Scene, render  # noqa: E402
from planhrc.perception.sources import Frame as ImageFrame  # noqa: E402
from planhrc.perception.tracking import predict, track  # noqa: E402

O8 = OrientationSet.uniform(8)
PAPER = ArticulatedObject.chain(5, O8)


def _error(a: float | None, b: float) -> float:
    assert a is not None
    return abs((a - b + 180.0) % 360.0 - 180.0)


@pytest.mark.parametrize("seed", range(5))
def test_a_followed_frame_reads_as_the_whole_frame_does(seed: int) -> None:
    rng = np.random.default_rng(seed)
    pose = random_pose(PAPER, rng)
    if seed == 4:  # the whole table in view, the homography calibrated from its corners
        pts = np.array(pose.joints())
        pose = ObjectPose(PAPER, tuple(-(pts.min(axis=0) + pts.max(axis=0)) / 2), pose.angles)
        camera, given = Camera.overhead((0.0, 0.0), 1.7), None
    else:
        camera = Camera.framing(pose, margin=0.1)
        given = camera.homography
    reader = SceneReader(PAPER)
    first = reader.read(render(Scene(pose), camera, imaging=CAMERA_LIKE, rng=rng).image, 0, given)
    assert first.perception.certain and not first.tracked
    frame = render(Scene(pose), camera, imaging=CAMERA_LIKE, rng=rng)
    followed = reader.read(frame.image, 1.0, given, near=first)
    whole = reader.read(frame.image, 1.0, given)
    assert followed.tracked and not whole.tracked
    assert followed.perception.configuration == whole.perception.configuration
    for a, b, truth in zip(
        followed.perception.measured, whole.perception.measured, pose.angles, strict=True
    ):
        assert _error(a, truth) < 1.0 and _error(b, truth) < 1.0
        assert b is not None and _error(a, b) < 0.3


def test_a_moved_link_is_found_again_and_read_where_it_is_now() -> None:
    before = ObjectPose.of(Configuration.from_angles(PAPER, Frame.RELATIVE, [0, 45, 45, 315, 90]))
    after = ObjectPose.of(Configuration.from_angles(PAPER, Frame.RELATIVE, [0, 45, 90, 315, 90]))
    camera = Camera.framing(before, margin=0.2)
    reader = SceneReader(PAPER)
    first = reader.read(render(Scene(before), camera).image, 0.0, camera.homography)
    frame = render(Scene(after), camera)
    p = reader.read(frame.image, 1.0, camera.homography, near=first).perception
    assert p.certain and p.configuration == Configuration.from_angles(
        PAPER, Frame.RELATIVE, [0, 45, 90, 315, 90]
    ).to(p.configuration.frame)
    assert max(_error(m, t) for m, t in zip(p.measured, after.angles, strict=True)) < 1.0


def test_a_covered_marker_is_missing_not_remembered() -> None:
    pose = ObjectPose.of(Configuration.from_angles(PAPER, Frame.RELATIVE, [0, 45, 45, 315, 90]))
    camera = Camera.framing(pose, margin=0.1)
    reader = SceneReader(PAPER)
    first = reader.read(render(Scene(pose), camera).image, 0.0, camera.homography)
    assert first.perception.certain
    covered = render(Scene(pose, Hand(pose.link_centres()[2], 0.0)), camera)
    reading = reader.read(covered.image, 1.0, camera.homography, near=first)
    p = reading.perception
    assert not reading.tracked  # the whole frame was read, and it lacks the marker too
    assert not p.certain and [i.link for i in p.issues] == [3]
    assert "marker 2 not visible" in p.issues[0].reason and p.measured[2] is None


def test_the_code_must_be_the_markers_own() -> None:
    pose = ObjectPose.of(Configuration.from_angles(PAPER, Frame.RELATIVE, [0, 45, 45, 315, 90]))
    camera = Camera.framing(pose, margin=0.1)
    frame = render(Scene(pose), camera)
    read = SceneReader(PAPER).read(frame.image, 0.0, camera.homography).markers
    seen = [m for m in read if m.marker_id < 5]
    assert {m.marker_id for m in track(frame.image, seen, "DICT_4X4_50")} == {0, 1, 2, 3, 4}
    swapped = [MarkerObservation((m.marker_id + 1) % 5, m.corners) for m in seen]
    assert track(frame.image, swapped, "DICT_4X4_50") == []  # right place, wrong code
    turned = [MarkerObservation(m.marker_id, np.roll(m.corners, 1, axis=0)) for m in seen]
    assert track(frame.image, turned, "DICT_4X4_50") == []  # a quarter turn reads another code
    blank = np.full_like(frame.image, 200)
    assert track(blank, seen, "DICT_4X4_50") == []


def test_prediction_follows_a_reframing_camera_through_the_table() -> None:
    pose = ObjectPose.of(Configuration.from_angles(PAPER, Frame.RELATIVE, [0, 45, 45, 315, 90]))
    a, b = Camera.framing(pose, margin=0.1), Camera.framing(pose, margin=0.3)
    seen = SceneReader(PAPER).read(render(Scene(pose), a).image, 0.0, a.homography).markers
    moved = predict(seen, a.homography, b.homography)
    found = SceneReader(PAPER).read(render(Scene(pose), b).image, 0.0, b.homography).markers
    by_id = {m.marker_id: m.corners for m in found}
    assert max(np.abs(m.corners - by_id[m.marker_id]).max() for m in moved) < 0.5
    assert predict(seen, a.homography, a.homography) == list(seen)


def test_fit_reports_the_markers_it_could_not_fit() -> None:
    pose = ObjectPose.of(Configuration.from_angles(PAPER, Frame.RELATIVE, [0, 45, 45, 315, 90]))
    camera = Camera.framing(pose, margin=0.1)
    frame = render(Scene(pose), camera)
    grey = cv2.cvtColor(frame.image, cv2.COLOR_BGR2GRAY)
    seen = SceneReader(PAPER).read(frame.image, 0.0, camera.homography).markers
    quads = np.stack([m.corners for m in seen if m.marker_id < 5])
    far = quads.copy()
    far[0] += 200.0  # nowhere near a marker
    _, ok = fit_corners(grey, far, 6)
    assert not ok[0] and ok[1:].all()
    assert np.array_equal(refine_corners(grey, far, 6)[0], far[0])  # the old contract holds


class _Frames:
    """The same scene every grab, with fresh noise; optionally a second copy of one marker."""

    def __init__(self, pose: ObjectPose, copy_from: int | None = None) -> None:
        self.pose, self.camera = pose, Camera.framing(pose, margin=0.15)
        self.rng = np.random.default_rng(3)
        self.copy_from = copy_from

    def grab(self) -> ImageFrame:
        frame = render(Scene(self.pose), self.camera, imaging=CAMERA_LIKE, rng=self.rng)
        image = frame.image.copy()
        if self.copy_from is not None:  # paste the marker's patch into an empty corner
            c = self.camera.homography.to_image([self.pose.link_centres()[self.copy_from]])[0]
            x, y, r = int(c[0]), int(c[1]), 28
            image[8 : 8 + 2 * r, 8 : 8 + 2 * r] = frame.image[y - r : y + r, x - r : x + r]
        return ImageFrame(image, frame.homography)


def test_the_perceiver_reads_a_whole_frame_every_so_often() -> None:
    pose = ObjectPose.of(Configuration.from_angles(PAPER, Frame.RELATIVE, [0, 45, 45, 315, 90]))
    perceiver = CameraPerceiver(PAPER, _Frames(pose), full_every=4)
    whole = []
    original = perceiver.reader.read

    def spy(*args: object, **kwargs: object) -> object:
        reading = original(*args, **kwargs)  # type: ignore[arg-type]
        whole.append(not reading.tracked)
        return reading

    following = perceiver.reader.follow

    def spy_follow(*args: object, **kwargs: object) -> object:
        readings = following(*args, **kwargs)  # type: ignore[arg-type]
        whole.extend(not r.tracked for r in readings)
        return readings

    perceiver.reader.read = spy  # type: ignore[method-assign]
    perceiver.reader.follow = spy_follow  # type: ignore[method-assign]
    for t in range(4):
        assert perceiver.perceive(float(t)).certain
    assert whole == [True, False, False, False] * 3  # 4 bursts of 3 frames


def test_a_second_copy_of_a_marker_is_noticed_by_the_next_whole_frame() -> None:
    pose = ObjectPose.of(Configuration.from_angles(PAPER, Frame.RELATIVE, [0, 45, 45, 315, 90]))
    frames = _Frames(pose)
    perceiver = CameraPerceiver(PAPER, frames, full_every=6)
    assert perceiver.perceive(0.0).certain
    frames.copy_from = 1  # marker 1 now shows twice; the followed frames look only at l2's
    results = [perceiver.perceive(float(t)) for t in range(1, 3)]
    assert not all(p.certain for p in results)
    worst = next(p for p in results if not p.certain)
    assert any("marker 1 seen 2 times" in i.reason for i in worst.issues), worst.describe()


def test_tracking_can_be_switched_off() -> None:
    pose = ObjectPose.of(Configuration.from_angles(PAPER, Frame.RELATIVE, [0, 45, 45, 315, 90]))
    perceiver = CameraPerceiver(PAPER, _Frames(pose), track=False)
    for t in range(2):
        assert perceiver.perceive(float(t)).certain
        assert perceiver.last is not None and not perceiver.last.tracked
    with pytest.raises(ValueError, match="full_every"):
        CameraPerceiver(PAPER, _Frames(pose), full_every=0)


def test_the_batched_marker_measure_is_the_single_one() -> None:
    from planhrc.perception.convention import marker_axes, marker_axis, marker_size

    rng = np.random.default_rng(1)
    quads = np.stack(
        [
            marker_corners_jittered(rng, float(a))
            for a in rng.uniform(0, 360, 12)  # any angle, slightly distorted
        ]
    )
    angles, spreads, sides = marker_axes(quads)
    for k, q in enumerate(quads):
        a, s = marker_axis(q)
        assert angles[k] == pytest.approx(a, abs=1e-9) and spreads[k] == pytest.approx(s, abs=1e-9)
        assert sides[k] == pytest.approx(marker_size(q), abs=1e-12)


def marker_corners_jittered(rng: np.random.Generator, angle: float) -> np.ndarray:  # type: ignore[type-arg]
    from planhrc.perception.convention import marker_corners

    return marker_corners((0.1, 0.2), angle, 0.03) + rng.normal(0, 0.0005, (4, 2))


def _turn_case(after: list[float]) -> tuple[SceneReader, object, object, Camera]:
    before = ObjectPose.of(Configuration.from_angles(PAPER, Frame.RELATIVE, [0, 45, 45, 315, 90]))
    absolute = np.cumsum(after) % 360.0  # relative degrees to each link's absolute angle
    pose = ObjectPose(PAPER, before.base, tuple(float(a) for a in absolute))
    camera = Camera.framing(before, margin=0.25)
    reader = SceneReader(PAPER)
    first = reader.read(render(Scene(before), camera).image, 0.0, camera.homography)
    assert first.perception.certain
    return reader, first, render(Scene(pose), camera), camera


@pytest.mark.parametrize(
    "after",
    [
        [0, 45, 90, 315, 90],  # j3 turned +45: l3..l5 moved together (a downstream rotation)
        [0, 45, 45, 225, 90],  # j4 turned -90 (two steps merged)
        [0, 90, 45, 315, 90],  # j2 turned +45: l2..l5 moved
    ],
)
def test_links_turned_about_one_joint_are_found_where_the_turn_puts_them(
    after: list[int], monkeypatch: pytest.MonkeyPatch
) -> None:
    reader, first, frame, camera = _turn_case(after)

    def refuse(*args: object) -> None:
        raise AssertionError("no search of the frame should be needed")

    monkeypatch.setattr(reader.detector, "locate", refuse)
    monkeypatch.setattr(reader.detector, "detect", refuse)
    reading = reader.read(frame.image, 1.0, camera.homography, near=first)  # type: ignore[arg-type]
    assert reading.tracked and reading.perception.certain
    want = Configuration.from_angles(PAPER, Frame.RELATIVE, after)
    assert reading.perception.configuration == want.to(Frame.ABSOLUTE)


def test_other_changes_are_searched_for_not_guessed() -> None:
    from planhrc.perception.tracking import turned

    for after in ([0, 45, 45, 330, 90], [0, 90, 45, 315, 135]):  # 15° off O; two joints turned
        reader, first, frame, camera = _turn_case(after)
        found = {m.marker_id for m in track(frame.image, first.markers, "DICT_4X4_50")}  # type: ignore[attr-defined]
        lost = {k for k in range(1, 6) if k - 1 not in found}
        assert lost
        got = turned(frame.image, PAPER, first, camera.homography, lost, "DICT_4X4_50")  # type: ignore[arg-type]
        whole = {m.marker_id: m.corners for m in reader.read(frame.image).markers}  # type: ignore[attr-defined]
        if after[3] == 330:
            assert got == []  # 15° is no step of O: nothing is where a turn would put it
        else:
            assert {m.marker_id for m in got} == {1, 2, 3}  # l2..l4 turned with j2; l5 did not
        for m in got:  # whatever is returned was found where it is
            assert np.abs(m.corners - whole[m.marker_id]).max() < 0.5
        p = reader.read(frame.image, 1.0, camera.homography, near=first).perception  # type: ignore[arg-type]
        assert p.configuration is None or p.configuration.indices == tuple(
            O8.nearest(a)[0] for a in np.cumsum(after) % 360.0
        )


def test_the_loop_waits_when_a_followed_marker_is_covered() -> None:
    from planhrc.app.episode import build_episode
    from planhrc.execution.trace import DecisionKind
    from planhrc.perception.render import Hand
    from planhrc.sim.scenario import parse_scenario

    text = (
        "object: {links: 3, orientations: 4}\ninitial: [0, 90, 90]\ngoal: [0, 0, 0]\n"
        "perception: {mode: camera}\n"
    )
    episode = build_episode(parse_scenario(text, "t.yaml"))
    monitor, world = episode.monitor, episode.world
    perceiver = monitor.perceiver
    assert isinstance(perceiver, CameraPerceiver)
    first = monitor.step()
    assert first[-1].kind is DecisionKind.PLAN and perceiver.last is not None
    assert perceiver.last.tracked  # the burst's last frame followed the first
    frames = perceiver.frames
    frames.scene = lambda: Scene(world.pose, Hand(world.pose.link_centres()[1], 0.0))  # type: ignore[attr-defined]
    (d,) = monitor.step()
    assert d.kind is DecisionKind.WAIT and "perception uncertain" in d.reason
    assert "marker 1 not visible" in d.reason


@pytest.mark.parametrize("links", [5, 12])
def test_a_bgr_frame_and_its_grey_copy_give_the_same_corners(links: int) -> None:
    from planhrc.perception.detect import to_grey

    obj = ArticulatedObject.chain(links, OrientationSet.uniform(12), length=0.06, width=0.03)
    rng = np.random.default_rng(links)
    pose = random_pose(obj, rng)
    camera = Camera.framing(pose, margin=0.1)
    first = render(Scene(pose), camera, imaging=CAMERA_LIKE, rng=rng)
    near = SceneReader(obj).read(first.image, 0, camera.homography)
    assert near.perception.certain
    image = render(Scene(pose), camera, imaging=CAMERA_LIKE, rng=rng).image
    ids = {link.marker_id for link in obj.links}
    seen = [m for m in near.markers if m.marker_id in ids]
    quads = np.stack([m.corners for m in seen])
    bgr, grey = fit_corners(image, quads), fit_corners(to_grey(image), quads)
    assert np.array_equal(bgr[0], grey[0]) and np.array_equal(bgr[1], grey[1])
    assert bgr[1].all()
    found = track(image, seen, "DICT_4X4_50")  # fitted on the BGR frame, code checked there
    assert [m.marker_id for m in found] == [m.marker_id for m in seen]
    for m, k in zip(found, range(len(seen)), strict=True):
        assert np.array_equal(m.corners, grey[0][k])


def test_the_kernels_read_opencvs_grey_for_every_colour_and_interpolate_it() -> None:
    from planhrc.perception.detect import to_grey
    from planhrc.perception.kernels import sample

    v = np.arange(256, dtype=np.uint8)  # every BGR colour once: 4096 × 4096 pixels
    b, g, r = np.meshgrid(v, v, v, indexing="ij")
    image = np.stack([b, g, r], -1).reshape(4096, 4096, 3)
    grey = to_grey(image)
    ys, xs = np.mgrid[0:4096, 0:4096]
    assert np.array_equal(sample(image, xs, ys), grey.astype(np.float64))
    # between pixels: bilinear on that grey image, edge pixels replicated outside it
    rng = np.random.default_rng(0)
    px, py = rng.uniform(-3, 4099, 5000), rng.uniform(-3, 4099, 5000)
    cx, cy = np.clip(px, 0, 4095), np.clip(py, 0, 4095)
    x0, y0 = np.floor(cx).astype(int), np.floor(cy).astype(int)
    x1, y1 = np.minimum(x0 + 1, 4095), np.minimum(y0 + 1, 4095)
    fx, fy = cx - x0, cy - y0
    f = grey.astype(np.float64)
    top = f[y0, x0] * (1 - fx) + f[y0, x1] * fx
    bottom = f[y1, x0] * (1 - fx) + f[y1, x1] * fx
    expected = top * (1 - fy) + bottom * fy
    assert np.allclose(sample(image, px, py), expected, atol=1e-9)
    assert np.allclose(sample(grey, px, py), expected, atol=1e-9)


def test_a_burst_followed_in_one_pass_reads_as_each_frame_followed_alone() -> None:
    pose = ObjectPose.of(Configuration.from_angles(PAPER, Frame.RELATIVE, [0, 45, 45, 315, 90]))
    frames = _Frames(pose)
    reader = SceneReader(PAPER)
    first = frames.grab()
    near = reader.read(first.image, 0.0, first.homography)
    burst = [frames.grab() for _ in range(3)]
    together = reader.follow([f.image for f in burst], 1.0, [f.homography for f in burst], near)
    assert len(together) == 3
    for frame, reading in zip(burst, together, strict=True):
        alone = reader.read(frame.image, 1.0, frame.homography, near)
        assert reading.tracked and alone.tracked
        # the frames' regions are stacked together for one remap: a coordinate moves by at
        # most 1/2048 px in float32 there, so the fits agree to far below the noise (~0.1 deg)
        assert reading.perception.configuration == alone.perception.configuration
        assert reading.perception.measured == pytest.approx(alone.perception.measured, abs=0.01)
        assert [m.marker_id for m in reading.markers] == [m.marker_id for m in alone.markers]
        for a, b in zip(reading.markers, alone.markers, strict=True):
            assert np.allclose(a.corners, b.corners, atol=0.02)  # fitted on its own frame


def test_following_a_burst_stops_at_the_first_frame_where_a_marker_moved() -> None:
    turned = Configuration.from_angles(PAPER, Frame.RELATIVE, [0, 45, 90, 315, 90])
    before = ObjectPose.of(Configuration.from_angles(PAPER, Frame.RELATIVE, [0, 45, 45, 315, 90]))
    after = ObjectPose.of(turned)
    camera = Camera.framing(before, margin=0.15)
    rng = np.random.default_rng(7)
    reader = SceneReader(PAPER)

    def shot(pose: ObjectPose) -> np.ndarray:
        return render(Scene(pose), camera, imaging=CAMERA_LIKE, rng=rng).image

    near = reader.read(shot(before), 0.0, camera.homography)
    images = [shot(before), shot(after), shot(before)]
    followed = reader.follow(images, 1.0, [camera.homography] * 3, near)
    assert len(followed) == 1 and followed[0].perception.certain  # l3..l5 turned in frame 2
    assert reader.follow([], 1.0, [], near) == []
    perceiver = CameraPerceiver(PAPER, _Frames(after))
    perceiver.last = near  # a reading from before the turn: never followed into the new frames
    result = perceiver.perceive(1.0)
    assert result.certain and result.configuration is not None
    assert result.configuration.to(Frame.RELATIVE) == turned


def test_reading_frames_never_compiles_a_kernel_that_warm_did_not() -> None:
    # a new argument type would compile a kernel again (seconds) inside a decision
    from planhrc.perception import kernels

    kernels.warm()
    compiled = {k: list(k.signatures) for k in (kernels.fit_edges, kernels.read_codes)}
    obj = ArticulatedObject.chain(6, OrientationSet.uniform(12), length=0.06, width=0.03)
    rng = np.random.default_rng(3)
    pose = random_pose(obj, rng)
    camera = Camera.framing(pose, margin=0.1)
    reader = SceneReader(obj)
    frames = [render(Scene(pose), camera, imaging=CAMERA_LIKE, rng=rng).image for _ in range(3)]
    whole = reader.read(frames[0], 0, camera.homography)  # ArUco, then the fit on grey
    near = reader.read(frames[1], 0, camera.homography, near=whole)  # followed, on BGR
    reader.follow([frames[2], frames[2][::-1, ::-1]], 0, [camera.homography] * 2, near)
    assert whole.perception.certain and near.tracked
    assert {k: list(k.signatures) for k in compiled} == compiled
    assert all(len(s) == 1 for s in compiled.values())


def test_warm_says_on_stderr_when_it_compiles_and_nothing_when_it_loads(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import time

    from planhrc.perception import kernels

    monkeypatch.setattr(kernels, "COMPILING_NOTICE_S", 0.05)
    monkeypatch.setattr(kernels, "_exercise", lambda: time.sleep(0.5))  # a slow compilation
    kernels.warm.__wrapped__()
    assert "compiling the camera kernels" in capsys.readouterr().err
    monkeypatch.setattr(kernels, "_exercise", lambda: None)  # loaded from the cache
    kernels.warm.__wrapped__()
    time.sleep(0.1)
    assert capsys.readouterr().err == ""


def test_the_kernels_read_no_pixel_for_points_without_one() -> None:
    from planhrc.perception import kernels

    image = np.full((30, 40, 3), 200, np.uint8)
    nan, inf = float("nan"), float("inf")
    values = kernels.sample(image, [nan, 1.0, inf, -inf, 1e300], [1.0, nan, 2.0, -inf, -1e300])
    assert values.tolist() == [0.0, 0.0, 200.0, 200.0, 200.0]  # NaN: 0; far away: the edge
    quads = np.array(
        [
            [[nan, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]],
            [[0.0, 0.0], [inf, 0.0], [10.0, 10.0], [0.0, 10.0]],
            [[0.0, 0.0], [1e300, 0.0], [1e300, 1e300], [0.0, 1e300]],
            [[0.0, 0.0], [30.0, 0.0], [0.0, 0.0], [0.0, 30.0]],  # a triangle: degenerate
            [[-500.0, -500.0], [-470.0, -500.0], [-470.0, -470.0], [-500.0, -470.0]],
        ]
    )
    fitted, ok = kernels.fit(image, quads, 6)
    assert not ok.any() and fitted.shape == (5, 4, 2)
    printed = np.zeros((5, 6, 6), bool)
    unit = _cell_points_for_test()
    assert not kernels.codes(image, quads, printed, unit, 3, 25.0).any()


def _cell_points_for_test() -> npt.NDArray[np.float64]:
    from planhrc.perception.tracking import _SPOTS, _cell_points

    return np.ascontiguousarray(_cell_points(6, _SPOTS, 4))


def test_a_read_only_frame_compiles_no_new_kernel() -> None:
    from planhrc.perception import kernels

    kernels.warm()
    compiled = {k: list(k.signatures) for k in (kernels.fit_edges, kernels.read_codes)}
    image = np.zeros((200, 200, 3), np.uint8)
    image[60:140, 60:140] = 255
    image.setflags(write=False)  # a frame cached and shared, or np.frombuffer's
    square = np.array([[[60.0, 60], [140, 60], [140, 140], [60, 140]]])
    fit_corners(image, square)
    tracking._code_matches(image, square, tracking.marker_codes("DICT_4X4_50", (3,)))
    assert {k: list(k.signatures) for k in compiled} == compiled


def test_the_code_check_of_a_quad_through_its_horizon_reads_no_code() -> None:
    # a non-convex quad (a failed fit can give one) whose square-to-quad map has z = 0 at a spot
    quad = np.array([[[30.0, 34], [30, 18], [26, 10], [58, 90]]])
    codes = tracking.marker_codes("DICT_4X4_50", (3,))
    image = np.full((100, 100, 3), 128, np.uint8)
    assert not tracking._code_matches(image, quad, codes)[0]  # no ZeroDivisionError


@pytest.mark.parametrize("shape", [(0, 64, 3), (48, 0, 3), (0, 0)])
def test_an_image_without_pixels_fits_nothing_and_reads_no_code(shape: tuple[int, ...]) -> None:
    image = np.zeros(shape, np.uint8)
    square = np.array([[[10.0, 10], [30, 10], [30, 30], [10, 30]]])
    fitted, ok = fit_corners(image, square)
    assert not ok.any() and np.array_equal(fitted, square)
    assert not tracking._code_matches(image, square, tracking.marker_codes("DICT_4X4_50", (3,)))[0]


def test_the_kernels_work_where_no_cache_can_be_written() -> None:
    # a read-only install without a writable user cache: numba refuses cache=True at import
    code = (
        "import numba.core.caching as caching\n"
        "def refuse(self):\n"
        "    raise OSError('read-only')\n"
        "caching._CacheLocator.ensure_cache_path = refuse\n"
        "import numpy as np\n"
        "from planhrc.perception import kernels\n"
        "kernels.warm()\n"
        "assert kernels.loaded()\n"
        "print(kernels.sample(np.full((4, 4), 7, np.uint8), [1.5], [2.5])[0])\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-500:]
    assert run.stdout.strip() == "7.0"


#: Inputs of every kernel whose answers must not depend on whether it runs compiled or as Python:
#: points and quads without a pixel (NaN, infinite, huge, degenerate, off the image), a quad
#: through its horizon, and the markers of a rendered frame (BGR and grey).
KERNEL_CASES = """
import json, sys
import numpy as np
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.orientations import OrientationSet
from planhrc.perception import kernels, tracking
from planhrc.perception.detect import MarkerDetector
from planhrc.perception.bench import random_pose
from planhrc.perception.camera import CAMERA_LIKE
from planhrc.perception.render import Camera, Scene, render
if sys.argv[1] == "compiled":
    kernels.warm()
assert kernels.loaded() == (sys.argv[1] == "compiled")
nan, inf = float("nan"), float("inf")
out = []
flat = np.full((30, 40, 3), 200, np.uint8)
out.append(kernels.sample(flat, [nan, 1.0, inf, -inf, 1e300, 3.3], [1.0, nan, 2.0, -inf, -1e300, 7.7]).tolist())
odd = np.array([
    [[nan, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]],
    [[0.0, 0.0], [inf, 0.0], [10.0, 10.0], [0.0, 10.0]],
    [[0.0, 0.0], [1e300, 0.0], [1e300, 1e300], [0.0, 1e300]],
    [[0.0, 0.0], [30.0, 0.0], [0.0, 0.0], [0.0, 30.0]],
    [[-500.0, -500.0], [-470.0, -500.0], [-470.0, -470.0], [-500.0, -470.0]],
    [[30.0, 34], [30, 18], [26, 10], [58, 90]],
])
unit = np.ascontiguousarray(tracking._cell_points(6, tracking._SPOTS, 4))
for image in (flat, np.full((100, 100, 3), 128, np.uint8)):
    fitted, ok = kernels.fit(image, odd, 6)
    out.append([np.nan_to_num(fitted, nan=-1.0).tolist(), ok.tolist()])  # NaN != NaN
    out.append(kernels.codes(image, odd, np.zeros((6, 6, 6), bool), unit, 3, 25.0).tolist())
obj = ArticulatedObject.chain(6, OrientationSet.uniform(12), length=0.06, width=0.03)
rng = np.random.default_rng(5)
pose = random_pose(obj, rng)
frame = render(Scene(pose), Camera.framing(pose, margin=0.1), imaging=CAMERA_LIKE, rng=rng).image
seen = MarkerDetector("DICT_4X4_50").detect(frame)
quads = np.stack([m.corners for m in seen]).astype(np.float64)
printed = tracking.marker_codes("DICT_4X4_50", tuple(m.marker_id for m in seen))
for image in (frame, np.ascontiguousarray(frame[..., 1])):
    fitted, ok = kernels.fit(image, quads, 6)
    out.append([fitted.tolist(), ok.tolist()])
    out.append(kernels.codes(image, quads, printed, unit, 3, 25.0).tolist())
print(json.dumps(out))
"""


def test_the_kernels_answer_the_same_run_as_python_or_compiled() -> None:
    """One source, two ways to run it: as Python (one image from the command line) and compiled
    (every loop): the same numbers, bit for bit, also where there is no pixel to read."""
    root = Path(__file__).parent.parent
    runs = {}
    for mode in ("python", "compiled"):
        argv = [sys.executable, "-c", KERNEL_CASES, mode]
        runs[mode] = subprocess.run(argv, capture_output=True, text=True, timeout=300, cwd=root)
    for mode, run in runs.items():
        said = [x for x in run.stderr.splitlines() if not x.startswith("planhrc: compiling")]
        assert run.returncode == 0 and not said, (mode, run.stderr[-800:])  # no warning either
    python, compiled = (json.loads(runs[m].stdout) for m in ("python", "compiled"))
    assert python == compiled
    assert any(ok for _, ok in python[-4::2])  # the rendered markers did fit


def test_camera_missing_names_the_module_of_the_camera_extra_that_is_missing(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import importlib.util

    from planhrc.perception import CAMERA_MODULES, camera_missing

    assert camera_missing() is None and CAMERA_MODULES == ("cv2", "numba")
    real = importlib.util.find_spec

    def without(name: str) -> object:
        return None if name == "numba" else real(name)

    monkeypatch.setattr(importlib.util, "find_spec", without)
    assert camera_missing() == "numba"  # OpenCV alone (a ROS python3-opencv) is not enough
