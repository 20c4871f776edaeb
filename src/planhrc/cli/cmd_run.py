"""``planhrc run``, ``planhrc demo`` and ``planhrc soak``: the cooperation loop, simulated."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.live import Live
from rich.progress import Progress
from rich.table import Table

from planhrc.app.episode import (
    CAMERA_LABEL,
    attach_stills,
    build_episode,
    default_knowledge_base,
    ontology_knowledge_base,
)
from planhrc.cli.cmd_dashboard import add_live_options, run_live
from planhrc.cli.rundir import RunPlan, apply_overrides, fresh_run, open_trace, resumed_run
from planhrc.errors import InvalidValueError, UnsupportedError
from planhrc.execution.trace import Decision, DecisionKind
from planhrc.formats import VERSIONS, stamped
from planhrc.knowledge.base import KnowledgeBase, MemoryKnowledgeBase
from planhrc.locks import exclusive
from planhrc.planning.signals import signal_name
from planhrc.sim.episode import Episode, EpisodeSummary
from planhrc.sim.scenario import WORLDS, Scenario, shipped_scenarios

_COLOURS = {
    DecisionKind.EXECUTE: "green",
    DecisionKind.RESUME: "cyan",
    DecisionKind.REPLAN: "yellow",
    DecisionKind.RESTORE: "magenta",
    DecisionKind.WAIT: "red",
    DecisionKind.GOAL_REACHED: "bold green",
    DecisionKind.PLAN: "blue",
}


_IGNORE = "the paper's abstract model: plan and run with no geometry (default: contact-free)"


def _episode_options(p: argparse.ArgumentParser, out: bool) -> None:
    if out:
        p.add_argument("--out", type=Path, help="directory for trace.jsonl, storyboard, summary")
    p.add_argument("--seed", type=int, help="override the scenario's seed")
    p.add_argument("--kb", choices=["auto", "memory", "ontology"], default="auto")
    p.add_argument("--perception", choices=["auto", "simulated", "camera"])
    p.add_argument(
        "--world",
        choices=list(WORLDS),
        help="kinematic (the paper's model, default) or physics (Baxter in MuJoCo: the "
        "physics extra)",
    )
    p.add_argument(
        "--video",
        type=Path,
        metavar="FILE",
        help="with --world physics: a video of the run (.mp4, .webp or .gif), simulated time",
    )
    p.add_argument(
        "--camera",
        choices=["overhead", "head"],
        default="overhead",
        help="the physics camera the video shows (default overhead)",
    )
    p.add_argument("--quiet", action="store_true", help="no live progress, only the summary")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--ignore-collisions", action="store_true", help=_IGNORE)


def register(sub: Any) -> None:
    """Add ``run`` and ``soak``, and take over ``demo``."""
    p = sub.add_parser("run", help="run a cooperation scenario on the simulated robot")
    p.add_argument(
        "scenario",
        nargs="?",
        help="a scenario YAML file or a shipped name: " + ", ".join(shipped_scenarios()),
    )
    _episode_options(p, out=True)
    p.add_argument("--db", type=Path, help="keep the ontology knowledge base in this SQLite file")
    p.add_argument("--resume", type=Path, metavar="DIR", help="continue a killed run in DIR")
    p.add_argument("--overwrite", action="store_true", help="replace an unfinished run in --out")
    add_live_options(p)
    p.set_defaults(run=cmd_run)
    demo = sub.choices.get("demo")
    if demo is None:
        demo = sub.add_parser("demo", help="the 5-link wooden object with a human intervention")
        demo.add_argument("--out", type=Path, default=Path("planhrc-demo"))
    _episode_options(demo, out=False)
    add_live_options(demo)
    demo.set_defaults(run=cmd_demo)
    s = sub.add_parser("soak", help="many random episodes with faults and interventions")
    s.add_argument("--episodes", type=int, default=100)
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--no-validate", action="store_true", help="skip VAL on every plan")
    s.add_argument("--json", action="store_true", help="print the report as one JSON object")
    s.add_argument("--out", type=Path, help="write one JSON line per episode here")
    s.add_argument("--ignore-collisions", action="store_true", help=_IGNORE)
    s.add_argument(
        "--world",
        choices=list(WORLDS),
        default="kinematic",
        help="the world of every episode: kinematic (default) or physics (Baxter in MuJoCo)",
    )
    s.add_argument(
        "--perception",
        choices=["simulated", "camera"],
        default="simulated",
        help="how every episode perceives: simulated (default: the truth with noise) or camera "
        "(rendered images through ArUco; in physics the head camera, its frames held against "
        "MuJoCo's truth in the summary)",
    )
    s.set_defaults(run=cmd_soak)


def _knowledge(
    args: argparse.Namespace, scenario: Scenario, db: Path | None = None
) -> tuple[KnowledgeBase, str]:
    if db is not None:
        from planhrc.ontology.kb import OntologyKnowledgeBase

        task = scenario.task
        kb = OntologyKnowledgeBase(task.object, db, formulation=task.formulation, motion=task.moves)
        return kb, f"ontology (owlready2, {db})"
    if args.kb == "memory":
        return MemoryKnowledgeBase(scenario.task.formulation), "memory (asked for)"
    if args.kb == "ontology":
        try:
            return ontology_knowledge_base(scenario), "ontology (owlready2)"
        except ImportError as exc:
            raise UnsupportedError(
                f"--kb ontology: the ontology is not available (pip install planhrc[ontology]): {exc}"
            ) from None
    return default_knowledge_base(scenario)


def cmd_run(args: argparse.Namespace, console: Console) -> int:
    """``planhrc run SCENARIO`` or ``planhrc run --resume DIR``."""
    if (args.scenario is None) == (args.resume is None):
        raise InvalidValueError("give a SCENARIO (a file or a shipped name) or --resume DIR")
    if args.resume is not None:
        if args.out is not None or args.db is not None or args.seed is not None:
            raise InvalidValueError("--resume DIR continues a run as it was: no --out/--db/--seed")
        return _run_scenario(resumed_run(args.resume), args, console)
    return _run_scenario(fresh_run(args, args.out), args, console)


def cmd_demo(args: argparse.Namespace, console: Console) -> int:
    """``planhrc demo``: the shipped ``demo`` scenario end to end."""
    args.scenario, args.overwrite = "demo", True
    return _run_scenario(fresh_run(args, Path(args.out)), args, console)


def _run_scenario(plan: RunPlan, args: argparse.Namespace, console: Console) -> int:
    scenario, out = apply_overrides(plan.scenario, plan.record), plan.out
    store = exclusive(plan.db, "the knowledge base") if plan.db else contextlib.nullcontext()
    with store, open_trace(plan) as (stream, plan):
        scenario = dataclasses.replace(scenario, script=plan.scenario.script)
        args.kb = plan.record.get("kb") or args.kb
        kb, kb_label = _knowledge(args, scenario, plan.db)
        start = None
        if plan.resume is not None:
            point = plan.resume
            start = (point.pose, point.time)
            resumed = {
                "event": "resume",
                "schema_version": VERSIONS["trace"],  # of the lines after it
                "t": round(point.time, 6),
                "after_events": point.events,
            }
            stream.write(json.dumps(resumed) + "\n")
        if getattr(args, "dashboard", False):  # the page shows the run; Ctrl-C ends it
            if start is not None:
                raise InvalidValueError("--dashboard cannot continue a run (--resume); drop one")
            episode, summary = run_live(scenario, kb, kb_label, stream, out, args, console)
            episode.trace.add({"event": "summary", **summary.as_dict()})
        else:
            if args.video is not None and scenario.world != "physics":
                raise InvalidValueError("--video needs --world physics (a camera in the cell)")
            episode = build_episode(
                scenario, kb, stream=stream, knowledge_label=kb_label, start=start
            )
            video = _attach_video(episode, args) if args.video is not None else None
            if scenario.world == "physics":
                attach_stills(episode)
            if not args.quiet and not args.json:
                console.print(
                    f"[bold]{scenario.name}[/]: {scenario.task.initial.describe()} → "
                    f"{scenario.task.goal.describe()}; knowledge: {kb_label}; "
                    f"perception: {episode.perceiver_label}; world: {episode.world_label}"
                    + (f"; resumed at t={start[1]:.1f} s" if start else "")
                )
            try:
                summary = _drive(episode, console, live=not args.quiet and not args.json)
            except KeyboardInterrupt as stop:  # SIGINT/SIGTERM/SIGHUP: the trace says so
                name = signal_name(stop)
                episode.trace.add(
                    {"event": "interrupted", "signal": name, "t": episode.world.now()}
                )
                _write_summary(out, episode.summary(f"interrupted by {name}"), True, plan)
                raise
            episode.trace.add({"event": "summary", **summary.as_dict()})
            if video is not None:
                written = video.close()
                if written is not None and not args.json:
                    console.print(f"wrote {written} ({video.count} frames, simulated time)")
    picture = _storyboard(episode, out / "storyboard.png")
    _write_summary(out, summary, False, plan)
    if args.json:
        print(json.dumps(stamped("summary", {**summary.as_dict(), "out": str(out)})))
    else:
        _print_summary(summary, console)
        console.print(f"wrote {out}/trace.jsonl, {picture} and {out}/summary.json")
    return 0 if summary.reached else 1


def _attach_video(episode: Episode, args: argparse.Namespace) -> Any:
    """A recorder of the physics world's camera, stepping with the world."""
    from planhrc.sim.physics.camera import Renderer
    from planhrc.sim.physics.video import VideoRecorder, check_video_path
    from planhrc.sim.physics.world import PhysicsWorld

    check_video_path(args.video)
    world = episode.world
    assert isinstance(world, PhysicsWorld)
    if world.renderer is None:
        world.renderer = Renderer(world.engine)
    cell = world.engine.cell
    mount = cell.head if args.camera == "head" else cell.overhead
    recorder = VideoRecorder(world, world.renderer, mount, args.video, label=episode.scenario.name)
    world.observers.append(recorder)
    return recorder


