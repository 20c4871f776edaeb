"""``planhrc dashboard``, and ``--dashboard`` for ``run`` and ``demo``: the operator's web page."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import IO, Any

from rich.console import Console

from planhrc.errors import PlanhrcError, UnsupportedError
from planhrc.knowledge.base import KnowledgeBase
from planhrc.sim.episode import Episode, EpisodeSummary
from planhrc.sim.scenario import Scenario


class DashboardError(PlanhrcError, RuntimeError):
    """The live run behind the dashboard failed."""


def add_server_options(p: argparse.ArgumentParser) -> None:
    """``--host`` and ``--port``: where the page is served."""
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to listen on (default 127.0.0.1; anything else is reachable from other machines)",
    )
    p.add_argument("--port", type=int, default=8765, help="TCP port (0: any free port)")


def add_live_options(p: argparse.ArgumentParser) -> None:
    """``--dashboard`` and its options, for the commands that run an episode."""
    p.add_argument(
        "--dashboard",
        action="store_true",
        help="serve the live operator dashboard (prints its URL)",
    )
    add_server_options(p)
    p.add_argument(
        "--speed", type=float, default=1.0, help="with --dashboard: simulated seconds per second"
    )


def register(sub: Any) -> None:
    """Add ``dashboard``."""
    p = sub.add_parser(
        "dashboard", help="the operator dashboard: replay traces, or attach to ROS 2"
    )
    p.add_argument("--replay", type=Path, metavar="TRACE.jsonl", help="open this trace for replay")
    p.add_argument(
        "--replay-dir",
        type=Path,
        help="folder whose traces the page may open (default: the trace's folder, or .)",
    )
    p.add_argument(
        "--ros", action="store_true", help="attach to a running 'planhrc ros run' as one more node"
    )
    p.add_argument("--namespace", default="planhrc", help="with --ros: the system's namespace")
    p.add_argument(
        "--scenario",
        default="paper-fig16",
        help="with --ros: the scenario the system runs (its object and goal), file or shipped name",
    )
    p.add_argument(
        "--domain-id",
        type=int,
        help="with --ros: ROS_DOMAIN_ID (default: the environment's, else 0)",
    )
    add_server_options(p)
    p.set_defaults(run=cmd_dashboard)


def _announce(console: Console, url: str, host: str) -> None:
    from planhrc.dashboard.serve import exposure_warning

    view = url.split("#", 1)[0]
    console.print(f"dashboard: {url}", soft_wrap=True, highlight=False)
    console.print(
        f"(the token after # allows control; {view} alone is view only; Ctrl-C stops)",
        soft_wrap=True,
        highlight=False,
    )
    warning = exposure_warning(host)
    if warning:
        console.print(f"[yellow]{warning}[/]", soft_wrap=True)


def _modules() -> Any:
    try:
        from planhrc.dashboard import serve
    except ImportError as exc:
        raise UnsupportedError(
            f"the dashboard needs its extra (pip install 'planhrc[dashboard]'): {exc}"
        ) from None
    return serve


def cmd_dashboard(args: argparse.Namespace, console: Console) -> int:
    """``planhrc dashboard [--replay TRACE.jsonl] [--ros]``."""
    serve = _modules()
    from planhrc.dashboard.security import new_token
    from planhrc.dashboard.server import DashboardConfig

    replay_name = None
    root = args.replay_dir
    if args.replay is not None:
        trace = args.replay.resolve()
        if not trace.is_file() or trace.suffix != ".jsonl":
            raise UnsupportedError(f"--replay {args.replay}: not a .jsonl trace file")
        root = (root or trace.parent).resolve()
        try:
            replay_name = str(trace.relative_to(root))
        except ValueError:
            raise UnsupportedError(
                f"--replay {args.replay} is not inside --replay-dir {args.replay_dir}"
            ) from None
    root = Path(root or ".").resolve()
    if not root.is_dir():
        raise UnsupportedError(f"--replay-dir {root}: not a folder")
    backend = None
    attached = None
    if args.ros:
        attached = _attach_ros(args)
        backend = attached.backend
    config = DashboardConfig(new_token(), backend, root, replay_name)
    server = serve.DashboardServer(config, args.host, args.port)
    try:
        server.run(lambda url: _announce(console, url, args.host))
    except KeyboardInterrupt:
        pass
    finally:
        if attached is not None:
            attached.close()
    return 0


def _attach_ros(args: argparse.Namespace) -> Any:
    """Join the ROS 2 graph (loopback DDS, as ``planhrc ros run``) as the dashboard node."""
    import os

    from planhrc.errors import InvalidValueError
    from planhrc.ros.network import NetworkSettings, configure
    from planhrc.sim.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    domain = args.domain_id
    if domain is None:
        text = os.environ.get("ROS_DOMAIN_ID", "0") or "0"
        if not text.isdigit():
            raise InvalidValueError(f"ROS_DOMAIN_ID={text!r} is not a number; pass --domain-id")
        domain = int(text)
    configure(os.environ, NetworkSettings(domain))  # before rclpy loads
    try:
        from planhrc.dashboard.ros import attach
    except ImportError as exc:
        raise UnsupportedError(
            f"--ros needs the ros extra (pip install 'planhrc[ros]', best in an environment of "
            f"its own: ./dev test makes .venv-ros, docs/ros.md): {exc}"
        ) from None
    return attach(scenario, args.namespace, domain)


def run_live(
    scenario: Scenario,
    knowledge: KnowledgeBase,
    knowledge_label: str,
    stream: IO[str],
    out: Path,
    args: argparse.Namespace,
    console: Console,
) -> tuple[Episode, EpisodeSummary]:
    """Run an episode behind the dashboard until Ctrl-C; the episode and its summary."""
    serve = _modules()
    from planhrc.dashboard.backend import LiveBackend
    from planhrc.dashboard.live import LiveOptions, LiveSession
    from planhrc.dashboard.security import new_token
    from planhrc.dashboard.server import DashboardConfig

    if not args.speed > 0:
        raise UnsupportedError(f"--speed {args.speed}: must be positive")
    session = LiveSession(scenario, knowledge, knowledge_label, stream, LiveOptions(args.speed))
    config = DashboardConfig(new_token(), LiveBackend(session), out.resolve())
    server = serve.DashboardServer(config, args.host, args.port)

    def started(url: str) -> None:
        _announce(console, url, args.host)
        session.start()

    try:
        server.run(started)
    except KeyboardInterrupt:  # Ctrl-C is how a live run ends: uvicorn passes it on once closed
        pass
    finally:
        session.stop()
    summary = session.summary
    if summary is None:
        raise DashboardError(f"the live run failed: {session.error or 'it did not end'}")
    if summary.end_reason == "stopped" and session.world.goal_since is not None:
        summary = dataclasses.replace(
            summary, reached=True, end_reason="stopped with the goal held"
        )
    return session.episode, summary
