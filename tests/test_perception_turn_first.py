"""The first frame after a motion: the markers that moved are looked for where a turn put them
before any fit, every marker is fitted once, and nothing unconfirmed is ever accepted."""

from __future__ import annotations

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2", reason="perception needs the camera extra (opencv)")

from planhrc.model.articulated import ArticulatedObject  # noqa: E402
from planhrc.model.configuration import Configuration, Frame  # noqa: E402
from planhrc.model.orientations import OrientationSet  # noqa: E402
from planhrc.model.pose import ObjectPose  # noqa: E402
from planhrc.perception import analysis  # noqa: E402
from planhrc.perception.analysis import SceneReader  # noqa: E402
from planhrc.perception.camera import CAMERA_LIKE  # noqa: E402
from planhrc.perception.detect import Reading  # noqa: E402
from planhrc.perception.render import Camera, Hand, RenderedFrame, Scene, render  # noqa: E402
from planhrc.perception.tracking import held, predict  # noqa: E402

O12 = OrientationSet.uniform(12)
LONG = ArticulatedObject.chain(20, O12, length=0.05, width=0.03)
BEFORE = [0, 30, 0, 330, 0, 30, 0, 330, 0, 30, 0, 330, 0, 30, 0, 330, 0, 30, 0, 330]


def _case(
    after: list[int], hand_on: int | None = None, seed: int = 0
) -> tuple[SceneReader, Reading, RenderedFrame, Camera, ObjectPose]:
    """A 20-link chain read once, then rendered again (fresh noise) in the ``after`` pose."""
    rng = np.random.default_rng(seed)
    before = ObjectPose.of(Configuration.from_angles(LONG, Frame.RELATIVE, BEFORE))
    absolute = np.cumsum(after) % 360.0
    pose = ObjectPose(LONG, before.base, tuple(float(a) for a in absolute))
    camera = Camera.framing(before, margin=0.3)
    reader = SceneReader(LONG)
    first = reader.read(
        render(Scene(before), camera, imaging=CAMERA_LIKE, rng=rng).image, 0.0, camera.homography
    )
    assert first.perception.certain
    hand = None if hand_on is None else Hand(pose.link_centres()[hand_on], 0.0)
    frame = render(Scene(pose, hand), camera, imaging=CAMERA_LIKE, rng=rng)
    return reader, first, frame, camera, pose


def _turn(joint: int, degrees: int) -> list[int]:
    after = list(BEFORE)
    after[joint - 1] = (after[joint - 1] + degrees) % 360
    return after


def _count_tracks(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    calls: list[int] = []
    original = analysis.track

    def counted(image: object, predicted: list[object], dictionary: str) -> object:
        calls.append(len(predicted))
        return original(image, predicted, dictionary)  # type: ignore[arg-type]

    monkeypatch.setattr(analysis, "track", counted)
    return calls


@pytest.mark.parametrize(("joint", "degrees"), [(18, 30), (3, -30), (16, 60)])
def test_a_turned_frame_is_fitted_once_and_reads_as_the_whole_frame(
    joint: int, degrees: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    reader, first, frame, camera, _ = _case(_turn(joint, degrees))
    calls = _count_tracks(monkeypatch)
    followed = reader.read(frame.image, 1.0, camera.homography, near=first)
    assert calls == [20]  # every marker fitted once, the turned ones where the turn put them
    whole = reader.read(frame.image, 1.0, camera.homography)
    assert followed.tracked and followed.perception.certain and not whole.tracked
    assert followed.perception.configuration == whole.perception.configuration
    truth = Configuration.from_angles(LONG, Frame.RELATIVE, _turn(joint, degrees))
    assert followed.perception.configuration == truth.to(followed.perception.configuration.frame)
    for a, b in zip(followed.perception.measured, whole.perception.measured, strict=True):
        assert a is not None and b is not None
        assert abs((a - b + 180.0) % 360.0 - 180.0) < 0.3


def test_the_quick_look_tells_the_markers_that_stayed_from_those_that_moved() -> None:
    _, first, frame, camera, _ = _case(_turn(12, 30))
    guess = predict(list(first.markers), first.homography, camera.homography)
    stayed = held(frame.image, guess, "DICT_4X4_50")
    by_id = {m.marker_id: bool(s) for m, s in zip(guess, stayed, strict=True)}
    assert all(by_id[link.marker_id] for link in LONG.links[:11])  # l1..l11 did not move
    assert not any(by_id[link.marker_id] for link in LONG.links[11:])  # l12..l20 turned


def test_a_wrong_guess_falls_back_and_reads_the_truth(monkeypatch: pytest.MonkeyPatch) -> None:
    # the robot turned j17 and the human j19 too: l17..l20 moved, but not as one turn of j17
    after = _turn(17, 30)
    after[18] = (after[18] + 30) % 360
    reader, first, frame, camera, _ = _case(after)
    calls = _count_tracks(monkeypatch)
    reading = reader.read(frame.image, 1.0, camera.homography, near=first)
    assert len(calls) > 1  # the turn of j17 left l19, l20 unconfirmed: it looked further
    p = reading.perception
    assert p.certain and p.configuration is not None
    truth = Configuration.from_angles(LONG, Frame.RELATIVE, after)
    assert p.configuration == truth.to(p.configuration.frame)


def test_a_turn_that_is_no_step_of_o_is_not_guessed() -> None:
    after = _turn(15, 15)  # 15 degrees: between two values of O
    reader, first, frame, camera, pose = _case(after)
    p = reader.read(frame.image, 1.0, camera.homography, near=first).perception
    assert p.configuration is None  # read where it is: off O, so uncertain, never snapped
    assert any("from the nearest orientation" in i.reason for i in p.issues)
    for seen, truth in zip(p.measured, pose.angles, strict=True):
        assert seen is not None and abs((seen - truth + 180.0) % 360.0 - 180.0) < 1.0


def test_a_covered_marker_on_the_turned_side_stays_uncertain() -> None:
    reader, first, frame, camera, _ = _case(_turn(10, 30), hand_on=14)
    p = reader.read(frame.image, 1.0, camera.homography, near=first).perception
    assert not p.certain and p.configuration is None
    marker = LONG.links[14].marker_id
    assert any(i.link == 15 and f"marker {marker} not visible" in i.reason for i in p.issues)
    assert p.measured[14] is None
