"""``planhrc ontology``: the OWL knowledge base — plan into it, show, check with HermiT, export."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from planhrc.cli.parsing import add_geometry_options, csv_values
from planhrc.errors import InvalidValueError, UnsupportedError
from planhrc.locks import exclusive


def _object_options(p: Any, required: bool) -> None:
    p.add_argument("--links", type=int, required=required, help="number of links n")
    og = p.add_mutually_exclusive_group(required=required)
    og.add_argument("--orientations", type=int, help="|O|: angles of resolution 360/|O|")
    og.add_argument("--angles", type=csv_values, help="explicit angles of O, e.g. 30,45")
    p.add_argument("--anchored", action="store_true", help="l0 is a fixture; j1 can turn")
    p.add_argument("--limits", action="append", default=[], metavar="[jK=]LO:HI")


def register(sub: Any) -> None:
    """Add ``ontology plan|show|check|export``."""
    p = sub.add_parser("ontology", help="the OWL knowledge base (TBox, ABox, HermiT, RDF/XML)")
    osub = p.add_subparsers(dest="ontology_command", required=True, parser_class=type(p))
    q = osub.add_parser("plan", help="perceive an initial state, set a goal, store a plan")
    add_geometry_options(q)
    q.add_argument("--db", type=Path, required=True, help="the SQLite quadstore file")
    _object_options(q, required=True)
    q.add_argument("--init", type=csv_values, required=True, help="degrees per joint j1..jn")
    q.add_argument("--goal", type=csv_values, required=True, help="degrees per joint, * = any")
    q.add_argument("--frame", choices=["relative", "absolute"], default="relative")
    q.add_argument("--formulation", choices=["relative", "absolute"], default="relative")
    q.add_argument("--upstream", action="store_true")
    q.add_argument("--timeout", type=float, default=60.0, help="seconds for the feasible search")
    q.set_defaults(run=cmd_plan)
    s = osub.add_parser("show", help="object, perceived state, goal, plan, expected states")
    s.add_argument("--db", type=Path, required=True)
    s.add_argument(
        "--pddl", choices=["domain", "problem"], help="print the PDDL made from the TBox / ABox"
    )
    s.set_defaults(run=cmd_show)
    c = osub.add_parser("check", help="consistency by the DL reasoner HermiT (needs java)")
    c.add_argument("--db", type=Path, help="a stored knowledge base (else a new one in memory)")
    _object_options(c, required=False)
    c.add_argument(
        "--perceived",
        type=csv_values,
        metavar="jK=DEG,...",
        help="record this raw perception first, e.g. j1=0,j2=90,j2=180",
    )
    c.set_defaults(run=cmd_check)
    b = osub.add_parser("bench", help="time one perception update plus the compatibility checks")
    b.add_argument("--links", type=int, default=20)
    b.add_argument("--orientations", type=int, default=12)
    b.add_argument("--steps", type=int, default=40, help="plan length N")
    b.add_argument("--iterations", type=int, default=1000)
    b.add_argument("--formulation", choices=["relative", "absolute"], default="absolute")
    b.add_argument("--db", type=Path, help="benchmark an SQLite quadstore here (else in memory)")
    b.set_defaults(run=cmd_bench)
    e = osub.add_parser("export", help="write the TBox and ABox as one RDF/XML file")
    e.add_argument("out", type=Path)
    e.add_argument("--db", type=Path, help="a stored knowledge base (else the TBox of a new one)")
    _object_options(e, required=False)
    e.set_defaults(run=cmd_export)


def _open(args: argparse.Namespace, copy_to: Path | None = None) -> Any:
    """The knowledge base of ``--db`` (or of a copy of it), or a new one for the object options."""
    import sqlite3

    from planhrc.ontology.kb import OntologyKnowledgeBase

    if args.db is not None:
        _stored(args.db)
        path = args.db
        if copy_to is not None:
            with sqlite3.connect(args.db) as src, sqlite3.connect(copy_to) as dst:
                src.backup(dst)
            path = copy_to
        return OntologyKnowledgeBase(_object(args), path)
    if getattr(args, "links", None) is None:
        raise InvalidValueError("give --db FILE, or an object: --links N --orientations M")
    return OntologyKnowledgeBase(_object(args))


def _stored(path: Path) -> None:
    """An existing, non-empty quadstore of planhrc's, checked without changing it."""
    from planhrc.ontology.store import check_quadstore

    if not path.exists():
        raise InvalidValueError(f"--db {path} does not exist: give a knowledge base file")
    if path.is_file() and path.stat().st_size == 0:
        raise InvalidValueError(f"--db {path}: an empty file, not a knowledge base")
    check_quadstore(path)


def _object(args: argparse.Namespace) -> Any:
    from planhrc.cli.commands import parse_limits
    from planhrc.model.articulated import ArticulatedObject
    from planhrc.model.orientations import OrientationSet

    if getattr(args, "links", None) is None:
        return None
    if args.orientations is None and args.angles is None:
        raise InvalidValueError("give --orientations M or --angles A,B,...")
    o = (
        OrientationSet.uniform(args.orientations)
        if args.orientations is not None
        else OrientationSet.from_angles(args.angles)
    )
    limits = parse_limits(args.limits, args.links)
    return ArticulatedObject.chain(args.links, o, anchored=args.anchored, limits=limits)


def cmd_plan(args: argparse.Namespace, console: Console) -> int:
    """``planhrc ontology plan``: the built-in planner's plan of the ontology's PDDL (TBox domain,
    ABox problem) and its expected states into the KB."""
    from planhrc.cli.commands import task_from_args

    task = task_from_args(args)
    with exclusive(args.db, "the knowledge base"):
        return _plan_into(task, args, console)


