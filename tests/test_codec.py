"""One JSON codec for the trace and ROS: decisions round-trip, and first-format traces still load."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

from planhrc.app.episode import build_episode
from planhrc.errors import InvalidValueError
from planhrc.execution import codec
from planhrc.execution.trace import DecisionKind, decode_trace, read_trace
from planhrc.ros import codec as ros_codec
from planhrc.sim.scenario import load_scenario

V1 = Path(__file__).parent / "fixtures" / "trace-v1-paper-fig17.jsonl"


def test_ros_and_the_trace_share_one_codec() -> None:
    assert ros_codec.configuration_doc is codec.configuration_doc
    assert ros_codec.perception_of is codec.perception_of
    assert ros_codec.decision_doc is codec.decision_doc


def test_a_trace_decodes_to_the_decisions_and_perceptions_it_recorded(tmp_path: Path) -> None:
    scenario = load_scenario("paper-fig16")
    stream = io.StringIO()
    episode = build_episode(scenario, stream=stream)
    episode.run()
    path = tmp_path / "trace.jsonl"
    path.write_text(stream.getvalue())
    perceptions, decisions = decode_trace(read_trace(path), scenario.task.object)
    assert len(decisions) == len(episode.trace.decisions) >= 3
    for got, want in zip(decisions, episode.trace.decisions, strict=True):
        assert (got.kind, got.reason, got.step, got.plan) == (
            want.kind,
            want.reason,
            want.step,
            want.plan,
        )
        assert (got.state, got.expected, got.source) == (want.state, want.expected, want.source)
        assert got.time == pytest.approx(want.time) and got.normative == want.normative
    assert [p.configuration for p in perceptions] == [
        p.configuration for p in episode.trace.perceptions
    ]
    assert [p.issues for p in perceptions] == [p.issues for p in episode.trace.perceptions]


def test_a_first_format_trace_still_loads() -> None:
    obj = load_scenario("paper-fig17").task.object
    events = read_trace(V1)
    assert any("angles" in (e.get("state") or {}) for e in events)  # really the old format
    perceptions, decisions = decode_trace(events, obj)
    assert decisions[0].kind is DecisionKind.PLAN
    assert decisions[0].state is not None and decisions[0].state.describe() == "absolute(0,270,180)"
    assert decisions[0].expected is not None and len(decisions[0].plan) == 4
    assert all(d.source is None for d in decisions)  # the first format did not say
    uncertain = [p for p in perceptions if not p.certain]
    assert uncertain and uncertain[0].configuration is None
    assert [i.link for i in uncertain[0].issues] == [2, 3]
    assert "36.0 deg from the nearest orientation" in uncertain[0].issues[0].reason


def test_a_first_format_angle_outside_o_is_refused() -> None:
    obj = load_scenario("paper-fig17").task.object
    with pytest.raises(InvalidValueError, match="none of O"):
        codec.configuration_of(obj, {"frame": "relative", "angles": [0.0, 45.0, 0.0]})
    with pytest.raises(InvalidValueError, match="'lK: reason'"):
        codec.perception_of(obj, {"t": 1.0, "state": None, "issues": ["hand over it"]})
