"""The object model: orientation sets, configurations, conversions, rotations, kinematics."""

from __future__ import annotations

import math
from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planhrc.errors import InvalidValueError, OrientationError, UnsupportedError
from planhrc.model.articulated import ArticulatedObject, Link
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.kinematics import forward_kinematics, joint_positions
from planhrc.model.orientations import JointLimits, JointRange, OrientationSet
from planhrc.model.pose import ObjectPose
from planhrc.model.rotation import (
    Direction,
    MotionModel,
    MovingSide,
    Rotation,
    apply_rotation,
    merge_rotations,
    replay,
)

from .strategies import configurations, objects


def test_uniform_orientations_are_a_ring_from_zero() -> None:
    o = OrientationSet.uniform(8)
    assert o.angles == tuple(Fraction(45 * i) for i in range(8))
    assert o.circular and o.is_uniform and o.is_group
    assert o.index(315) == 7 and o.index("-45") == 7


def test_explicit_angles_of_appendix_are_a_chain() -> None:
    o = OrientationSet.from_angles([45, 30])
    assert o.angles == (Fraction(30), Fraction(45)) and not o.circular
    assert not o.is_group and o.is_uniform


def test_non_integer_resolution_is_exact() -> None:
    o = OrientationSet.uniform(7)
    assert sum(o.resolution for _ in range(7)) == 360


@pytest.mark.parametrize("bad", [[], [10], [0, 0, 90], [0, 400]])
def test_bad_orientation_sets_are_refused(bad: list[int]) -> None:
    with pytest.raises(InvalidValueError):
        OrientationSet.from_angles(bad) if bad != [0, 400] else OrientationSet(
            (Fraction(0), Fraction(400)), circular=False
        )


def test_angle_outside_o_names_the_valid_values() -> None:
    with pytest.raises(OrientationError, match=r"angle 100 is not in .*0, 90, 180, 270"):
        OrientationSet.uniform(4).index(100)


def test_joint_limits_make_a_bounded_chain_through_zero() -> None:
    o = OrientationSet.uniform(12)
    rng = JointRange.of(o, JointLimits.parse("-90:90"))
    assert [int(o.angle(i)) for i in rng.positions] == [270, 300, 330, 0, 30, 60, 90]
    assert rng.step(rng.positions[-1], +1) is None and rng.step(rng.positions[0], -1) is None
    with pytest.raises(InvalidValueError, match="cover all of O"):
        JointRange.of(o, JointLimits.parse("0:330"))


def test_free_object_refuses_limits_on_j1() -> None:
    o = OrientationSet.uniform(4)
    with pytest.raises(InvalidValueError, match="anchored"):
        ArticulatedObject.chain(3, o, limits=[JointLimits.parse("0:90"), None, None])


def test_relative_angles_are_signed_differences() -> None:
    obj = ArticulatedObject.chain(4, OrientationSet.uniform(12))
    # The paper's example (eq. 22): θa = 45, 330, 30, 315 would need 15-degree steps; use 30s.
    a = Configuration.from_angles(obj, Frame.ABSOLUTE, [60, 330, 30, 300])
    r = a.to(Frame.RELATIVE)
    assert [int(x) for x in r.angles] == [60, 270, 60, 270]  # 330-60 = 270 (= -90), not |.|
    assert r.to(Frame.ABSOLUTE) == a


@given(st.data())
@settings(max_examples=80, deadline=None)
def test_conversions_round_trip(data: st.DataObject) -> None:
    obj = data.draw(objects(1, 12))
    c = data.draw(configurations(obj))
    assert c.to(Frame.ABSOLUTE).to(Frame.RELATIVE) == c
    a = c.to(Frame.ABSOLUTE)
    assert a.to(Frame.RELATIVE).to(Frame.ABSOLUTE) == a
    assert all(
        math.isclose(x, y) for x, y in zip(a.absolute_degrees(), c.absolute_degrees(), strict=True)
    )