def _write_summary(out: Path, s: EpisodeSummary, interrupted: bool, plan: RunPlan) -> None:
    data = stamped("summary", {**s.as_dict(), "interrupted": interrupted})
    data["resumed_at_s"] = None if plan.resume is None else round(plan.resume.time, 6)
    tmp = out / "summary.json.tmp"
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    os.replace(tmp, out / "summary.json")  # never a half-written summary


def _drive(episode: Episode, console: Console, live: bool) -> EpisodeSummary:
    if not live:
        return episode.run()
    status = Table.grid(padding=(0, 1))

    def view(d: Decision) -> Table:
        g = Table.grid(padding=(0, 1))
        g.add_row("[dim]t[/]", f"{d.time:7.1f} s")
        g.add_row(
            "[dim]decision[/]", d.kind.value + (f" a{d.step + 1}" if d.step is not None else "")
        )
        g.add_row("[dim]state[/]", d.state.describe() if d.state else "uncertain")
        g.add_row("[dim]goal[/]", episode.scenario.task.goal.describe())
        return g

    with Live(status, console=console, transient=True, refresh_per_second=8) as display:

        def on_step(d: Decision) -> None:
            if d.kind is not DecisionKind.MONITOR:
                colour = _COLOURS.get(d.kind, "white")
                display.console.print(f"[{colour}]{d.describe()}[/]")
            display.update(view(d))

        return episode.run(on_step)


