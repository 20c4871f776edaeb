"""The dashboard's parts without a browser: the monitor's pause gate and goal change, the trace's
sinks, the event bus, the controls' input checks, the guards, and trace loading for replay."""

from __future__ import annotations

import asyncio
import json
import threading
from pathlib import Path

import pytest

pytest.importorskip("starlette", reason="the dashboard extra (pip install planhrc[dashboard])")

from planhrc.app.episode import build_episode
from planhrc.dashboard.bus import EventBus, Frame
from planhrc.dashboard.control import Drag, OperatorControls, Refusal, parse_drag, parse_goal
from planhrc.dashboard.live import LiveOptions, LiveSession
from planhrc.dashboard.replay import TraceFile, TraceProblem, list_traces, load_trace
from planhrc.dashboard.security import inside, origin_allowed, token_matches
from planhrc.dashboard.serve import exposure_warning
from planhrc.execution.monitor import PAUSED
from planhrc.execution.trace import DecisionKind
from planhrc.model.articulated import DEFAULT_LENGTH
from planhrc.model.configuration import Frame as CFrame
from planhrc.model.configuration import Goal
from planhrc.sim.pacing import WallClockPacer
from planhrc.sim.scenario import Scenario, parse_scenario
from planhrc.sim.world import World

THREE = """
name: t
object: {links: 3, orientations: 4}
initial: [0, 90, 90]
goal: [0, 270, 0]
perception: {mode: simulated}
"""


def scenario(extra: str = "") -> Scenario:
    """A small scenario."""
    return parse_scenario(THREE + extra, "test.yaml")


class Gate:
    """A pause gate held for the first ``passes`` checks."""

    def __init__(self, passes: int) -> None:
        self.left = passes

    def paused(self) -> bool:
        """Held while checks are left."""
        self.left -= 1
        return self.left >= 0


def test_paused_monitor_starts_no_motion_then_goes_on() -> None:
    ep = build_episode(scenario())
    ep.monitor.gate = Gate(5)
    for _ in range(5):
        (d,) = ep.monitor.step()
        assert d.kind is DecisionKind.WAIT and d.reason == PAUSED
    assert ep.world.motions == 0 and ep.world.now() == pytest.approx(5 * ep.monitor.settings.wait_s)
    summary = ep.run()
    assert summary.reached and ep.world.motions > 0


def test_pause_waits_for_the_motion_in_progress() -> None:
    """The gate is read between motions: a pause asked during a motion lets it finish."""
    ep = build_episode(scenario())
    controls = OperatorControls()
    ep.monitor.gate = controls
    asked: list[float] = []

    class PauseDuringMotion:
        def act(self, world: World) -> None:
            if world.activity is not None and not asked:
                asked.append(world.now())
                controls.pause()

        def pending(self, world: World) -> bool:
            return False

    ep.world.humans.append(PauseDuringMotion())
    ep.monitor.step()  # plan
    ep.monitor.step()  # execute a1: paused half-way through
    assert asked and ep.trace.motions[-1].status.value == "succeeded"
    for _ in range(3):
        (d,) = ep.monitor.step()
        assert d.reason == PAUSED
    assert ep.world.motions == 1


def test_set_goal_plans_for_the_new_goal() -> None:
    ep = build_episode(scenario())
    assert ep.run().reached
    new = Goal.from_angles(ep.scenario.task.object, CFrame.RELATIVE, ["0", "90", "90"])
    ep.monitor.set_goal(new)
    ep.world.set_goal(new)
    (d,) = ep.monitor.step()
    assert d.kind is DecisionKind.PLAN and d.reason.startswith("a new goal")
    ep.run()
    config = ep.world.true_configuration()
    assert config is not None and new.satisfied_by(config)


def test_trace_sinks_get_every_event_in_order() -> None:
    ep = build_episode(scenario())
    seen: list[dict[str, object]] = []
    ep.trace.sinks.append(seen.append)
    ep.run()
    assert seen == ep.trace.events[1:]  # all but the episode event, added before the sink