def test_configuration_cannot_be_built_invalid() -> None:
    obj = ArticulatedObject.chain(
        3, OrientationSet.uniform(4), limits=[None, JointLimits.parse("0:90"), None]
    )
    with pytest.raises(InvalidValueError, match="needs 3 values"):
        Configuration(obj, Frame.RELATIVE, (0, 0))
    with pytest.raises(OrientationError, match="outside the joint's range"):
        Configuration.from_angles(obj, Frame.RELATIVE, [0, 180, 0])
    with pytest.raises(OrientationError, match="j2: angle 45"):
        Configuration.from_angles(obj, Frame.RELATIVE, [0, 45, 0])


def test_absolute_frame_needs_a_group() -> None:
    obj = ArticulatedObject.chain(2, OrientationSet.from_angles([30, 45, 60]))
    with pytest.raises(UnsupportedError, match="uniform orientation set"):
        Configuration.from_angles(obj, Frame.ABSOLUTE, [30, 45])


def test_downstream_rotation_shifts_links_after_the_joint() -> None:
    obj = ArticulatedObject.chain(4, OrientationSet.uniform(4))
    a = Configuration.from_angles(obj, Frame.ABSOLUTE, [0, 90, 90, 180])
    b = apply_rotation(a, Rotation(3, Direction.CLOCKWISE))
    assert [int(x) for x in b.angles] == [0, 90, 180, 270]
    assert b.to(Frame.RELATIVE).indices[2] == (a.to(Frame.RELATIVE).indices[2] + 1) % 4


def test_upstream_rotation_shifts_links_before_the_joint() -> None:
    obj = ArticulatedObject.chain(4, OrientationSet.uniform(4))
    a = Configuration.from_angles(obj, Frame.ABSOLUTE, [0, 90, 90, 180])
    b = apply_rotation(a, Rotation(3, Direction.CLOCKWISE, MovingSide.UPSTREAM))
    assert [int(x) for x in b.angles] == [90, 180, 90, 180]
    ra, rb = a.relative_indices(), b.relative_indices()
    assert (
        rb[0] == (ra[0] + 1) % 4 and rb[2] == (ra[2] - 1) % 4 and rb[1] == ra[1] and rb[3] == ra[3]
    )


def test_rotation_past_a_limit_is_refused() -> None:
    obj = ArticulatedObject.chain(
        2, OrientationSet.uniform(4), limits=[None, JointLimits.parse("0:90")]
    )
    c = Configuration.from_angles(obj, Frame.RELATIVE, [0, 90])
    with pytest.raises(InvalidValueError, match="past its limit"):
        apply_rotation(c, Rotation(2, Direction.CLOCKWISE))


def test_motion_model_of_free_and_anchored_objects() -> None:
    o = OrientationSet.uniform(4)
    free = MotionModel.for_object(ArticulatedObject.chain(3, o))
    anchored = MotionModel.for_object(ArticulatedObject.chain(3, o, anchored=True), upstream=True)
    assert free.downstream == {2, 3} and not free.upstream
    assert anchored.downstream == {1, 2, 3} and anchored.upstream == {2, 3}
    with pytest.raises(InvalidValueError):
        Rotation(1, Direction.CLOCKWISE, MovingSide.UPSTREAM)


def test_merge_consecutive_equal_steps() -> None:
    cw = Rotation(2, Direction.CLOCKWISE)
    acw = Rotation(2, Direction.ANTICLOCKWISE)
    assert merge_rotations([cw, cw, acw, cw]) == [(cw, 2), (acw, 1), (cw, 1)]


