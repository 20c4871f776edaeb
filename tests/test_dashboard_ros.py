"""The dashboard attached to a running ``planhrc ros run`` as one more ROS 2 node (loopback DDS):
it sees the decisions and steers the system through its services and topics."""

from __future__ import annotations

import asyncio
import importlib.util
import json
import os
import random
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

if importlib.util.find_spec("rclpy") is None:
    pytest.skip("the ros extra is not installed (pip install -e '.[ros]')", allow_module_level=True)
pytest.importorskip("starlette", reason="the dashboard extra (pip install planhrc[dashboard])")

from planhrc.ros.network import NetworkSettings, configure

configure(os.environ, NetworkSettings())  # before rclpy loads in this process

from planhrc.dashboard.probe import watch_many  # noqa: E402
from planhrc.dashboard.ros import attach  # noqa: E402
from planhrc.dashboard.serve import DashboardServer  # noqa: E402
from planhrc.dashboard.server import DashboardConfig  # noqa: E402
from planhrc.execution.monitor import PAUSED  # noqa: E402
from planhrc.sim.scenario import load_scenario  # noqa: E402

pytestmark = pytest.mark.integration
TOKEN = "ros-dashboard-token"


def post(base: str, path: str, body: object) -> tuple[int, Any]:
    """A control request with the token."""
    req = urllib.request.Request(
        base + path,
        data=json.dumps(body).encode(),
        headers={"Content-Type": "application/json", "Authorization": f"Bearer {TOKEN}"},
        method="POST",
    )
    try:
        with urllib.request.urlopen(req, timeout=20) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


def until(check: Callable[[], Any], timeout: float, what: str) -> Any:
    """Poll until truthy."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = check()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def start_system(tmp_path: Path, *extra: str) -> tuple[int, subprocess.Popen[bytes], Any]:
    """``planhrc ros run paper-fig16`` on a domain of its own; domain, process and log."""
    domain = random.Random().randrange(101, 232)
    log = (tmp_path / "ros.log").open("w")
    cmd = [sys.executable, "-m", "planhrc.cli.main", "ros", "run", "paper-fig16"]
    cmd += ["--domain-id", str(domain), "--speed", "10", "--forever", "--human", "topic", *extra]
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    return domain, proc, log


def stop_system(proc: subprocess.Popen[bytes], log: Any) -> None:
    """Interrupt the system and wait for it."""
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    log.close()


def test_dashboard_watches_and_steers_a_ros_system(tmp_path: Path) -> None:
    domain, proc, log = start_system(tmp_path)
    attached = attach(load_scenario("paper-fig16"), "planhrc", domain)
    server = DashboardServer(DashboardConfig(TOKEN, attached.backend), port=0)
    base = server.start_in_thread().split("#")[0]
    bus = attached.backend.bus

    def decisions(after: int = 0) -> list[dict[str, Any]]:
        return [e for e in bus.events(after) if e["event"] == "decision"]

    try:
        until(lambda: len(decisions()) >= 2, 60, "decisions over ROS")
        assert any(e["event"] == "perception" for e in bus.events())
        viewers = asyncio.run(watch_many(base, 3, 2.0))
        assert all(v.error is None and v.lost == 0 and v.events > 2 for v in viewers)

        assert post(base, "api/pause", {}) == (200, {"ok": True, "result": True})
        mark = len(bus)
        until(lambda: any(d["reason"] == PAUSED for d in decisions(mark)), 30, "the pause")
        held = len(bus)
        time.sleep(2.0)  # 20 s of simulated time
        assert not any(d["kind"] == "execute" for d in decisions(held))
        assert post(base, "api/resume", {}) == (200, {"ok": True, "result": True})
        until(lambda: any(d["reason"] != PAUSED for d in decisions(held)), 30, "the run to go on")

        status, body = post(base, "api/goal", {"goal": "0,0,99"})
        assert status == 400 and "99" in body["error"]
        status, body = post(base, "api/goal", {"goal": "0,90,90"})
        assert status == 200 and body["result"] == "relative(0,90,90)", body
        until(lambda: any(e["event"] == "goal" for e in bus.events()), 30, "the new goal")
        until(
            lambda: any(d["reason"].startswith("a new goal") for d in decisions(held)),
            30,
            "a plan for the new goal",
        )
        until(lambda: any(d["kind"] == "goal_reached" for d in decisions(held)), 90, "the goal")

        reached = len(bus)
        status, body = post(base, "api/human", {"joint": 2, "degrees": -90})  # j2 to 0: no fold
        assert status == 200, body
        until(lambda: any(d["kind"] == "restore" for d in decisions(reached)), 60, "a restore")
    finally:
        server.stop()
        attached.close()
        stop_system(proc, log)


def test_dashboard_shows_the_ros_camera_frames(tmp_path: Path) -> None:
    pytest.importorskip("cv2", reason="the camera extra reads the image topic")
    domain, proc, log = start_system(tmp_path, "--camera", "image", "--camera-hz", "5")
    attached = attach(load_scenario("paper-fig16"), "planhrc", domain)
    server = DashboardServer(DashboardConfig(TOKEN, attached.backend), port=0)
    base = server.start_in_thread().split("#")[0]

    def frame() -> bytes | None:
        try:
            with urllib.request.urlopen(base + "api/camera.png", timeout=10) as r:
                return bytes(r.read())
        except urllib.error.HTTPError:
            return None

    try:
        png = until(frame, 60, "a camera frame over ROS")
        assert png.startswith(b"\x89PNG")
        camera = attached.backend.camera
        shot = None if camera is None else camera.latest
        assert shot is not None and len(shot.markers) >= 3  # the object's markers, found
    finally:
        server.stop()
        attached.close()
        stop_system(proc, log)