def _plan_into(task: Any, args: argparse.Namespace, console: Console) -> int:
    """Plan the task into the knowledge base at ``args.db`` (held exclusively by the caller)."""
    from planhrc.ontology.kb import OntologyKnowledgeBase
    from planhrc.planning.backend import BuiltinPlanner

    kb = OntologyKnowledgeBase(
        task.object,
        args.db,
        formulation=task.formulation,
        motion=task.moves,
        ignore_collisions=task.geometry is None,
    )
    try:
        kb.set_goal(task.goal, task.formulation)
        kb.perceive(task.initial, 0.0)
        result = BuiltinPlanner().solve(kb.encoding(task), args.timeout)
        if not result.has_plan:
            raise UnsupportedError(f"no plan exists: {result.reason or result.status.value}")
        kb.store_plan(task.initial, result.plan, result.actions)
        console.print(
            f"{args.db}: plan of {len(kb.plan())} steps, {len(kb.expected())} expected states"
        )
    finally:
        kb.close()
    return 0


def cmd_show(args: argparse.Namespace, console: Console) -> int:
    """``planhrc ontology show``."""
    from planhrc.ontology.kb import OntologyKnowledgeBase

    _stored(args.db)
    kb = OntologyKnowledgeBase(None, args.db)
    try:
        if args.pddl == "domain":
            console.print(kb.domain_pddl(), markup=False, highlight=False)
            return 0
        if args.pddl == "problem":
            console.print(kb.problem_pddl(), markup=False, highlight=False)
            return 0
        _print_kb(kb, console)
    finally:
        kb.close()
    return 0


def _facts(state: frozenset[tuple[str, ...]]) -> str:
    """``j1=0 j2=90 …``: the orientation facts of a state, by joint."""
    facts = sorted((int(f[2][1:]), f[1]) for f in state if f[0] == "hasorientation")
    return " ".join(f"j{k}={o.removeprefix('angle').replace('_', '.')}" for k, o in facts)


def _print_kb(kb: Any, console: Console) -> None:
    obj = kb.object
    console.print(
        f"object: {obj.n} links, O = {obj.orientations.describe()}, "
        f"{'anchored' if obj.anchored else 'free'}; formulation {kb.formulation.value}"
    )
    console.print(f"perceived (state_c): {_facts(kb.current()) or '-'}")
    console.print(f"goal (state_g): {_facts(kb.goal_state()) or '-'}")
    if not kb.plan():
        console.print("plan: none")
        return
    at = kb.first_compatible()
    table = Table("step", "action (plan_c)", "expected state before")
    steps = kb.abox.read_steps(kb.abox.index.find("plan_c"))
    for j, step in enumerate(steps):
        table.add_row(str(j + 1), str(step), _facts(kb.expected()[j]))
    table.add_row("", "(end)", _facts(kb.expected()[-1]))
    console.print(table)
    where = "none" if at is None else f"se_{at + 1}"
    console.print(f"first expected state compatible with the perceived one: {where}")


def cmd_check(args: argparse.Namespace, console: Console) -> int:
    """``planhrc ontology check``: 0 when consistent, 1 when not (with the explanation)."""
    with tempfile.TemporaryDirectory() as tmp:
        # A --perceived check is a what-if: it runs on a copy and leaves the stored KB unchanged.
        copy = Path(tmp) / "what-if.sqlite3" if args.perceived else None
        kb = _open(args, copy)
        try:
            return _check(kb, args, console)
        finally:
            kb.close()


def _check(kb: Any, args: argparse.Namespace, console: Console) -> int:
    from planhrc.model.orientations import normalize, to_angle
    from planhrc.pddl.names import orientation_name

    if args.perceived:
        facts = []
        for item in args.perceived:
            joint, sep, deg = item.partition("=")
            if not sep:
                raise InvalidValueError(f"--perceived {item!r}: write jK=DEGREES")
            angle = normalize(to_angle(deg))
            facts.append(("hasorientation", orientation_name(angle), joint.strip().lower()))
        kb.perceive_facts(facts, 0.0)
    verdict = kb.check()
    console.print(verdict.explain(), markup=False, highlight=False)
    return 0 if verdict.consistent else 1


def cmd_bench(args: argparse.Namespace, console: Console) -> int:
    """``planhrc ontology bench``: the live loop's knowledge-base cost per perception."""
    from planhrc.model.task import Formulation
    from planhrc.ontology.bench import time_loop

    if args.db is not None and args.db.exists():
        raise InvalidValueError(f"{args.db} exists; the benchmark creates a new knowledge base")
    if args.steps < 1 or args.iterations < 1:
        raise InvalidValueError("--steps and --iterations must be at least 1")
    timing = time_loop(
        args.links,
        args.orientations,
        args.steps,
        args.iterations,
        Formulation(args.formulation),
        args.db,
    )
    where = f"SQLite {args.db}" if args.db else "in memory"
    console.print(f"{timing.describe()}; {args.formulation}, {where}")
    return 0


def cmd_export(args: argparse.Namespace, console: Console) -> int:
    """``planhrc ontology export``: RDF/XML, checked by parsing it back with rdflib."""
    import rdflib

    if args.db is None and getattr(args, "links", None) is None:
        args.links, args.orientations = 1, 3  # the TBox with a minimal ABox
    kb = _open(args)
    try:
        out = kb.export(args.out)
    finally:
        kb.close()
    graph = rdflib.Graph().parse(out, format="xml")
    console.print(f"wrote {out}: {len(graph)} triples (RDF/XML)")
    return 0
