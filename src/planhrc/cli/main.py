"""``planhrc``: plan, solve published or generated PDDL, benchmark, and run the demo."""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from planhrc.cli.parsing import ArgumentParser, add_geometry_options, csv_values

if TYPE_CHECKING:
    from rich.console import Console

#: What ``planhrc --help`` says first: plain text for a terminal (the docstring above has markup).
DESCRIPTION = (
    "planhrc: plan, solve published or generated PDDL, benchmark, perceive, and run cooperation "
    "scenarios and the demo. The specification is docs/spec.md."
)

#: The subcommands each ``planhrc.cli.cmd_*`` module registers: only the chosen command's module
#: is imported (``plan`` must not pay for OpenCV, ROS or the ontology). A test checks this table.
COMMAND_MODULES = {
    "bench": "cmd_bench",
    "planners": "cmd_bench",
    "dashboard": "cmd_dashboard",
    "ontology": "cmd_ontology",
    "perceive": "cmd_perceive",
    "perceive-render": "cmd_perceive",
    "perceive-bench": "cmd_perceive",
    "ros": "cmd_ros",
    "run": "cmd_run",
    "demo": "cmd_run",
    "soak": "cmd_run",
}


def _add_plan(sub: argparse._SubParsersAction[ArgumentParser]) -> None:
    p = sub.add_parser("plan", help="plan a rotation sequence for an object")
    p.add_argument("--links", type=int, required=True, help="number of links n")
    og = p.add_mutually_exclusive_group(required=True)
    og.add_argument("--orientations", type=int, help="|O|: angles of resolution 360/|O|")
    og.add_argument("--angles", type=csv_values, help="explicit angles of O, e.g. 30,45")
    p.add_argument("--init", type=csv_values, required=True, help="degrees per joint j1..jn")
    p.add_argument("--goal", type=csv_values, required=True, help="degrees per joint, * = any")
    p.add_argument("--frame", choices=["relative", "absolute"], default="relative")
    p.add_argument("--formulation", choices=["relative", "absolute"], default="relative")
    p.add_argument("--upstream", action="store_true", help="also allow upstream rotations")
    p.add_argument("--anchored", action="store_true", help="l0 is a fixture; j1 can turn")
    p.add_argument(
        "--limits",
        action="append",
        default=[],
        metavar="[jK=]LO:HI",
        help="joint limits in degrees (all of j2..jn, or jK=LO:HI for one joint); repeatable",
    )
    add_geometry_options(p)
    p.add_argument("--planner", default="builtin")
    p.add_argument("--timeout", type=float, default=300.0, help="seconds")
    p.add_argument("--out", type=Path, help="write domain.pddl, problem.pddl, plan.txt here")
    p.add_argument("--picture", type=Path, help="write a storyboard PNG/SVG of the plan")
    p.add_argument("--no-validate", action="store_true", help="skip VAL")
    p.add_argument(
        "--val-timeout", type=float, default=60.0, help="seconds for VAL (no verdict after it)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _add_solve(sub: argparse._SubParsersAction[ArgumentParser]) -> None:
    p = sub.add_parser("solve", help="solve a PDDL domain and problem (published ones too)")
    p.add_argument("domain", type=Path)
    p.add_argument("problem", type=Path)
    p.add_argument("--planner", default="builtin")
    p.add_argument("--timeout", type=float, default=300.0)
    p.add_argument("--out", type=Path, help="write the plan (IPC) and result.json here")
    p.add_argument("--no-validate", action="store_true")
    p.add_argument("--val-timeout", type=float, default=60.0, help="seconds for VAL")
    p.add_argument("--json", action="store_true")


def build_parser(argv: Sequence[str] | None = None) -> ArgumentParser:
    """The top-level parser (with only the chosen subcommand's module, when argv names one)."""
    parser = ArgumentParser(prog="planhrc", description=DESCRIPTION)
    from planhrc import __version__

    parser.add_argument("--version", action="version", version=f"planhrc {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=ArgumentParser)
    _add_plan(sub)
    _add_solve(sub)
    for module in _command_modules(_chosen(argv)):
        module.register(sub)
    return parser


def _chosen(argv: Sequence[str] | None) -> str | None:
    """The subcommand argv names (its first word that is not an option), if any."""
    return next((a for a in argv or () if not a.startswith("-")), None)


def _command_modules(chosen: str | None = None) -> list[Any]:
    """Subcommands contributed by ``planhrc.cli.cmd_*`` modules (each: register(sub), run(args, console))."""
    import planhrc.cli as pkg

    if chosen in ("plan", "solve"):
        return []
    if chosen in COMMAND_MODULES:
        names = [COMMAND_MODULES[chosen]]
    else:
        import pkgutil

        names = sorted(
            m.name for m in pkgutil.iter_modules(pkg.__path__) if m.name.startswith("cmd_")
        )
    return [importlib.import_module(f"planhrc.cli.{name}") for name in names]


class _LazyConsole:
    """A rich Console made on first use: ``plan --json`` never pays for importing rich."""

    def __init__(self) -> None:
        self._console: Console | None = None

    def __getattr__(self, name: str) -> Any:
        if self._console is None:
            from rich.console import Console

            self._console = Console(stderr=False)
        return getattr(self._console, name)


#: The commands whose machine-readable runs (``--json``) never import rich.
LIGHT_COMMANDS = ("plan", "solve", "perceive")


def _console(command: str) -> Console:
    if command in LIGHT_COMMANDS:
        return cast("Console", _LazyConsole())
    from rich.console import Console

    return Console(stderr=False)


def _warning_line(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    line: str | None = None,
) -> str:
    """A deprecated form of an input file, in one line; other warnings as Python shows them."""
    from planhrc.errors import DeprecatedInputWarning, shorten

    if issubclass(category, DeprecatedInputWarning):
        return shorten(f"planhrc: warning: {message}") + "\n"
    return _python_warning(message, category, filename, lineno, line)


_python_warning = warnings.formatwarning


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: every bad input ends in one line on stderr and exit code 2."""
    from planhrc.cli.guard import run_guarded

    warnings.formatwarning = _warning_line

    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv  # accepted anywhere on the line, not only before the subcommand
    argv = [a for a in argv if a != "--debug"]
    try:
        parser = build_parser(argv)
        args = parser.parse_args(argv)
    except KeyboardInterrupt:  # Ctrl-C while starting up: one line too
        sys.stderr.write("planhrc: interrupted by SIGINT\n")
        return 130
    console = _console(args.command)

    def handler() -> int:
        if args.command in ("plan", "solve") and not args.no_validate:
            # VAL will judge the plan: its supervisor starts now, beside the imports and planning
            from planhrc.planning.spare import prestart

            prestart(keep=False)  # one run: no spare after it
        run = getattr(args, "run", None)
        if run is None:  # plan and solve (the other commands' modules set their own)
            from planhrc.cli import commands

            run = getattr(commands, f"cmd_{args.command}")
        try:
            code: int = run(args, console)
            sys.stdout.flush()  # a closed pipe shows here, not at exit
        except BrokenPipeError:
            # The reader went away (`planhrc plan --json | head -c 100`): stop quietly, as Unix
            # tools do; stdout goes to /dev/null so the interpreter's final flush cannot fail.
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return 141  # 128 + SIGPIPE
        return code

    return run_guarded(args, handler, debug=debug)


if __name__ == "__main__":
    raise SystemExit(main())
