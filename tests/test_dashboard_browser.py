"""The dashboard as an operator uses it: Debian's Chromium driven by Playwright (no browser
download) against a live simulated run on loopback; screenshots are kept as test artefacts."""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("starlette", reason="the dashboard extra (pip install planhrc[dashboard])")
pytest.importorskip("cv2", reason="the camera extra: the run perceives through rendered images")

from planhrc.dashboard.backend import LiveBackend
from planhrc.dashboard.live import LiveOptions, LiveSession
from planhrc.dashboard.serve import DashboardServer
from planhrc.dashboard.server import DashboardConfig
from planhrc.sim.scenario import parse_scenario

sync_api = pytest.importorskip("playwright.sync_api", reason="playwright (the dev extra)")
CHROMIUM = Path("/usr/bin/chromium")
if not CHROMIUM.exists():
    pytest.skip(
        "Debian's chromium is not installed (scripts/system-deps.sh)", allow_module_level=True
    )

SCENARIO = """
name: browser
description: four links, camera perception, no scripted human
object: {links: 4, orientations: 8}
initial: [0, 45, 315, 90]
goal: [0, 0, 90, 270]
perception: {mode: camera}
"""
TOKEN = "browser-test-token-abcdef"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]
ARTEFACTS = Path(os.environ.get("PLANHRC_ARTIFACTS", "test-artifacts")) / "dashboard"


@dataclass
class Cell:
    """The live run, its server, the browser and the page an operator has open."""

    session: LiveSession
    server: DashboardServer
    url: str
    root: Path
    stream: Any
    browser: Any
    page: Any
    requests: list[str] = field(default_factory=list)

    def shot(self, name: str, page: Any = None) -> Path:
        """Save a screenshot artefact."""
        ARTEFACTS.mkdir(parents=True, exist_ok=True)
        path = ARTEFACTS / f"{name}.png"
        (page or self.page).screenshot(path=str(path))
        return path


def ready(page: Any, extra: str = "") -> None:
    """Wait until the page's script has started (evaluated outside the page's CSP)."""
    until(
        lambda: page.evaluate(f"Boolean(window.planhrc && window.planhrc.ready{extra})"),
        30,
        "the page",
    )


