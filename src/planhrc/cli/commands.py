"""The subcommands' bodies: parse inputs into the model, plan, report."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from planhrc.cli.output import print_human, print_json, result_json, write_outputs
from planhrc.errors import InvalidValueError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.orientations import JointLimits, OrientationSet
from planhrc.model.rotation import MotionModel, replay
from planhrc.model.task import Formulation, PlanningTask
from planhrc.pddl.encoding import Encoding
from planhrc.planners.registry import get_planner
from planhrc.planning.service import plan_and_validate

if TYPE_CHECKING:
    from rich.console import Console

    from planhrc.model.physical import Geometry


def parse_limits(specs: list[str], n: int) -> list[JointLimits | None] | None:
    """Per-joint limits from ``--limits`` values: ``LO:HI`` for j2..jn, or ``jK=LO:HI``."""
    if not specs:
        return None
    limits: list[JointLimits | None] = [None] * n
    for spec in specs:
        if "=" in spec:
            joint, _, rng = spec.partition("=")
            try:
                k = int(joint.strip().lstrip("jJ"))
            except ValueError:
                raise InvalidValueError(f"--limits {spec!r}: {joint!r} is not a joint jK") from None
            if not 1 <= k <= n:
                raise InvalidValueError(f"--limits {spec!r}: joint j{k} is not in j1..j{n}")
            limits[k - 1] = JointLimits.parse(rng)
        else:
            lim = JointLimits.parse(spec)
            for k in range(2, n + 1):
                limits[k - 1] = lim
    return limits


def task_from_args(args: argparse.Namespace) -> PlanningTask:
    """The planning task the ``plan`` options describe."""
    if args.orientations is not None:
        o = OrientationSet.uniform(args.orientations)
    else:
        o = OrientationSet.from_angles(args.angles)
    obj = ArticulatedObject.chain(
        args.links,
        o,
        anchored=args.anchored,
        limits=parse_limits(args.limits, args.links),
        length=args.link_length,
        width=args.link_width,
    )
    frame = Frame(args.frame)
    init = Configuration.from_angles(obj, frame, args.init)
    goal = Goal.from_angles(obj, frame, args.goal)
    return PlanningTask(
        obj,
        init,
        goal,
        Formulation(args.formulation),
        MotionModel.for_object(obj, upstream=args.upstream),
        name="planhrc-task",
        geometry=geometry_from_args(args, obj.n),
    )


def geometry_from_args(args: argparse.Namespace, n: int) -> Geometry | None:
    """The physical model the options ask for, or None with ``--ignore-collisions``."""
    if args.ignore_collisions:
        return None
    from planhrc.model.physical import Geometry

    fold = args.max_fold
    if fold is not None and not 0 <= fold < 180:
        raise InvalidValueError(f"--max-fold must be in [0, 180) degrees, got {fold}")
    return Geometry(max_fold=(None, *([fold] * (n - 1))) if fold is not None else ())


def _run(encoding: Encoding, args: argparse.Namespace, console: Console) -> int:
    backend = get_planner(args.planner)
    result = plan_and_validate(
        encoding, backend, args.timeout, not args.no_validate, args.val_timeout
    )
    if args.out is not None:
        write_outputs(args.out, result, encoding)
    picture = getattr(args, "picture", None)
    task = encoding.task
    if picture is not None and result.has_plan and task is not None:
        from planhrc.viz.storyboard import draw_storyboard

        states = replay(task.initial, result.plan)
        draw_storyboard(
            states,
            [None, *result.plan],
            picture,
            title=task.goal.describe(),
            geometry=task.geometry,
        )
    if args.json:
        print_json(result_json(result, encoding))
    else:
        print_human(result, encoding, console)
    if result.status.solved:
        return 0 if result.valid is not False and result.feasible is not False else 1
    return 1


def cmd_plan(args: argparse.Namespace, console: Console) -> int:
    """``planhrc plan``."""
    return _run(Encoding.native(task_from_args(args)), args, console)


def cmd_solve(args: argparse.Namespace, console: Console) -> int:
    """``planhrc solve DOMAIN PROBLEM``."""
    from planhrc.pddl.reading import load_any

    return _run(load_any(args.domain, args.problem), args, console)
