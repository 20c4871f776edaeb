"""The dashboard's web server: the page, the live event stream, controls, replay (Starlette)."""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncIterator, Awaitable, Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, Response, StreamingResponse
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles
from starlette.types import ASGIApp, Receive, Scope, Send

from planhrc.dashboard.backend import Backend
from planhrc.dashboard.control import Refusal
from planhrc.dashboard.replay import TraceProblem, list_traces, load_trace
from planhrc.dashboard.security import bearer, origin_allowed, token_matches

STATIC = Path(__file__).parent / "static"
MAX_BODY = 64 * 1024


@dataclass(frozen=True)
class DashboardConfig:
    """What one server shows: a backend (live or ROS), replay folder, token and allowed hosts."""

    token: str
    backend: Backend | None = None
    replay_root: Path | None = None
    replay: str | None = None
    hosts: tuple[str, ...] = ("127.0.0.1", "localhost")


def _error(status: int, message: str) -> JSONResponse:
    return JSONResponse({"error": message}, status_code=status)


class _Guard:
    """Refuses foreign Hosts (DNS rebinding) and foreign Origins on every request."""

    def __init__(self, app: ASGIApp, hosts: tuple[str, ...]) -> None:
        self.app = app
        self.hosts = hosts

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http":
            headers = {k.decode("latin-1"): v.decode("latin-1") for k, v in scope["headers"]}
            host = headers.get("host", "")
            if "*" not in self.hosts and host_name(host) not in self.hosts:
                await _error(403, f"host {host!r} is not served here")(scope, receive, send)
                return
            if not origin_allowed(headers.get("origin"), host):
                await _error(403, f"origin {headers.get('origin')!r} may not use this dashboard")(
                    scope, receive, send
                )
                return
        await self.app(scope, receive, send)


def host_name(host: str) -> str:
    """``127.0.0.1:8765`` → ``127.0.0.1``; ``[::1]:8765`` → ``::1``."""
    if host.startswith("["):
        return host[1 : host.find("]")] if "]" in host else host
    return host.rsplit(":", 1)[0]


def build_app(config: DashboardConfig) -> ASGIApp:
    """The ASGI application for one configuration."""
    backend = config.backend

    async def index(request: Request) -> Response:
        """The page."""
        return FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-store"})

    async def session(request: Request) -> Response:
        """What this server shows: live, ROS or replay, and whether traces can be opened."""
        return JSONResponse(
            {
                "mode": "replay" if backend is None else ("live" if backend.simulation else "ros"),
                "simulation": backend is not None and backend.simulation,
                "events": 0 if backend is None else len(backend.bus),
                "replay": config.replay,
                "traces": config.replay_root is not None,
            }
        )

    async def events(request: Request) -> Response:
        """The numbered event stream (server-sent events), resumable from ``Last-Event-ID``."""
        if backend is None:
            return _error(404, "no live run here: this dashboard only replays traces")
        after = request.headers.get("last-event-id") or request.query_params.get("after") or "0"
        if not (after.isascii() and after.isdigit() and len(after) <= 18):
            return _error(400, f"after {after[:40]!r} is not an event number")
        start = min(int(after), len(backend.bus))  # a number from another run starts afresh

        async def body() -> AsyncIterator[bytes]:
            async for batch in backend.bus.batches(start):
                yield b"".join(frame.encode() for frame in batch)

        headers = {"Cache-Control": "no-store", "X-Accel-Buffering": "no"}
        return StreamingResponse(body(), media_type="text/event-stream", headers=headers)

    async def camera(request: Request) -> Response:
        """The latest camera frame with its overlays."""
        shot = None if backend is None else backend.camera_png()
        if shot is None:
            return _error(404, "no camera frame (this run does not perceive through the camera)")
        return Response(shot[1], media_type="image/png", headers={"X-Frame": str(shot[0])})

    async def traces(request: Request) -> Response:
        """The traces under the replay folder."""
        if config.replay_root is None:
            return _error(404, "no replay folder: start with --replay-dir or --replay")
        return JSONResponse({"traces": list_traces(config.replay_root)})

    async def trace(request: Request) -> Response:
        """One trace's events, numbered as the live stream numbers them."""
        if config.replay_root is None:
            return _error(404, "no replay folder: start with --replay-dir or --replay")
        loaded = load_trace(config.replay_root, request.query_params.get("name", ""))
        if isinstance(loaded, TraceProblem):
            return _error(loaded.status, loaded.message)
        return JSONResponse({"name": loaded.name, "events": list(loaded.events)})

    def control(
        action: Callable[[Backend, Any], str | bool | Refusal],
    ) -> Callable[[Request], Awaitable[Response]]:
        async def endpoint(request: Request) -> Response:
            """Token, content type, size and JSON checked, then the action (4xx otherwise)."""
            if backend is None:
                return _error(404, "nothing to control: this dashboard only replays traces")
            if not token_matches(config.token, bearer(request.headers.get("authorization"))):
                return _error(401, "control needs the token printed at start-up (view only)")
            if request.headers.get("content-type", "").split(";")[0].strip() != "application/json":
                return _error(415, "send application/json")
            raw = await request.body()
            if len(raw) > MAX_BODY:
                return _error(413, f"the request body is over {MAX_BODY} bytes")
            try:
                data = json.loads(raw or b"{}")
            except (json.JSONDecodeError, UnicodeDecodeError) as exc:
                return _error(400, f"the request body is not JSON: {exc}")
            outcome = await asyncio.to_thread(action, backend, data)  # ROS calls may wait
            if isinstance(outcome, Refusal):
                return _error(outcome.status, outcome.message)
            return JSONResponse({"ok": True, "result": outcome})

        return endpoint

    def drag(b: Backend, data: Any) -> str | Refusal:
        if not b.simulation:
            return Refusal("dragging a link is for the simulated table only", 409)
        return b.drag(data)

    @asynccontextmanager
    async def lifespan(app: Starlette) -> AsyncIterator[None]:
        if backend is not None:
            backend.bus.attach(asyncio.get_running_loop())
        yield
        if backend is not None:
            backend.bus.close()

    routes = [
        Route("/", index),
        Route("/api/session", session),
        Route("/api/events", events),
        Route("/api/camera.png", camera),
        Route("/api/traces", traces),
        Route("/api/trace", trace),
        Route("/api/pause", control(lambda b, d: b.pause()), methods=["POST"]),
        Route("/api/resume", control(lambda b, d: b.resume()), methods=["POST"]),
        Route("/api/goal", control(lambda b, d: b.set_goal(d)), methods=["POST"]),
        Route("/api/human", control(drag), methods=["POST"]),
        Mount("/static", StaticFiles(directory=STATIC), name="static"),
    ]
    app = Starlette(routes=routes, lifespan=lifespan)
    return _Guard(app, config.hosts)