def until(check: Callable[[], Any], timeout: float = 60.0, what: str = "condition") -> Any:
    """Poll until ``check()`` is truthy; its value."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = check()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


@pytest.fixture(scope="module")
def cell(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Cell]:
    root = tmp_path_factory.mktemp("run")
    stream = (root / "trace.jsonl").open("w")
    session = LiveSession(
        parse_scenario(SCENARIO, "browser.yaml"), stream=stream, options=LiveOptions(speed=6)
    )
    server = DashboardServer(DashboardConfig(TOKEN, LiveBackend(session), root), port=0)
    url = server.start_in_thread()
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        c = Cell(session, server, url, root, stream, browser, page)
        page.on("request", lambda r: c.requests.append(r.url))
        session.start()
        page.goto(url)
        ready(page)
        yield c
        browser.close()
    session.stop()
    server.stop()
    stream.close()


def drawn(page: Any) -> list[float]:
    """θa of every link as the page draws it."""
    angles: list[float] = page.eval_on_selector_all(
        "#scene svg g.object polygon.link", "els => els.map(e => Number(e.dataset.angle))"
    )
    return angles


def off(a: float, b: float) -> float:
    """Circular distance in degrees."""
    return abs((a - b + 180) % 360 - 180)


def log_kinds(page: Any) -> list[str]:
    """The kinds in the decision log, newest first."""
    kinds: list[str] = page.eval_on_selector_all("#log li", "els => els.map(e => e.dataset.kind)")
    return kinds


def test_page_loads_and_draws_the_object(cell: Cell) -> None:
    page = cell.page
    until(lambda: len(drawn(page)) == 4, what="four links drawn")
    assert page.inner_text("#mode") == "live" and page.inner_text("#access") == "control"
    assert page.locator("#scene svg g.goal polygon.ghost").count() == 4
    assert page.locator("#scene svg g.marker").count() == 4
    until(
        lambda: page.evaluate("document.getElementById('camera').naturalWidth") > 0,
        what="a camera frame",
    )
    cell.shot("live")
    assert cell.requests and all(u.startswith(cell.url.split("#")[0]) for u in cell.requests), (
        cell.requests
    )


def test_decision_log_grows(cell: Cell) -> None:
    page = cell.page

    def logged() -> int:
        """Decisions and events in the log (identical repeats fold into one line ×N)."""
        total: int = page.evaluate("window.planhrc.state.log.reduce((a, e) => a + e.count, 0)")
        return total

    def lines() -> int:
        return int(page.locator("#log li").count())

    until(lambda: lines() >= 2, what="two log entries")
    first, shown = logged(), page.inner_text("#counters")
    until(lambda: logged() > first, what="the log to grow")
    # the counters follow decisions; the log also holds events, so it may grow first
    until(lambda: page.inner_text("#counters") != shown, what="the counters to change")
    assert "plan" in log_kinds(cell.page) and "execute" in log_kinds(cell.page)
    assert page.evaluate("window.planhrc.lost") == 0


def test_pause_stops_the_robot_and_the_drawing_matches_the_simulator(cell: Cell) -> None:
    page, s = cell.page, cell.session
    o = [float(a) for a in s.scenario.task.object.orientations.angles]
    for round_ in range(3):
        page.click("#pause")
        until(
            lambda: (
                s.world.activity is None
                and s.episode.trace.decisions[-1].reason.startswith("paused")
            ),
            what="the robot to hold",
        )
        until(lambda: page.inner_text("#status") == "paused", what="the page to show the pause")
        motions, pose = s.world.motions, s.world.pose.angles
        time.sleep(1.5)  # 9 s of simulated time
        assert s.world.motions == motions and s.world.pose.angles == pose, (
            "the robot moved while paused"
        )
        shown = drawn(page)
        assert all(off(a, b) < 5.0 for a, b in zip(shown, pose, strict=True)), (shown, pose)
        true = s.world.true_configuration()
        assert true is not None
        snapped = [min(o, key=lambda v, a=a: off(v, a)) for a in shown]
        assert all(off(a, b) < 1e-6 for a, b in zip(snapped, true.absolute_degrees(), strict=True))
        if round_ == 0:
            cell.shot("paused")
        page.click("#resume")
        until(lambda: page.inner_text("#status") != "paused", what="the page to resume")
        until(
            lambda m=motions: s.world.motions > m or s.world.goal_since is not None,
            what="the robot to go on",
        )
    assert page.evaluate("window.planhrc.lost") == 0


def _drag(page: Any, link: int, degrees: float) -> None:
    """Drag link k's far-end handle about its joint jk by an angle on the screen."""
    # both handles measured in one go: the page redraws its SVG at every frame
    (ex, ey), (px, py) = page.evaluate(
        """(k) => [k, k - 1].map((i) => {
             const r = document.querySelector(`#scene svg circle.handle[data-link="${i}"]`)
               .getBoundingClientRect();
             return [r.x + r.width / 2, r.y + r.height / 2];
           })""",
        link,
    )
    page.mouse.move(ex, ey)
    page.mouse.down()
    r, a0 = math.hypot(ex - px, ey - py), math.atan2(ey - py, ex - px)
    for i in range(1, 11):  # screen y points down: anticlockwise on the table is negative here
        a = a0 - math.radians(degrees) * i / 10
        page.mouse.move(px + r * math.cos(a), py + r * math.sin(a))
    page.mouse.up()


def test_a_dragged_link_is_a_human_event_and_the_robot_restores_the_goal(cell: Cell) -> None:
    page, s = cell.page, cell.session
    until(
        lambda: s.world.goal_since is not None and "goal_reached" in log_kinds(page),
        120,
        "the goal",
    )
    humans = len(s.world.events)
    _drag(page, 4, 90)
    event = until(lambda: s.world.events[humans:], 10, "the drag to reach the world")[0]
    assert event.actor == "human (dashboard)" and event.what == "rotate j4 by +90.0 deg"
    until(
        lambda: page.locator("#log li[data-kind=human]").count() >= 1,
        what="a human event in the log",
    )
    assert "human (dashboard): rotate j4 by +90.0 deg" in page.inner_text("#log")
    until(lambda: "restore" in log_kinds(page), 60, "a restore decision")
    cell.shot("restoring")
    until(
        lambda: (
            s.world.goal_since is not None and log_kinds(page)[0] in ("goal_reached", "monitor")
        ),
        120,
        "the goal restored",
    )
    counters = page.inner_text("#counters")
    assert "restores\t1" in counters and "human events\t1" in counters, counters


def test_a_bad_goal_shows_an_error_and_changes_nothing(cell: Cell) -> None:
    page, s = cell.page, cell.session
    goal = s.episode.monitor.goal
    page.fill("#goal-input", "0,0,99,270")
    page.click("#goal-form button[type=submit]")
    until(lambda: page.inner_text("#goal-error"), 10, "the inline error")
    assert "99" in page.inner_text("#goal-error")
    cell.shot("bad-goal")
    time.sleep(0.5)
    assert s.episode.monitor.goal == goal and s.controls.goals.empty()
    assert not any(e["event"] == "goal" for e in s.bus.events())


