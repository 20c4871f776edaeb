"""The dashboard's server over real HTTP on loopback: the guards, inputs that change nothing, the
stream's numbering under several viewers, replay traversal, and the sockets it listens on."""

from __future__ import annotations

import asyncio
import json
import os
import re
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

pytest.importorskip("starlette", reason="the dashboard extra (pip install planhrc[dashboard])")

from planhrc.dashboard.backend import LiveBackend
from planhrc.dashboard.live import LiveOptions, LiveSession
from planhrc.dashboard.probe import watch_many
from planhrc.dashboard.serve import DashboardServer
from planhrc.dashboard.server import STATIC, DashboardConfig
from planhrc.ros.network import listening
from planhrc.sim.scenario import parse_scenario

SCENARIO = """
name: http
object: {links: 4, orientations: 8}
initial: [0, 45, 315, 90]
goal: [0, 0, 90, 270]
perception: {mode: simulated, sigma_deg: 1.0}
human:
  random: {rate_per_s: 0.2, budget: 4, active_s: 60}
"""
TOKEN = "test-token-0123456789"


@dataclass
class Live:
    """A live session behind a server, its base URL and trace folder."""

    session: LiveSession
    server: DashboardServer
    base: str
    root: Path


@pytest.fixture(scope="module")
def live(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Live]:
    root = tmp_path_factory.mktemp("traces")
    (root / "old.jsonl").write_text('{"event": "episode", "name": "old"}\n')
    (root.parent / "outside.jsonl").write_text('{"event": "episode", "name": "secret"}\n')
    with (root / "trace.jsonl").open("w") as stream:
        session = LiveSession(
            parse_scenario(SCENARIO, "http.yaml"), stream=stream, options=LiveOptions(speed=20)
        )
        server = DashboardServer(DashboardConfig(TOKEN, LiveBackend(session), root), port=0)
        url = server.start_in_thread()
        session.start()
        yield Live(session, server, url.split("#")[0], root)
        session.stop()
        server.stop()


def call(
    base: str, path: str, body: bytes | None = None, headers: dict[str, str] | None = None
) -> tuple[int, dict[str, object] | str]:
    """One request; status and decoded body (JSON when it is JSON)."""
    req = urllib.request.Request(
        base + path, data=body, headers=headers or {}, method="POST" if body is not None else "GET"
    )
    try:
        with urllib.request.urlopen(req, timeout=10) as r:
            status, text = r.status, r.read().decode(errors="replace")
    except urllib.error.HTTPError as e:
        status, text = e.code, e.read().decode(errors="replace")
    try:
        return status, json.loads(text)
    except json.JSONDecodeError:
        return status, text


def control(
    base: str, path: str, payload: object, token: str | None = TOKEN, **extra: str
) -> tuple[int, dict[str, object] | str]:
    """A control request as the page sends it."""
    headers = {"Content-Type": "application/json", **extra}
    if token is not None:
        headers["Authorization"] = f"Bearer {token}"
    return call(base, path, json.dumps(payload).encode(), headers)


def test_page_and_static_files_are_local(live: Live) -> None:
    status, html = call(live.base, "")
    assert status == 200 and isinstance(html, str) and "planhrc dashboard" in html
    for f in STATIC.iterdir():
        text = f.read_text()
        assert not re.search(r"(src|href)=\"(https?:)?//", text), f  # no CDN, no remote asset
        assert "https://" not in text and "http://" not in text.replace(
            '"http://www.w3.org/2000/svg"', ""
        ), f
    status, js = call(live.base, "static/app.js")
    assert status == 200 and "EventSource" in str(js)


def test_control_without_the_token_is_refused(live: Live) -> None:
    for path, payload in [
        ("api/pause", {}),
        ("api/resume", {}),
        ("api/goal", {"goal": "0,0,0,0"}),
        ("api/human", {"joint": 2, "degrees": 45}),
    ]:
        assert control(live.base, path, payload, token=None)[0] == 401
        assert control(live.base, path, payload, token=TOKEN[:-1] + "x")[0] == 401
    assert not live.session.controls.paused()
    assert live.session.controls.goals.empty() and live.session.controls.drags.empty()


