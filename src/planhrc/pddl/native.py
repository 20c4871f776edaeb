"""The paper's two formulations as generated PDDL (Figures 6 and 7, SPEC §3) and their vocabulary.

Defaults reproduce the paper: the relative domain is Figure 6; the absolute domain is Figure 7
with its misprint fixed (the second effect is (HasOrientation ?o2 ?j1)) and a static
``(Moves ?l ?j)`` so that only physical rotations are admitted (as printed, ?l1 could be the
upstream link, which has no Affected facts, and one link would turn alone). Options add
upstream rotations (``RotateUpstream*`` actions) and joint limits (``InRange`` facts).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from planhrc.errors import PDDLError
from planhrc.model.rotation import Direction, MovingSide, Rotation
from planhrc.pddl.actions import GroundAction, StateView
from planhrc.pddl.names import joint_name, link_name, orientation_name
from planhrc.planning.task import Formulation, PlanningTask

ACTION_NAMES = {
    (Direction.CLOCKWISE, MovingSide.DOWNSTREAM): "rotateclockwise",
    (Direction.ANTICLOCKWISE, MovingSide.DOWNSTREAM): "rotateanticlockwise",
    (Direction.CLOCKWISE, MovingSide.UPSTREAM): "rotateupstreamclockwise",
    (Direction.ANTICLOCKWISE, MovingSide.UPSTREAM): "rotateupstreamanticlockwise",
}
_PRETTY = {
    "rotateclockwise": "RotateClockwise",
    "rotateanticlockwise": "RotateAntiClockwise",
    "rotateupstreamclockwise": "RotateUpstreamClockwise",
    "rotateupstreamanticlockwise": "RotateUpstreamAntiClockwise",
}


@dataclass(frozen=True)
class DomainOptions:
    """What changes the generated domain: the formulation, upstream rotations, joint limits."""

    formulation: Formulation
    upstream: bool = False
    bounded: bool = False

    @classmethod
    def of(cls, task: PlanningTask) -> DomainOptions:
        """The options a task needs."""
        return cls(task.formulation, task.moves.has_upstream, task.object.bounded)


def _ord(a: str, b: str, sign: int) -> str:
    return f"(OrientationOrd {a} {b})" if sign > 0 else f"(OrientationOrd {b} {a})"


def _forall(sign: int, exclude_self: bool) -> str:
    cond = "(Affected ?j2 ?l1 ?j1)" + (" (not (= ?j2 ?j1))" if exclude_self else "")
    return (
        "(forall (?j2 - Joint ?o3 ?o4 - Orientation)\n"
        f"      (when (and {cond} (HasOrientation ?o3 ?j2) {_ord('?o3', '?o4', sign)})\n"
        "        (and (not (HasOrientation ?o3 ?j2)) (HasOrientation ?o4 ?j2))))"
    )


def _action(name: str, params: str, pre: list[str], eff: list[str]) -> str:
    return (
        f"  (:action {name}\n"
        f"    :parameters ({params})\n"
        "    :precondition (and\n      " + "\n      ".join(pre) + ")\n"
        "    :effect (and\n      " + "\n      ".join(eff) + "))\n"
    )


def _relative_actions(opts: DomainOptions) -> list[str]:
    out = []
    for sign, direction in ((1, Direction.CLOCKWISE), (-1, Direction.ANTICLOCKWISE)):
        pre = [
            "(Connected ?j1 ?l1)",
            "(Connected ?j1 ?l2)",
            "(not (= ?l1 ?l2))",
            "(HasOrientation ?o1 ?j1)",
            _ord("?o1", "?o2", sign),
        ]
        if opts.bounded:
            pre.append("(InRange ?j1 ?o2)")
        eff = ["(not (HasOrientation ?o1 ?j1))", "(HasOrientation ?o2 ?j1)"]
        params = "?l1 ?l2 - Link ?j1 - Joint ?o1 ?o2 - Orientation"
        out.append(
            _action(_PRETTY[ACTION_NAMES[direction, MovingSide.DOWNSTREAM]], params, pre, eff)
        )
        if not opts.upstream:
            continue
        # Upstream: the moving part l(k-1).. turns by the step: θr_1 += s, θr_k -= s.
        pre = [
            "(Upstream ?l1 ?j1)",
            "(Connected ?j1 ?l2)",
            "(not (= ?l1 ?l2))",
            "(Base ?j0)",
            "(not (= ?j1 ?j0))",
            "(HasOrientation ?o1 ?j1)",
            _ord("?o2", "?o1", sign),
            "(HasOrientation ?o3 ?j0)",
            _ord("?o3", "?o4", sign),
        ]
        if opts.bounded:
            pre += ["(InRange ?j1 ?o2)", "(InRange ?j0 ?o4)"]
        eff = [
            "(not (HasOrientation ?o1 ?j1))",
            "(HasOrientation ?o2 ?j1)",
            "(not (HasOrientation ?o3 ?j0))",
            "(HasOrientation ?o4 ?j0)",
        ]
        params = "?l1 ?l2 - Link ?j1 ?j0 - Joint ?o1 ?o2 ?o3 ?o4 - Orientation"
        out.append(_action(_PRETTY[ACTION_NAMES[direction, MovingSide.UPSTREAM]], params, pre, eff))
    return out


def _absolute_actions(opts: DomainOptions) -> list[str]:
    out = []
    for sign, direction in ((1, Direction.CLOCKWISE), (-1, Direction.ANTICLOCKWISE)):
        params = "?l1 ?l2 - Link ?j1 - Joint ?o1 ?o2 - Orientation"
        pre = [
            "(Connected ?j1 ?l1)",
            "(Connected ?j1 ?l2)",
            "(not (= ?l1 ?l2))",
            "(Moves ?l1 ?j1)",
            "(HasOrientation ?o1 ?j1)",
            _ord("?o1", "?o2", sign),
        ]
        if opts.bounded:
            params += " ?jh - Joint ?oh - Orientation"
            pre += ["(Precedes ?jh ?j1)", "(HasOrientation ?oh ?jh)", "(InRange ?j1 ?oh ?o2)"]
        eff = ["(not (HasOrientation ?o1 ?j1))", "(HasOrientation ?o2 ?j1)", _forall(sign, True)]
        out.append(
            _action(_PRETTY[ACTION_NAMES[direction, MovingSide.DOWNSTREAM]], params, pre, eff)
        )
        if not opts.upstream:
            continue
        # Upstream about jk: l(k-1) and every link before it turn; θa_k stays.
        params = "?l1 ?l2 - Link ?j1 - Joint"
        pre = [
            "(Connected ?j1 ?l1)",
            "(Connected ?j1 ?l2)",
            "(not (= ?l1 ?l2))",
            "(MovesUpstream ?l1 ?j1)",
        ]
        if opts.bounded:
            params += " ?jm ?jb ?jr - Joint ?om1 ?om2 ?oh ?ob1 ?ob2 ?oref - Orientation"
            pre += [
                "(Precedes ?jm ?j1)",
                "(HasOrientation ?om1 ?jm)",
                _ord("?om1", "?om2", sign),
                "(HasOrientation ?oh ?j1)",
                "(InRange ?j1 ?om2 ?oh)",
                "(Base ?jb)",
                "(Precedes ?jr ?jb)",
                "(HasOrientation ?ob1 ?jb)",
                _ord("?ob1", "?ob2", sign),
                "(HasOrientation ?oref ?jr)",
                "(InRange ?jb ?oref ?ob2)",
            ]
        eff = [_forall(sign, False)]
        out.append(_action(_PRETTY[ACTION_NAMES[direction, MovingSide.UPSTREAM]], params, pre, eff))
    return out


def generate_domain(opts: DomainOptions) -> str:
    """The PDDL domain for a formulation and options."""
    rel = opts.formulation is Formulation.RELATIVE
    reqs = ":strips :typing :equality :negative-preconditions"
    preds = [
        "(Connected ?j - Joint ?l - Link)",
        "(HasOrientation ?o - Orientation ?j - Joint)",
        "(OrientationOrd ?o1 ?o2 - Orientation)",
    ]
    if rel:
        if opts.upstream:
            preds += ["(Base ?j - Joint)", "(Upstream ?l - Link ?j - Joint)"]
        if opts.bounded:
            preds.append("(InRange ?j - Joint ?o - Orientation)")
        actions = _relative_actions(opts)
    else:
        reqs += " :conditional-effects"
        preds += ["(Affected ?j2 - Joint ?l - Link ?j1 - Joint)", "(Moves ?l - Link ?j - Joint)"]
        if opts.upstream:
            preds.append("(MovesUpstream ?l - Link ?j - Joint)")
        if opts.bounded:
            preds += [
                "(Precedes ?jp ?j - Joint)",
                "(InRange ?j - Joint ?oprev ?onext - Orientation)",
            ]
            if opts.upstream:
                preds.append("(Base ?j - Joint)")
        actions = _absolute_actions(opts)
    suffix = ("-upstream" if opts.upstream else "") + ("-bounded" if opts.bounded else "")
    return (
        f"(define (domain articulated-object-{opts.formulation.value}{suffix})\n"
        f"  (:requirements {reqs})\n"
        "  (:types Link Joint Orientation)\n"
        "  (:predicates\n    " + "\n    ".join(preds) + ")\n" + "".join(actions) + ")\n"
    )


def _domain_name(task: PlanningTask) -> str:
    opts = DomainOptions.of(task)
    suffix = ("-upstream" if opts.upstream else "") + ("-bounded" if opts.bounded else "")
    return f"articulated-object-{opts.formulation.value}{suffix}"


def generate_problem(task: PlanningTask) -> str:
    """The PDDL problem: topology, orientation order, initial and goal state (and static facts)."""
    obj, moves, opts = task.object, task.moves, DomainOptions.of(task)
    n, o = obj.n, obj.orientations
    m = o.size
    rel = task.formulation is Formulation.RELATIVE
    names = [orientation_name(a) for a in o.angles]
    first_link = 0 if obj.anchored else 1
    links = [link_name(k) for k in range(first_link, n + 1)]
    use_j0 = not rel and opts.bounded
    joints = [joint_name(k) for k in range(0 if use_j0 else 1, n + 1)]
    facts: list[str] = []
    order = [(i, i + 1) for i in range(m - 1)] + ([(m - 1, 0)] if o.circular else [])
    facts += [f"(OrientationOrd {names[a]} {names[b]})" for a, b in order]
    if obj.anchored:
        facts.append(f"(Connected j1 {link_name(0)})")
    facts.append("(Connected j1 l1)")
    for k in range(2, n + 1):
        facts += [
            f"(Connected {joint_name(k)} {link_name(k - 1)})",
            f"(Connected {joint_name(k)} {link_name(k)})",
        ]
    state = task.initial.to(task.formulation.frame)
    facts += [
        f"(HasOrientation {names[i]} {joint_name(k)})" for k, i in enumerate(state.indices, 1)
    ]
    if rel:
        if opts.upstream:
            facts.append("(Base j1)")
            facts += [
                f"(Upstream {link_name(k - 1)} {joint_name(k)})" for k in sorted(moves.upstream)
            ]
        if opts.bounded:
            for k in range(1, n + 1):
                rng = obj.ranges[k - 1]
                facts += [f"(InRange {joint_name(k)} {names[i]})" for i in rng.positions]
    else:
        for k in sorted(moves.downstream):
            facts.append(f"(Moves {link_name(k)} {joint_name(k)})")
            facts += [
                f"(Affected {joint_name(j)} {link_name(k)} {joint_name(k)})"
                for j in range(k + 1, n + 1)
            ]
        for k in sorted(moves.upstream):
            facts.append(f"(MovesUpstream {link_name(k - 1)} {joint_name(k)})")
            facts += [
                f"(Affected {joint_name(j)} {link_name(k - 1)} {joint_name(k)})"
                for j in range(1, k)
            ]
        if opts.bounded:
            facts.append(f"(HasOrientation {names[0]} j0)")
            if opts.upstream:
                facts.append("(Base j1)")
            for k in range(1, n + 1):
                facts.append(f"(Precedes {joint_name(k - 1)} {joint_name(k)})")
                rng = obj.ranges[k - 1]
                for a in range(m):
                    facts += [
                        f"(InRange {joint_name(k)} {names[a]} {names[(a + r) % m]})"
                        for r in rng.positions
                    ]
    goal = task.formulation_goal()
    goals = [
        f"(HasOrientation {names[t]} {joint_name(k)})"
        for k, t in enumerate(goal.targets, 1)
        if t is not None
    ]
    return (
        f"(define (problem {task.name})\n"
        f"  (:domain {_domain_name(task)})\n"
        "  (:objects\n"
        f"    {' '.join(links)} - Link\n"
        f"    {' '.join(joints)} - Joint\n"
        f"    {' '.join(names)} - Orientation)\n"
        "  (:init\n    " + "\n    ".join(facts) + ")\n"
        "  (:goal (and\n    " + "\n    ".join(goals) + ")))\n"
    )


@dataclass(frozen=True)
class NativeVocabulary:
    """Ground actions of the generated domains: ?l1 is the moving link, ?l2 the held one."""

    task: PlanningTask

    @cached_property
    def _names(self) -> list[str]:
        return [orientation_name(a) for a in self.task.object.orientations.angles]

    @cached_property
    def _bounded(self) -> bool:
        return self.task.object.bounded

    @cached_property
    def _links(self) -> list[str]:
        return [link_name(k) for k in range(self.task.object.n + 1)]

    @cached_property
    def _joints(self) -> list[str]:
        return [joint_name(k) for k in range(self.task.object.n + 1)]

    def render(self, rotation: Rotation, state: StateView) -> GroundAction:
        """The ground action for a step from a state (O(1) look-ups of the angles it names)."""
        obj = self.task.object
        names = self._names
        k, sign = rotation.joint, rotation.direction.sign
        name = ACTION_NAMES[rotation.direction, rotation.moving]
        down = rotation.moving is MovingSide.DOWNSTREAM
        links = self._links
        held = links[k - 1] if down else links[k]
        moving = links[k] if down else links[k - 1]
        jk = self._joints[k]
        if self.task.formulation is Formulation.RELATIVE:
            rk = state.relative(k)
            if down:
                nxt = obj.ranges[k - 1].step(rk, sign)
                assert nxt is not None
                return GroundAction(name, (moving, held, jk, names[rk], names[nxt]))
            r1 = state.relative(1)
            nk = obj.ranges[k - 1].step(rk, -sign)
            n1 = obj.ranges[0].step(r1, sign)
            assert nk is not None and n1 is not None
            up_args = (moving, held, jk, "j1", names[rk], names[nk], names[r1], names[n1])
            return GroundAction(name, up_args)
        m = obj.orientations.size
        if down:
            ak = state.absolute(k)
            args = [moving, held, jk, names[ak], names[(ak + sign) % m]]
            if self._bounded:
                prev = names[state.absolute(k - 1)] if k >= 2 else names[0]
                args += [joint_name(k - 1), prev]
            return GroundAction(name, tuple(args))
        args = [moving, held, jk]
        if self._bounded:
            am, a1 = state.absolute(k - 1), state.absolute(1)
            args += [joint_name(k - 1), "j1", "j0"]
            args += [names[am], names[(am + sign) % m], names[state.absolute(k)]]
            args += [names[a1], names[(a1 + sign) % m], names[0]]
        return GroundAction(name, tuple(args))

    def interpret(self, action: GroundAction) -> Rotation:
        """The rotation of a ground action of the generated domain."""
        found = [key for key, name in ACTION_NAMES.items() if name == action.name]
        if not found:
            raise PDDLError(
                f"action {action.name!r} is not one of the domain's: " + ", ".join(_PRETTY.values())
            )
        if len(action.args) < 3 or not action.args[2].startswith("j"):
            raise PDDLError(f"{action}: the third argument must be the joint")
        try:
            k = int(action.args[2][1:])
        except ValueError:
            raise PDDLError(f"{action}: {action.args[2]!r} is not a joint j1..jn") from None
        self.task.object.check_joint(k)
        direction, side = found[0]
        return Rotation(k, direction, side)
