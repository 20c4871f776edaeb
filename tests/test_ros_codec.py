"""The JSON documents of the ROS interface round-trip exactly; the loopback settings are as claimed."""

from __future__ import annotations

import dataclasses
import socket
import xml.etree.ElementTree as ET

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planhrc.errors import InvalidValueError
from planhrc.execution.robot import (
    Arm,
    Behaviour,
    BehaviourRecord,
    MotionOutcome,
    MotionStatus,
    command_for,
)
from planhrc.knowledge.state import state_of
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.orientations import OrientationSet
from planhrc.model.perception import quantize
from planhrc.model.pose import ObjectPose
from planhrc.model.rotation import Direction, MovingSide, Rotation
from planhrc.model.task import Formulation
from planhrc.ros import codec
from planhrc.ros.dispatch import Dispatch, Feedback, FeedbackStatus
from planhrc.ros.network import (
    LOOPBACK,
    PROFILE_XML,
    DiscoveryRange,
    NetworkSettings,
    configure,
    off_loopback,
    process_sockets,
)
from tests.strategies import configurations, objects

FIG16 = ArticulatedObject.chain(3, OrientationSet.uniform(4))


def _wire(doc: codec.Document) -> codec.Document:
    return codec.loads(codec.dumps(doc), "test")


@given(st.data())
@settings(max_examples=60, deadline=None)
def test_configuration_round_trips(data: st.DataObject) -> None:
    obj = data.draw(objects(1, 8, 12))
    config = data.draw(configurations(obj))
    if data.draw(st.booleans()) and obj.orientations.is_group:
        config = config.to(Frame.ABSOLUTE)
    assert codec.configuration_of(obj, _wire(codec.configuration_doc(config))) == config


def test_configuration_from_degrees_only() -> None:
    doc = {"frame": "relative", "degrees": [0, 90.0, 270]}
    assert codec.configuration_of(FIG16, doc).indices == (0, 1, 3)


@given(st.data())
@settings(max_examples=40, deadline=None)
def test_goal_round_trips_as_document_and_text(data: st.DataObject) -> None:
    obj = data.draw(objects(1, 6, 12))
    target = data.draw(configurations(obj))
    keep = data.draw(st.lists(st.booleans(), min_size=obj.n, max_size=obj.n))
    keep[-1] = True
    goal = Goal(
        obj,
        Frame.RELATIVE,
        tuple(v if k else None for v, k in zip(target.indices, keep, strict=True)),
    )
    assert codec.goal_of(obj, _wire(codec.goal_doc(goal))) == goal
    if obj.orientations.resolution.denominator == 1:  # describe() rounds to 2 decimals
        assert codec.parse_goal(obj, goal.describe()) == goal


@pytest.mark.parametrize("text", ["0,0,0", "relative(0,0)", "sideways(0,0,0)", "relative(0,45,0)"])
def test_bad_goal_text_names_the_problem(text: str) -> None:
    with pytest.raises(InvalidValueError):
        codec.parse_goal(FIG16, text)


@given(st.data())
@settings(max_examples=40, deadline=None)
def test_state_and_perception_round_trip(data: st.DataObject) -> None:
    obj = data.draw(objects(1, 6, 8))
    config = data.draw(configurations(obj))
    state = state_of(config, Formulation.RELATIVE)
    assert codec.state_of_doc(_wire({"s": codec.state_doc(state)})["s"]) == state
    measured = list(config.absolute_degrees())
    hidden = data.draw(st.lists(st.booleans(), min_size=obj.n, max_size=obj.n))
    readings = [None if h else a for a, h in zip(measured, hidden, strict=True)]
    p = quantize(obj, 12.5, readings)
    assert codec.perception_of(obj, _wire(codec.perception_doc(p))) == p
    located = dataclasses.replace(p, base=(0.25, -0.125))
    assert codec.perception_of(obj, _wire(codec.perception_doc(located))) == located


@pytest.mark.parametrize("moving", list(MovingSide))
def test_motion_dispatch_and_feedback_round_trip(moving: MovingSide) -> None:
    before = Configuration.from_angles(FIG16, Frame.RELATIVE, [0, 90, 90])
    command = command_for(before, Rotation(2, Direction.ANTICLOCKWISE, moving), 1, 0)
    d = Dispatch.rotate(7, 2, command, 6.5, 100.0)
    back = Dispatch.of(_wire(d.doc()))
    assert back == Dispatch(7, 2, "rotate", codec.command_doc(command), 6.5, 100.0)
    assert back.command() == command
    rec = BehaviourRecord(Behaviour.GRASP_HOLD, Arm.LEFT, 1, 0.0, 2.0, False, "grasp failed")
    outcome = MotionOutcome(command, MotionStatus.FAILED, 0, 0.0, (rec,), 0.0, 2.5, "grasp failed")
    fb = Feedback.of_outcome(d, outcome)
    assert fb.status is FeedbackStatus.FAILED and fb.doc()["code"] == 10
    wired = Feedback.of(_wire(fb.doc()))
    assert wired == fb and wired.outcome(command, 3.0) == outcome


