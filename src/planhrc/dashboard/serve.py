"""Serving the dashboard with uvicorn: loopback by default, the URL and token announced once."""

from __future__ import annotations

import asyncio
import contextlib
import signal
import socket
import threading
from collections.abc import Callable, Iterator

import uvicorn

from planhrc.dashboard.security import LOOPBACK, is_loopback
from planhrc.dashboard.server import DashboardConfig, build_app
from planhrc.errors import InvalidValueError


class ListenError(InvalidValueError):
    """The dashboard cannot listen where it was asked to (port taken, no such address)."""


def listen(host: str, port: int) -> socket.socket:
    """A listening TCP socket on ``host:port`` (port 0: any free port)."""
    if not 0 <= port <= 65535:
        raise ListenError(f"port {port} is not in 0..65535")
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    try:
        return socket.create_server((host, port), family=family, reuse_port=False)
    except OSError as exc:
        raise ListenError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None


def allowed_hosts(host: str) -> tuple[str, ...]:
    """Host headers accepted: the loopback names, and ``--host``'s (any for a wildcard bind)."""
    base = ("127.0.0.1", "localhost", "::1")
    if host in ("0.0.0.0", "::"):
        return (*base, "*")
    return base if host in base else (*base, host)


def exposure_warning(host: str) -> str | None:
    """The warning printed when the dashboard listens beyond this machine."""
    if is_loopback(host):
        return None
    return (
        f"warning: the dashboard listens on {host}, not only on this machine: anyone who can "
        "reach it can watch the run (control still needs the token; traffic is not encrypted)"
    )


class _Server(uvicorn.Server):
    """uvicorn's server, but a signal that stops it ends ``run`` normally (not re-raised)."""

    @contextlib.contextmanager
    def capture_signals(self) -> Iterator[None]:
        """Ctrl-C, SIGTERM or SIGHUP shut the server down gracefully; the caller then goes on."""
        if threading.current_thread() is not threading.main_thread():
            yield
            return
        signals = [signal.SIGINT, signal.SIGTERM, signal.SIGHUP]
        original = {sig: signal.signal(sig, self.handle_exit) for sig in signals}
        try:
            yield
        finally:
            for sig, handler in original.items():
                signal.signal(sig, handler)


class DashboardServer:
    """One uvicorn server for one dashboard configuration."""

    def __init__(self, config: DashboardConfig, host: str = LOOPBACK, port: int = 8765) -> None:
        self.config = DashboardConfig(
            config.token, config.backend, config.replay_root, config.replay, allowed_hosts(host)
        )
        self.host = host
        self.sock = listen(host, port)
        self.port: int = self.sock.getsockname()[1]
        self.server = _Server(
            uvicorn.Config(
                build_app(self.config),
                host=host,
                port=self.port,
                log_level="warning",
                access_log=False,
                timeout_graceful_shutdown=2,
                lifespan="on",
            )
        )

    def url(self, with_token: bool = True) -> str:
        """The page's address; the token travels in the fragment, which no request sends."""
        shown = f"[{self.host}]" if ":" in self.host else self.host
        base = f"http://{shown}:{self.port}/"
        return base + (f"#token={self.config.token}" if with_token else "")

    def run(self, announce: Callable[[str], None]) -> None:
        """Serve in this thread until interrupted; ``announce`` gets the URL once listening."""
        asyncio.run(self._serve(announce))

    async def _serve(self, announce: Callable[[str], None]) -> None:
        task = asyncio.create_task(self.server.serve(sockets=[self.sock]))
        while not self.server.started and not task.done():
            await asyncio.sleep(0.02)
        if self.server.started:
            announce(self.url())
        backend = self.config.backend
        while not task.done():  # end the viewers' streams first, or shutdown waits for them
            if self.server.should_exit and backend is not None and not backend.bus.closed:
                backend.bus.close()
            await asyncio.sleep(0.05)
        await task

    def start_in_thread(self, timeout: float = 10.0) -> str:
        """Serve from a background thread (tests, benchmarks); the URL once listening."""
        ready = threading.Event()
        urls: list[str] = []

        def announce(url: str) -> None:
            urls.append(url)
            ready.set()

        self._thread = threading.Thread(target=self.run, args=(announce,), daemon=True)
        self._thread.start()
        if not ready.wait(timeout):
            raise OSError(f"the dashboard did not start on {self.host}:{self.port}")
        return urls[0]

    def stop(self) -> None:
        """Ask the server to shut down and wait for it."""
        self.server.should_exit = True
        thread = getattr(self, "_thread", None)
        if thread is not None:
            thread.join(10)