def test_foreign_origin_and_host_are_refused(live: Live) -> None:
    status, body = control(live.base, "api/pause", {}, Origin="http://evil.example")
    assert status == 403 and "origin" in str(body)
    assert not live.session.controls.paused()
    assert call(live.base, "api/session", headers={"Origin": "http://evil.example"})[0] == 403
    assert call(live.base, "api/session", headers={"Host": "evil.example:80"})[0] == 403
    port = live.base.rsplit(":", 1)[1].strip("/")
    assert control(live.base, "api/resume", {}, Origin=f"http://127.0.0.1:{port}")[0] == 200


def test_bad_input_is_a_4xx_and_changes_nothing(live: Live) -> None:
    s = live.session
    goal_before = s.episode.monitor.goal
    events_before = len(s.world.events)
    status, body = control(live.base, "api/goal", {"goal": "0,0,99,0"})
    assert status == 400 and "99" in str(body)
    bad = [
        ("api/goal", b"not json", "application/json", 400),
        ("api/goal", b'{"goal": "0,0"}', "application/json", 400),
        ("api/goal", b'{"goal": "0,0,0,0"}', "text/plain", 415),
        ("api/goal", b"[" * 70000, "application/json", 413),
        ("api/human", b'{"joint": 9, "degrees": 45}', "application/json", 400),
        ("api/human", b'{"joint": 2, "degrees": "x"}', "application/json", 400),
        ("api/human", b"\xff\xfe", "application/json", 400),
        ("api/pause", b"null", "application/json", 200),
    ]
    for path, raw, ctype, want in bad:
        got = call(
            live.base, path, raw, {"Content-Type": ctype, "Authorization": f"Bearer {TOKEN}"}
        )
        assert got[0] == want, (path, raw[:20], got)
    control(live.base, "api/resume", {})
    assert call(live.base, "api/pause")[0] == 405
    time.sleep(0.5)
    assert s.episode.monitor.goal == goal_before
    assert s.controls.goals.empty() and s.controls.drags.empty()
    assert not any(e.actor == "human (dashboard)" for e in s.world.events[events_before:])
    assert not any(e["event"] == "goal" for e in s.bus.events())


def test_no_input_makes_a_server_error(live: Live) -> None:
    import random

    rng = random.Random(5)
    s = live.session
    goal, events_before = s.episode.monitor.goal, len(s.world.events)
    junk: list[bytes] = [
        bytes(rng.randrange(256) for _ in range(rng.randrange(1, 60))) for _ in range(30)
    ]
    junk += [
        json.dumps(v).encode()
        for v in (
            0,
            -1,
            1e308,
            "x",
            [],
            {},
            {"goal": None},
            {"joint": 2**70, "degrees": 1},
            {"joint": 2, "degrees": 1e-320},
            {"goal": "*," * 5000},
        )
    ]
    for path in ("api/goal", "api/human", "api/pause", "api/resume"):
        for raw in junk:
            status, _ = call(
                live.base,
                path,
                raw,
                {"Content-Type": "application/json", "Authorization": f"Bearer {TOKEN}"},
            )
            assert status < 500, (path, raw[:30], status)
    control(live.base, "api/resume", {})
    for query in ["after=x", "after=" + "9" * 5000, "after=-1", "after=%D9%A1%D9%A2"]:
        assert 400 <= call(live.base, f"api/events?{query}")[0] < 500, query
    for query in [
        "name=" + "a" * 5000 + ".jsonl",
        "name=%ff.jsonl",
        "name=a&name=b",
        "",
        "name=.jsonl",
    ]:
        assert 400 <= call(live.base, f"api/trace?{query}")[0] < 500, query
    time.sleep(0.3)
    assert s.episode.monitor.goal == goal and not any(
        e.actor == "human (dashboard)" for e in s.world.events[events_before:]
    )


def test_a_stale_event_number_starts_the_stream_afresh(live: Live) -> None:
    """A number from an earlier run (larger than any here) gets this run's new events."""
    ids: list[int] = []
    with urllib.request.urlopen(live.base + "api/events?after=99999999", timeout=10) as r:
        for _ in range(3000):  # live ticks come between the events; the first event ends it
            line = r.readline().decode()
            if line.startswith("id: "):
                ids.append(int(line[4:]))
                break
    assert ids and ids[0] <= len(live.session.bus), ids