def test_a_new_goal_is_planned_for_and_reached(cell: Cell) -> None:
    page, s = cell.page, cell.session
    page.fill("#goal-input", "0,0,90,*")
    page.click("#goal-form button[type=submit]")
    until(lambda: "goal queued" in page.inner_text("#control-msg"), 10, "the goal accepted")
    assert page.inner_text("#goal-error") == ""
    until(lambda: s.episode.monitor.goal.describe() == "relative(0,0,90,*)", 30, "the new goal")
    until(lambda: page.locator("#log li[data-kind=goal]").count() == 1, 10, "the goal in the log")


def test_control_without_the_token_is_refused(cell: Cell) -> None:
    viewer = cell.browser.new_page()
    viewer.goto(cell.url.split("#")[0])
    ready(viewer)
    assert viewer.inner_text("#access") == "view only"
    assert (
        viewer.is_visible("#view-only")
        and viewer.is_disabled("#pause")
        and viewer.is_disabled("#goal-input")
    )
    status = viewer.evaluate(
        "fetch('/api/pause', {method: 'POST', headers: {'Content-Type': 'application/json'}, body: '{}'}).then(r => r.status)"
    )
    assert status == 401 and not cell.session.controls.paused()
    until(lambda: len(drawn(viewer)) == 4, what="the viewer's drawing")
    cell.shot("view-only", viewer)
    viewer.close()