def _storyboard(episode: Episode, path: Path) -> Path:
    from planhrc.viz.storyboard import draw_storyboard

    frames = episode.frames
    if len(frames) > 24:
        frames = frames[:12] + frames[-12:]
    stills = episode.stills
    return draw_storyboard(
        [f.config for f in frames],
        [f.step for f in frames],
        path,
        title=f"{episode.scenario.name}: goal {episode.scenario.task.goal.describe()}",
        captions=[f.caption for f in frames],
        geometry=episode.scenario.task.geometry,
        images=None if stills is None else [stills.image_for(f.config, f.time) for f in frames],
    )


def _print_summary(s: EpisodeSummary, console: Console) -> None:
    camera = s.perceiver == CAMERA_LABEL
    verdict = "[green]goal reached and held[/]" if s.reached else f"[red]{s.end_reason}[/]"
    table = Table("", "value", show_header=False)
    table.add_row("outcome", verdict)
    table.add_row("simulated time", f"{s.sim_time_s:.1f} s (wall {s.wall_s:.2f} s)")
    table.add_row("robot motions", f"{s.motions} ({s.steps_executed} steps; optimum {s.optimum})")
    table.add_row("human interventions", str(s.human_events))
    if s.physical:
        table.add_row("feasible plans", f"{s.feasible_plans}/{s.plans}")
        table.add_row("contacts", f"{s.contacts} (conflicts refused: {s.conflicts})")
    else:
        table.add_row("feasibility", "ignored (the paper's abstract model)")
    if s.physics is not None:
        c = s.physics["contacts"]
        table.add_row(
            "world", s.world + (f" [red]{s.physics['failure']}[/]" if s.physics["failure"] else "")
        )
        table.add_row(
            "physics contacts",
            f"link-link {c['link-link']}, arm-arm {c['arm-arm']}, arm-object {c['arm-object']}, "
            f"arm-table {c['arm-table']}; highest lift {c['max_lift_mm']:.1f} mm",
        )
        table.add_row("joint error", f"{s.physics['max_joint_error_deg']:.2f} deg at most (MuJoCo)")
    table.add_row("decisions", ", ".join(f"{k} {v}" for k, v in s.decisions.items() if v))
    table.add_row(
        "time per decision",
        f"mean {s.decision_ms_mean:.2f} ms, median {s.decision_ms_median:.2f} ms, "
        f"p95 {s.decision_ms_p95:.2f} ms, max {s.decision_ms_max:.2f} ms"
        + ("; the simulator's rendering of the images not counted" if camera else ""),
    )
    table.add_row("knowledge", s.knowledge)
    table.add_row("perception", s.perceiver)
    console.print(table)