def test_episode_event_describes_the_object() -> None:
    ep = build_episode(scenario())
    head = ep.trace.events[0]
    assert head["object"]["lengths"] == [DEFAULT_LENGTH] * 3
    assert head["object"]["orientations"] == [0.0, 90.0, 180.0, 270.0]
    assert head["goal_targets"] == {
        "frame": "relative",
        "targets": [0.0, 270.0, 0.0],
        "text": ep.scenario.task.goal.describe(),
    }


def test_stop_ends_an_episode_between_passes() -> None:
    ep = build_episode(scenario())
    calls = [0]

    def stop() -> bool:
        calls[0] += 1
        return calls[0] > 2

    summary = ep.run(stop=stop)
    assert summary.end_reason == "stopped" and len(ep.trace.decisions) == 2


def test_bus_numbers_events_and_replays_them_to_late_viewers() -> None:
    async def scenario_() -> list[int]:
        bus = EventBus(max_queue=4)
        bus.attach(asyncio.get_running_loop())
        for i in range(10):
            bus.publish({"event": "x", "i": i})
        got: list[int] = []

        async def viewer() -> None:
            async for frame in bus.stream(after=3):
                if frame.seq > 0:
                    got.append(frame.seq)
                if len(got) == 57:
                    return

        task = asyncio.create_task(viewer())
        await asyncio.sleep(0)

        def producer() -> None:  # from another thread, faster than the viewer's queue
            for i in range(50):
                bus.publish({"event": "y", "i": i})

        t = threading.Thread(target=producer)
        t.start()
        t.join()
        await asyncio.wait_for(task, 5)
        return got

    assert asyncio.run(scenario_()) == list(range(4, 61))


def test_bus_close_ends_streams_and_ticks_are_not_numbered() -> None:
    async def run() -> list[Frame]:
        bus = EventBus()
        bus.attach(asyncio.get_running_loop())
        bus.publish({"event": "a"})
        bus.tick({"t": 1.0})  # a viewer gets the history, then the latest tick
        frames: list[Frame] = []

        async def viewer() -> None:
            async for frame in bus.stream():
                frames.append(frame)
                if frame.seq == 0:
                    bus.close()

        await asyncio.wait_for(viewer(), 5)
        return frames

    frames = asyncio.run(run())
    assert [f.seq for f in frames] == [1, 0]
    assert frames[0].encode().startswith(b"id: 1\ndata: ")
    assert frames[1].encode().startswith(b"event: tick\n")


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("0,0,99", "99"),
        ("0,0", "3"),
        ("0,,90", "empty"),
        ("a,b,c", "a"),
    ],
)
def test_bad_goals_are_refused_with_the_cli_messages(text: str, fragment: str) -> None:
    obj = scenario().task.object
    out = parse_goal(obj, {"goal": text})
    assert isinstance(out, Refusal) and out.status == 400 and fragment in out.message


def test_goal_parsing_accepts_what_the_cli_accepts() -> None:
    obj = scenario().task.object
    out = parse_goal(obj, {"goal": "0,*,90", "frame": "absolute"})
    assert isinstance(out, Goal) and out.frame is CFrame.ABSOLUTE and out.targets[1] is None
    assert isinstance(parse_goal(obj, {"goal": 5}), Refusal)
    assert isinstance(parse_goal(obj, {"goal": "0,0,0", "frame": "polar"}), Refusal)
    assert isinstance(parse_goal(obj, ["0,0,0"]), Refusal)


@pytest.mark.parametrize(
    "body",
    [
        {"joint": 0, "degrees": 90},
        {"joint": 4, "degrees": 90},
        {"joint": True, "degrees": 90},
        {"joint": "2", "degrees": 90},
        {"joint": 2, "degrees": 0},
        {"joint": 2, "degrees": 1e-320},
        {"joint": 2, "degrees": 1e9},
        {"joint": 2, "degrees": float("nan")},
        {"joint": 2, "degrees": "90"},
        [2, 90],
    ],
)
def test_bad_drags_are_refused(body: object) -> None:
    assert isinstance(parse_drag(scenario().task.object, body), Refusal)