def test_forward_kinematics_of_the_wooden_object() -> None:
    obj = ArticulatedObject.chain(5, OrientationSet.uniform(4))
    straight = Configuration.from_angles(obj, Frame.RELATIVE, [0, 0, 0, 0, 0])
    pts = joint_positions(straight)
    assert pts[-1] == pytest.approx((5 * 0.155, 0.0))
    bent = Configuration.from_angles(obj, Frame.RELATIVE, [90, 270, 0, 0, 0])
    poses = forward_kinematics(bent)
    assert poses[0].end == pytest.approx((0.0, 0.155), abs=1e-12)
    assert poses[1].end == pytest.approx((0.155, 0.155), abs=1e-12)
    assert len(poses[0].corners) == 4


@given(st.data())
@settings(max_examples=60, deadline=None)
def test_continuous_pose_rotation_matches_the_discrete_physics(data: st.DataObject) -> None:
    obj = data.draw(objects(2, 8))
    c = data.draw(configurations(obj))
    k = data.draw(st.integers(2, obj.n))
    up = data.draw(st.booleans())
    rot = Rotation(
        k,
        data.draw(st.sampled_from(list(Direction))),
        MovingSide.UPSTREAM if up else MovingSide.DOWNSTREAM,
    )
    from planhrc.model.rotation import can_apply

    if not can_apply(c, rot):
        return
    after = apply_rotation(c, rot)
    step = float(obj.orientations.resolution) * rot.direction.sign
    pose = ObjectPose.of(c).rotated(k, step, upstream=up)
    want = after.absolute_degrees()
    assert all(
        abs(((x - y) + 180) % 360 - 180) < 1e-9 for x, y in zip(pose.angles, want, strict=True)
    )
    # The held link does not move in the table frame.
    held = k - 1 if not up else k
    before_pts, after_pts = ObjectPose.of(c).joints(), pose.joints()
    if held >= 1:
        assert after_pts[held - 1] == pytest.approx(before_pts[held - 1], abs=1e-9)
        assert after_pts[held] == pytest.approx(before_pts[held], abs=1e-9)


def test_goal_partial_and_describe() -> None:
    obj = ArticulatedObject.chain(3, OrientationSet.uniform(4))
    g = Goal.from_angles(obj, Frame.RELATIVE, ["*", 90, "*"])
    assert not g.is_full and g.describe() == "relative(*,90,*)"
    c = Configuration.from_angles(obj, Frame.RELATIVE, [180, 90, 0])
    assert g.satisfied_by(c)
    with pytest.raises(InvalidValueError, match="at least one"):
        Goal.from_angles(obj, Frame.RELATIVE, ["*", "*", "*"])


def test_replay_lists_every_state() -> None:
    obj = ArticulatedObject.chain(2, OrientationSet.uniform(4))
    c = Configuration.from_angles(obj, Frame.RELATIVE, [0, 0])
    states = replay(c, [Rotation(2, Direction.CLOCKWISE)] * 3)
    assert [s.indices for s in states] == [(0, 0), (0, 1), (0, 2), (0, 3)]


def test_link_validation() -> None:
    with pytest.raises(InvalidValueError):
        Link(length=0)


@given(
    st.sampled_from([3, 4, 6, 8, 12, 24, 36, 360]),
    st.floats(min_value=-1e4, max_value=1e4, allow_nan=False),
)
def test_nearest_on_a_ring_looks_at_two_values_and_finds_what_a_search_of_all_finds(
    m: int, value: float
) -> None:
    from planhrc.model.orientations import wrap180

    o = OrientationSet.uniform(m)
    distances = [abs(wrap180(value - float(a))) for a in o.angles]
    best = min(range(m), key=lambda i: (distances[i], i))  # the lowest index on a tie
    assert o.nearest(value) == (best, distances[best])
    for grid in (0, 1, m - 1):  # on a value of O exactly, and halfway between two
        on = float(o.angles[grid])
        assert o.nearest(on) == (grid, 0.0)
        half = on + 180.0 / m
        ds = [abs(wrap180(half - float(a))) for a in o.angles]
        assert o.nearest(half) == (min(range(m), key=lambda i: (ds[i], i)), min(ds))