def _soak_needs(world: str, perception: str) -> None:
    """Raise one line naming what to install when the soak's world or perception cannot run."""
    if perception == "camera":
        from planhrc.perception import camera_missing

        missing = camera_missing()
        if missing is not None:
            raise UnsupportedError(
                f"--perception camera needs {missing}: pip install 'planhrc[camera]'"
            )
    if world == "physics":
        from planhrc.sim.physics.assets import require_engine, robosuite_assets

        require_engine()
        robosuite_assets()
        if perception == "camera":
            from planhrc.sim.physics.camera import require_gl

            require_gl()


def cmd_soak(args: argparse.Namespace, console: Console) -> int:
    """``planhrc soak --episodes N --seed S``."""
    from planhrc.sim.soak import Skipped, run_soak

    _soak_needs(args.world, args.perception)  # one line now, not a crash in every episode
    stream = args.out.open("w") if args.out else None
    try:
        with Progress(console=console, transient=True, disable=args.json) as progress:
            bar = progress.add_task("soak", total=args.episodes)

            def tick(i: int, outcome: EpisodeSummary | Skipped) -> None:
                if stream is not None:
                    stream.write(json.dumps({"episode": i, **outcome.as_dict()}) + "\n")
                    stream.flush()  # each episode kept as it ends (a stopped soak loses none)
                progress.advance(bar)

            report = run_soak(
                args.episodes,
                args.seed,
                not args.no_validate,
                tick,
                not args.ignore_collisions,
                args.world,
                build_episode if args.world == "physics" or args.perception == "camera" else None,
                args.perception,
            )
    finally:
        if stream is not None:
            stream.close()
    totals = report.totals()
    data = {
        "episodes": report.episodes,
        "reachable": report.reachable,
        "reached_of_reachable": report.reached_reachable,
        "reached_rate": report.reached_reachable / report.reachable if report.reachable else 1.0,
        "unreachable_reached": report.unreachable_reached,
        "crashed": report.crashed,
        "refused": report.refused,
        "physical": not args.ignore_collisions,
        "world": args.world,
        "perception": args.perception,
        "physics": report.physics(),
        "contacts": report.contacts,
        "conflicts": report.conflicts,
        "wall_s": round(report.wall_s, 3),
        **{k: round(v, 4) for k, v in totals.items()},
        "missed": report.missed[:20],
        "crashes": report.crashes[:20],
        "refusals": report.refusals[:20],
    }
    if args.json:
        print(json.dumps(stamped("soak", data)))
    else:
        table = Table("measure", "value")
        rows = dict(data)
        for k, v in (rows.pop("physics", None) or {}).items():
            rows[f"physics: {k}"] = v
        for k, v in rows.items():
            if k not in ("missed", "crashes", "refusals"):
                table.add_row(k, f"{v:.4g}" if isinstance(v, float) else str(v))
        console.print(table)
        for line in report.missed[:20] + report.crashes[:20]:
            console.print(f"[red]{line}[/]")
        for line in report.refusals[:20]:
            console.print(f"[yellow]refused: {line}[/]")
    ok = report.crashed == 0 and report.reached_reachable == report.reachable
    ok = ok and report.contacts == 0
    return 0 if ok else 1