def test_a_drag_turns_the_joint_as_a_human_event() -> None:
    session = LiveSession(scenario(), options=LiveOptions(speed=float("inf")))
    drag = parse_drag(session.scenario.task.object, {"joint": 3, "degrees": -90})
    assert drag == Drag(3, -90.0)
    session.controls.drags.put(drag)
    before = session.world.pose.angles
    session.world.wait(session.world.tick_s)
    (event,) = session.world.events
    assert event.actor == "human (dashboard)" and event.what == "rotate j3 by -90.0 deg"
    assert session.world.pose.angles[:2] == before[:2]
    assert session.world.pose.angles[2] == pytest.approx((before[2] - 90) % 360)


def test_live_session_publishes_what_the_trace_records(tmp_path: Path) -> None:
    with (tmp_path / "trace.jsonl").open("w") as stream:
        session = LiveSession(
            scenario(),
            stream=stream,
            options=LiveOptions(speed=float("inf"), keep_monitoring=False),
        )
        session.start()
        summary = session.wait(60)
    assert summary is not None and summary.reached
    published = session.bus.events()
    recorded = [json.loads(line) for line in (tmp_path / "trace.jsonl").read_text().splitlines()]
    assert [{k: v for k, v in e.items() if k != "seq"} for e in published] == recorded
    assert [e["seq"] for e in published] == list(range(1, len(recorded) + 1))


def test_pacer_holds_simulated_time_to_the_wall_clock() -> None:
    wall = [100.0]
    slept: list[float] = []

    def sleep(s: float) -> None:
        slept.append(s)
        wall[0] += s

    world = World(build_episode(scenario()).world.pose, scenario().task.goal, tick_s=0.1)
    pacer = WallClockPacer(2.0, wall=lambda: wall[0], sleep=sleep)
    world.humans.append(pacer)
    world.wait(1.0)
    assert wall[0] == pytest.approx(100.0 + 0.45)  # 0.9 s of sim after the anchor tick, at 2x
    wall[0] += 10.0  # a long computation: no rush to make up for it
    world.wait(0.2)
    assert wall[0] == pytest.approx(110.45 + 0.05)


def test_token_and_origin_guards() -> None:
    assert token_matches("abc", "abc") and not token_matches("abc", "abd")
    assert not token_matches("abc", None) and not token_matches("abc", "")
    assert origin_allowed(None, "127.0.0.1:8765")
    assert origin_allowed("http://127.0.0.1:8765", "127.0.0.1:8765")
    assert not origin_allowed("http://evil.example", "127.0.0.1:8765")
    assert not origin_allowed("http://127.0.0.1:9999", "127.0.0.1:8765")
    assert exposure_warning("127.0.0.1") is None and exposure_warning("::1") is None
    warning = exposure_warning("192.0.2.7")
    assert warning is not None and "192.0.2.7" in warning


def test_paths_stay_inside_the_replay_folder(tmp_path: Path) -> None:
    root = tmp_path / "traces"
    (root / "sub").mkdir(parents=True)
    (root / "sub" / "a.jsonl").write_text('{"event": "episode"}\n')
    (tmp_path / "secret.jsonl").write_text('{"event": "episode"}\n')
    (root / "link.jsonl").symlink_to(tmp_path / "secret.jsonl")
    assert inside(root, "sub/a.jsonl") == (root / "sub" / "a.jsonl").resolve()
    for name in [
        "../secret.jsonl",
        str(tmp_path / "secret.jsonl"),
        "link.jsonl",
        "sub/../../secret.jsonl",
        "",
        "sub",
        "a\x00.jsonl",
    ]:
        assert inside(root, name) is None, name
    assert list_traces(root) == ["sub/a.jsonl"]
    assert isinstance(load_trace(root, "sub/a.jsonl"), TraceFile)
    refused = load_trace(root, "../secret.jsonl")
    assert isinstance(refused, TraceProblem) and refused.status == 404
    assert isinstance(load_trace(root, "../../etc/passwd"), TraceProblem)
    (root / "bad.jsonl").write_text('{"event": "episode"}\nnot json\n')
    bad = load_trace(root, "bad.jsonl")
    assert isinstance(bad, TraceProblem) and "line 2" in bad.message