def test_replay_traversal_is_refused(live: Live) -> None:
    status, listing = call(live.base, "api/traces")
    assert status == 200 and isinstance(listing, dict)
    assert set(listing["traces"]) == {"old.jsonl", "trace.jsonl"}  # type: ignore[arg-type]
    status, old = call(live.base, "api/trace?name=old.jsonl")
    assert status == 200 and old["events"][0]["name"] == "old"  # type: ignore[index]
    for name in [
        "../outside.jsonl",
        "%2e%2e/outside.jsonl",
        "..%2Foutside.jsonl",
        str(live.root.parent / "outside.jsonl"),
        "/etc/passwd",
        "old.jsonl%00.jsonl",
        "",
        "x.txt",
    ]:
        status, body = call(live.base, f"api/trace?name={name}")
        assert 400 <= status < 500 and "secret" not in json.dumps(body), (name, status, body)


def test_viewers_lose_no_event(live: Live) -> None:
    time.sleep(1.0)
    reports = asyncio.run(watch_many(live.base, 6, 4.0))
    for r in reports:
        assert r.error is None and r.lost == 0 and r.duplicates == 0 and r.decisions > 0
        assert r.gaps == []
    assert min(r.last_seq for r in reports) > 10


def test_a_replay_only_dashboard_controls_nothing(tmp_path: Path) -> None:
    (tmp_path / "a.jsonl").write_text('{"event": "episode", "name": "a"}\n')
    server = DashboardServer(DashboardConfig(TOKEN, None, tmp_path), port=0)
    base = server.start_in_thread().split("#")[0]
    try:
        status, session = call(base, "api/session")
        assert status == 200 and isinstance(session, dict) and session["mode"] == "replay"
        assert call(base, "api/events")[0] == 404 and call(base, "api/camera.png")[0] == 404
        assert control(base, "api/pause", {})[0] == 404
        assert call(base, "api/traces")[1] == {"traces": ["a.jsonl"]}
    finally:
        server.stop()


@pytest.mark.skipif(not Path("/proc/self/net/tcp").exists(), reason="needs Linux /proc")
def test_the_cli_binds_loopback_only_and_prints_the_url(tmp_path: Path) -> None:
    planhrc = Path(sys.executable).with_name("planhrc")
    # every way Python's webbrowser module could open a page leaves a mark instead
    fake = tmp_path / "browsers"
    fake.mkdir()
    opened = tmp_path / "opened"
    for name in (
        "browser",
        "xdg-open",
        "x-www-browser",
        "sensible-browser",
        "www-browser",
        "chromium",
        "firefox",
        "gio",
    ):
        (fake / name).write_text(f'#!/bin/sh\necho "$0 $*" >> {opened}\n')
        (fake / name).chmod(0o755)
    env = {**os.environ, "BROWSER": str(fake / "browser"), "PATH": f"{fake}:{os.environ['PATH']}"}
    proc = subprocess.Popen(
        [
            str(planhrc),
            "demo",
            "--dashboard",
            "--port",
            "0",
            "--kb",
            "memory",
            "--perception",
            "simulated",
            "--speed",
            "5",
        ],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        m = re.match(r"dashboard: (http://127\.0\.0\.1:(\d+)/)#token=(\S+)", line)
        assert m, line
        assert "view only" in proc.stdout.readline()
        bound = listening(proc.pid)
        assert bound == [("127.0.0.1", int(m.group(2)))]
        assert call(m.group(1), "api/session")[0] == 200
        time.sleep(1.0)
    finally:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    assert "Traceback" not in err, err
    assert not opened.exists(), opened.read_text()  # it printed the URL and opened nothing
    trace = tmp_path / "planhrc-demo" / "trace.jsonl"
    events = [json.loads(x) for x in trace.read_text().splitlines()]
    assert events[0]["event"] == "episode" and events[-1]["event"] == "summary"
    assert events[-1]["end_reason"] in ("stopped", "stopped with the goal held")
    assert (tmp_path / "planhrc-demo" / "summary.json").is_file()
    assert proc.returncode == (0 if events[-1]["reached"] else 1), (out, err)