def test_replay_shows_the_same_frames_as_live(cell: Cell) -> None:
    live_frames: dict[str, str] = cell.page.evaluate("Object.fromEntries(window.planhrc.frames)")
    assert len(live_frames) > 10
    cell.stream.flush()
    replay = DashboardServer(DashboardConfig(TOKEN, None, cell.root, "trace.jsonl"), port=0)
    url = replay.start_in_thread()
    try:
        page = cell.browser.new_page(viewport={"width": 1400, "height": 1000})
        page.goto(url)
        ready(page, " && window.planhrc.replay")
        assert page.inner_text("#mode") == "replay"
        total = page.evaluate("window.planhrc.replay.events.length")
        seqs = sorted(int(k) for k in live_frames if int(k) <= total)
        assert len(seqs) > 10
        picks = [*seqs[:: max(1, len(seqs) // 12)], seqs[-1]]
        for seq in picks:
            assert page.evaluate(f"window.planhrc.renderAt({seq})") == live_frames[str(seq)], seq
        page.fill("#scrub", str(picks[len(picks) // 2]))
        assert f"event {picks[len(picks) // 2]}/" in page.inner_text("#scrub-label")
        cell.shot("replay", page)
        # the same trace opened from the page: from the server's list, and as a local file
        page.select_option("#traces", "trace.jsonl")
        until(  # the live run goes on writing its trace: at least what was there before
            lambda: (
                page.evaluate("window.planhrc.replay.events.length") > total
                or page.inner_text("#scrub-label").startswith(f"event {total}/")
            ),
            10,
            "list",
        )
        page.set_input_files("#trace-file", str(cell.root / "trace.jsonl"))
        until(lambda: page.evaluate("window.planhrc.replay.name") == "trace.jsonl", 10, "file")
        assert page.evaluate(f"window.planhrc.renderAt({seqs[-1]})") == live_frames[str(seqs[-1])]
        bad = cell.root / "bad.jsonl"
        bad.write_text('{"event": "episode"}\nnot json\n')
        page.set_input_files("#trace-file", str(bad))
        until(lambda: "line 2" in page.inner_text("#replay-error"), 10, "the file's error")
        page.close()
    finally:
        replay.stop()


def test_the_pages_model_agrees_with_the_core(cell: Cell) -> None:
    """The page's expected states (eq. 6-7 replayed in JavaScript) are the core's ``replay``."""
    import random

    from planhrc.execution.codec import configuration_doc, rotation_doc
    from planhrc.model.articulated import ArticulatedObject
    from planhrc.model.configuration import Configuration, Frame
    from planhrc.model.orientations import OrientationSet
    from planhrc.model.rotation import Direction, MovingSide, Rotation, replay

    rng = random.Random(13)
    cases = []
    for _ in range(40):
        n, m = rng.randint(3, 6), rng.choice([4, 6, 8, 12])
        obj = ArticulatedObject.chain(n, OrientationSet.uniform(m))
        frame = rng.choice([Frame.RELATIVE, Frame.ABSOLUTE])
        start = Configuration(obj, frame, tuple(rng.randrange(m) for _ in range(n)))
        plan = [
            Rotation(
                rng.randint(2, n),
                rng.choice(list(Direction)),
                rng.choice([MovingSide.DOWNSTREAM, MovingSide.UPSTREAM]),
            )
            for _ in range(rng.randint(1, 8))
        ]
        want = [c.absolute_degrees() for c in replay(start, plan)]
        meta = {"object": {"orientations": [float(a) for a in obj.orientations.angles]}}
        cases.append((meta, configuration_doc(start), [rotation_doc(r) for r in plan], want))
    got = cell.page.evaluate(
        """async (cases) => {
             const m = await import('/static/model.js');
             return cases.map(([meta, c, plan]) => m.replayPlan(meta, c, plan));
           }""",
        [c[:3] for c in cases],
    )
    for (_, _, _, want), states in zip(cases, got, strict=True):
        assert len(states) == len(want)
        for a, b in zip(states, want, strict=True):
            assert all(off(x, float(y)) < 1e-6 for x, y in zip(a, b, strict=True)), (a, b)


def test_contacts_and_uncertain_links_are_marked(cell: Cell) -> None:
    """Overlapping non-adjacent links get a contact mark; a link read with doubt is flagged."""
    svg = cell.page.evaluate(
        """async () => {
             const m = await import('/static/model.js');
             const d = await import('/static/draw.js');
             const object = {lengths: [0.155, 0.155, 0.155, 0.155], widths: [0.03, 0.03, 0.03, 0.03],
                             markers: [0, 1, 2, 3], orientations: [0, 45, 90, 135, 180, 225, 270, 315],
                             anchored: false, base: [-0.3, 0]};
             const s = m.initialState();
             m.reduce(s, {seq: 1, event: 'episode', name: 't', object, goal_targets: null});
             m.reduce(s, {seq: 2, event: 'perception', t: 1, measured: [0, 135, 270, null],
                          issues: ['l4: marker 3 not visible'], state: null});
             const folded = d.renderScene(s, {live: false});
             m.reduce(s, {seq: 3, event: 'perception', t: 2, measured: [0, 0, 0, 0], issues: [], state: null});
             return [folded, d.renderScene(s, {live: false}), m.contacts(object, [0, 0], [0, 0, 0, 0])];
           }"""
    )
    folded, straight, none = svg
    assert 'class="contact" data-links="1,3"' in folded
    assert 'class="link uncertain" data-link="4"' in folded and 'class="doubt"' in folded
    assert 'class="contact"' not in straight and "uncertain" not in straight and none == []


def test_the_pages_contacts_are_the_cores(cell: Cell) -> None:
    """The page marks a contact exactly where the core's check finds one (docs/spec.md §8)."""
    import random

    from planhrc.model.articulated import ArticulatedObject
    from planhrc.model.geometry import ContactKind, Feasibility
    from planhrc.model.orientations import OrientationSet

    rng = random.Random(31)
    obj = ArticulatedObject.chain(6, OrientationSet.uniform(8), length=0.1, width=0.03)
    check = Feasibility(obj)
    cases, want = [], []
    while len(cases) < 150:
        rel = [0.0] + [rng.choice([-135.0, -90.0, -45.0, 0.0, 45.0, 90.0, 135.0]) for _ in range(5)]
        angles = [sum(rel[: k + 1]) % 360 for k in range(6)]
        contact = check.state_contact(angles, (0.0, 0.0))
        assert contact is None or contact.kind is ContactKind.LINKS
        cases.append(angles)
        want.append(None if contact is None else sorted(contact.links))
    assert sum(w is not None for w in want) > 20  # the sample has contacts to find
    obj_json = {"lengths": [0.1] * 6, "widths": [0.03] * 6}
    got = cell.page.evaluate(
        """async ([object, cases]) => {
             const m = await import('/static/model.js');
             return cases.map((a) => m.contacts(object, [0, 0], a).map(([i, j]) => [i, j]));
           }""",
        [obj_json, cases],
    )
    for angles, pairs, core in zip(cases, got, want, strict=True):
        assert bool(pairs) == (core is not None), (angles, pairs, core)
        if core is not None:
            assert core in [sorted(p) for p in pairs], (angles, pairs, core)
    folded = cell.page.evaluate(
        """async () => (await import('/static/model.js')).folds({anchored: false}, [0, 180, 90])"""
    )
    assert folded == [2]