def test_a_dispatch_carries_the_pose_the_motion_was_decided_on() -> None:
    """Baxter in physics grasps the links where they were perceived: the dispatch carries that
    pose (off-grid angles and base kept); a driver reads it given the object."""
    before = Configuration.from_angles(FIG16, Frame.RELATIVE, [0, 90, 90])
    seen = ObjectPose(FIG16, (-0.21, -0.05), (359.1, 89.2, 181.0))
    command = command_for(before, Rotation(2, Direction.ANTICLOCKWISE), 1, 0, seen)
    back = Dispatch.of(_wire(Dispatch.rotate(3, 1, command, 0.0, 0.0).doc()))
    assert back.command(FIG16) == command
    assert back.command().seen is None  # without the object, the motion alone
    bad = dict(back.parameters, seen={"base": [0.0], "angles": [0.0, 0.0, 0.0]})
    with pytest.raises(InvalidValueError, match="unreadable seen pose"):
        dataclasses.replace(back, parameters=bad).command(FIG16)


def test_feedback_statuses_are_rosplans() -> None:
    codes = {s.value: s.code for s in FeedbackStatus}
    assert codes == {
        "action precondition false": 0,
        "action enabled": 1,
        "action achieved": 2,
        "action failed": 10,
    }
    with pytest.raises(InvalidValueError, match="unknown status"):
        Feedback.of({"action_id": 1, "status": "done"})
    with pytest.raises(InvalidValueError, match="unknown action"):
        Dispatch.of({"action_id": 1, "name": "fly"})


def test_profile_restricts_fast_dds_to_loopback() -> None:
    ns = {"d": "http://www.eprosima.com"}
    root = ET.fromstring(PROFILE_XML)
    transport = root.find(".//d:transport_descriptor", ns)
    assert transport is not None
    assert transport.findtext("d:type", namespaces=ns) == "UDPv4"
    assert [a.text for a in transport.findall("d:interfaceWhiteList/d:address", ns)] == [LOOPBACK]
    assert root.findtext(".//d:useBuiltinTransports", namespaces=ns) == "false"
    addresses = {a.text for a in root.findall(".//d:locator/d:udpv4/d:address", ns)}
    assert addresses == {LOOPBACK}


def test_configure_sets_the_environment_before_rclpy() -> None:
    env: dict[str, str] = {"ROS_STATIC_PEERS": "10.0.0.9"}
    configure(env, NetworkSettings(42, DiscoveryRange.SYSTEM_DEFAULT))
    assert env["ROS_DOMAIN_ID"] == "42"
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    assert "ROS_STATIC_PEERS" not in env
    with open(env["FASTDDS_DEFAULT_PROFILES_FILE"], encoding="utf-8") as f:
        assert f.read() == PROFILE_XML
    with pytest.raises(InvalidValueError, match=r"0\.\.232"):
        NetworkSettings(300)


def test_socket_inspection_sees_wildcard_and_loopback_binds() -> None:
    import os

    with (
        socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as lo,
        socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as wild,
    ):
        lo.bind((LOOPBACK, 0))
        wild.bind(("0.0.0.0", 0))
        found = {s.local: s for s in process_sockets(os.getpid())}
        assert found[lo.getsockname()].loopback
        bad = off_loopback(found.values())
        assert ("0.0.0.0", wild.getsockname()[1]) in {s.local for s in bad}


def test_the_core_and_the_ros_cli_never_load_rclpy() -> None:
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from planhrc.cli.main import main\n"
        "import planhrc.sim.episode, planhrc.planning.service, planhrc.knowledge.base\n"
        "import planhrc.ros.codec, planhrc.ros.dispatch, planhrc.ros.proxies, planhrc.ros.loop\n"
        "assert main(['ros', 'topics']) == 0\n"
        "assert not [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'std_msgs')], 'ROS loaded'\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert "/planhrc/action_dispatch" in out.stdout and "std_srvs/srv/Trigger" in out.stdout


def test_ros_run_without_the_extra_is_one_clear_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import importlib.util

    from planhrc.cli.main import main

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "rclpy" else real(name, *a)
    )
    assert main(["ros", "run"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install 'planhrc[ros]'" in err
