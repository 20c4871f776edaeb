"""``planhrc ros run`` and ``planhrc ros topics``: planhrc as ROS 2 nodes (docs/ros.md).

ROS is imported only inside ``ros run``, after the loopback environment is set; the core never
imports it.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rich.console import Console

from planhrc.errors import ExternalToolError, InvalidValueError
from planhrc.ros import graph
from planhrc.sim.scenario import WORLDS, Scenario

if TYPE_CHECKING:
    from planhrc.sim.episode import WorldFactory
    from planhrc.sim.robot import Fault

DEFAULT_SCENARIO = "paper-fig16"
_ALL = tuple(n.value for n in graph.Node)
_GROUPS: dict[str, tuple[str, ...]] = {
    "all": _ALL,
    "core": tuple(n.value for n in graph.CORE),
    "sim": tuple(n.value for n in graph.SIM),
}


#: What to do when rclpy is not in this environment (one line).
ROS_MISSING = (
    "ROS 2 is not installed in this environment: pip install 'planhrc[ros]' (rclpy and Fast DDS "
    "wheels); an environment of its own is best (./dev test makes .venv-ros): its wheels' "
    "start-up hook re-executes every Python process there"
)


def nodes_arg(text: str) -> frozenset[str]:
    """``all``, ``core``, ``sim`` or a comma list of node names."""
    names: set[str] = set()
    for item in (t.strip() for t in text.split(",")):
        if item in _GROUPS:
            names.update(_GROUPS[item])
        elif item in _ALL:
            names.add(item)
        else:
            valid = ", ".join([*_GROUPS, *_ALL])
            raise argparse.ArgumentTypeError(f"unknown node {item!r}; valid: {valid}")
    if "executor" in names and "knowledge_base" not in names:
        raise argparse.ArgumentTypeError("the executor shares its process with knowledge_base")
    if "robot" in names and "world" not in names:
        raise argparse.ArgumentTypeError("the simulated robot needs the simulated world (world)")
    return frozenset(names)


def register(sub: Any) -> None:
    """Add ``ros`` with its ``run`` and ``topics`` subcommands."""
    p = sub.add_parser("ros", help="planhrc as ROS 2 nodes (needs the ros extra)")
    rs = p.add_subparsers(dest="ros_command", required=True, parser_class=type(p))
    r = rs.add_parser("run", help="start the nodes with the simulated robot and world")
    r.add_argument(
        "scenario", nargs="?", default=DEFAULT_SCENARIO, help="YAML file or shipped name"
    )
    r.add_argument(
        "--nodes", type=nodes_arg, default=nodes_arg("all"), help="all, core, sim, or a list"
    )
    r.add_argument(
        "--domain-id", type=int, help="ROS_DOMAIN_ID (default: the environment's, else 0)"
    )
    r.add_argument(
        "--discovery-range",
        choices=["SYSTEM_DEFAULT", "LOCALHOST", "SUBNET", "OFF"],
        default="SYSTEM_DEFAULT",
        help="ROS_AUTOMATIC_DISCOVERY_RANGE; SYSTEM_DEFAULT lets the loopback profile decide",
    )
    r.add_argument(
        "--network",
        choices=["loopback", "system"],
        default="loopback",
        help="loopback: Fast DDS on 127.0.0.1 only (default); system: leave DDS configuration alone",
    )
    r.add_argument("--namespace", default="planhrc")
    r.add_argument("--speed", type=float, default=1.0, help="simulated seconds per wall second")
    r.add_argument(
        "--human",
        choices=["script", "topic"],
        default="script",
        help="script: the scenario's interventions and the human topic; topic: the topic only",
    )
    r.add_argument("--fault", action="append", default=[], metavar="KIND@MOTION[:FRACTION]")
    r.add_argument("--kb", choices=["auto", "memory"], default="memory", help="knowledge base")
    r.add_argument("--forever", action="store_true", help="keep monitoring after the goal holds")
    r.add_argument("--time-limit", type=float, help="wall seconds before giving up")
    r.add_argument("--ack-timeout", type=float, default=2.0, help="seconds for a driver to answer")
    r.add_argument(
        "--camera",
        choices=["markers", "image"],
        default="markers",
        help="the simulated camera publishes marker poses, or rendered images (needs OpenCV)",
    )
    r.add_argument(
        "--camera-hz",
        type=float,
        default=10.0,
        help="frames per second (with --world physics: per simulated second)",
    )
    r.add_argument(
        "--world",
        choices=list(WORLDS),
        help="kinematic (the paper's model) or physics (Baxter in MuJoCo: the physics extra); "
        "default: the scenario's",
    )
    r.add_argument(
        "--joint-states-hz",
        type=float,
        default=50.0,
        help="with --world physics: Baxter's joint_states per simulated second (at most one "
        "per 20 ms control period: 50)",
    )
    r.add_argument("--trace", type=Path, help="write the monitor's JSONL trace here")
    r.add_argument(
        "--ignore-collisions",
        action="store_true",
        help="the paper's abstract model: plan and run with no geometry (default: contact-free)",
    )
    r.set_defaults(run=cmd_ros_run)
    t = rs.add_parser("topics", help="list every topic and service with its type")
    t.add_argument("--namespace", default="planhrc")
    t.set_defaults(run=cmd_ros_topics)


def cmd_ros_topics(args: argparse.Namespace, console: Console) -> int:
    """``planhrc ros topics``: one line per topic or service, its content indented below."""
    rows = [
        (
            e.full_name(args.namespace) + (" (latched)" if e.latched else ""),
            e.kind.value,
            e.type,
            (", ".join(n.value for n in e.offered_by) or "any")
            + " -> "
            + (", ".join(n.value for n in e.used_by) or "any"),
            e.content,
        )
        for e in graph.ENDPOINTS
    ]
    widths = [max(len(r[c]) for r in rows) for c in range(3)]
    for name, kind, type_, flow, content in rows:
        line = f"{name:<{widths[0]}}  {kind:<{widths[1]}}  {type_:<{widths[2]}}  {flow}"
        console.print(line, markup=False, highlight=False, soft_wrap=True)
        console.print(f"    {content}", markup=False, highlight=False, soft_wrap=True)
    return 0


def _faults(specs: list[str]) -> tuple[Fault, ...]:
    from planhrc.sim.robot import Fault, FaultKind

    out = []
    for spec in specs:
        kind, _, rest = spec.partition("@")
        motion, _, fraction = rest.partition(":")
        try:
            out.append(Fault(FaultKind(kind), int(motion), float(fraction or 0.5)))
        except ValueError:
            kinds = ", ".join(k.value for k in FaultKind)
            raise InvalidValueError(
                f"--fault {spec!r} must read KIND@MOTION[:FRACTION] with KIND one of {kinds}"
            ) from None
    return tuple(out)


def cmd_ros_run(args: argparse.Namespace, console: Console) -> int:
    """``planhrc ros run [SCENARIO]``."""
    if importlib.util.find_spec("rclpy") is None:
        raise ExternalToolError(ROS_MISSING)
    from planhrc.app.episode import default_knowledge_base
    from planhrc.ros.network import DiscoveryRange, NetworkSettings, configure
    from planhrc.sim.scenario import load_scenario

    for name in ("speed", "camera_hz", "ack_timeout", "joint_states_hz"):
        if not getattr(args, name) > 0:
            flag = "--" + name.replace("_", "-")
            raise InvalidValueError(f"{flag} must be positive, got {getattr(args, name)}")
    scenario = load_scenario(args.scenario)
    if args.ignore_collisions:
        task = dataclasses.replace(scenario.task, geometry=None)
        scenario = dataclasses.replace(scenario, task=task)
    if args.world is not None:
        scenario = dataclasses.replace(scenario, world=args.world)
    faults = _faults(args.fault)
    world_for = None
    if scenario.world == "physics":
        scenario, world_for = _physics(scenario, faults, args)
    domain = args.domain_id
    if domain is None:
        text = os.environ.get("ROS_DOMAIN_ID", "") or "0"
        if not text.isdigit():
            raise InvalidValueError(f"ROS_DOMAIN_ID={text!r} is not a number; pass --domain-id")
        domain = int(text)
    settings = NetworkSettings(
        domain, DiscoveryRange(args.discovery_range), args.network == "loopback"
    )
    configure(os.environ, settings)  # before rclpy loads
    from planhrc.ros.system import RunOptions, run_nodes

    knowledge, kb_label = (
        default_knowledge_base(scenario) if args.kb == "auto" else (None, "memory")
    )
    opts = RunOptions(
        scenario,
        frozenset(graph.Node(n) for n in args.nodes),
        domain,
        args.namespace,
        args.speed,
        args.human == "script",
        faults,
        until_goal=not args.forever,
        time_limit_s=args.time_limit,
        camera_hz=args.camera_hz,
        images=args.camera == "image",
        ack_timeout_s=args.ack_timeout,
        joint_hz=args.joint_states_hz,
        knowledge=knowledge,
        world_for=world_for,
    )
    console.print(
        f"[bold]{scenario.name}[/]: {scenario.task.initial.describe()} → "
        f"{scenario.task.goal.describe()}; knowledge: {kb_label}; world: {scenario.world}; "
        f"network: {args.network}, ROS_AUTOMATIC_DISCOVERY_RANGE={args.discovery_range}"
    )
    if args.trace is not None:
        with args.trace.open("w") as stream:
            outcome = run_nodes(dataclasses.replace(opts, trace=stream), _log(console))
    else:
        outcome = run_nodes(opts, _log(console))
    console.print(f"{'goal holds' if outcome.reached else 'goal not held'}: {outcome.reason}")
    return 0 if outcome.reached or outcome.signalled else 1


def _physics(
    scenario: Scenario, faults: tuple[Fault, ...], args: argparse.Namespace
) -> tuple[Scenario, WorldFactory | None]:
    """The scenario placed in the physics cell (every process places it alike) and, when this
    process hosts the world, the cell's factory; one line naming what to install when MuJoCo,
    robosuite's assets or (for --camera image) an OpenGL backend is missing."""
    from planhrc.app.episode import physics_world, placed_in_cell

    scenario = dataclasses.replace(placed_in_cell(scenario), faults=scenario.faults + faults)
    world = "world" in args.nodes
    images = args.camera == "image"
    if not world and not (images and "perception" in args.nodes):
        return scenario, None  # markers over ROS: the core needs no MuJoCo
    from planhrc.sim.physics.assets import require_engine, robosuite_assets

    require_engine()
    robosuite_assets()
    if images:
        from planhrc.ros.camera import require_opencv

        require_opencv()
        if world:
            from planhrc.sim.physics.camera import require_gl

            require_gl()
    return scenario, physics_world(scenario) if world else None


def _log(console: Console) -> Any:
    return lambda text: console.print(text, markup=False, highlight=False)
