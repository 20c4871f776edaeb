"""The one description of the formulations (Figures 6–7, docs/spec.md §3) and of a task's facts.

Everything the generated domains say lives here as data: the predicates (``PREDICATES``), the
action schemas of each formulation and option (``describe_domain``) and the ground facts of a
task (``init_facts``, ``static_facts``, ``goal_facts``). The PDDL text, the TBox's schemas, the
ABox's facts and the normative precondition checks are all derived from it. Facts are the core's
tuples: the predicate's PDDL name in lower case, then its arguments in PDDL order.

Defaults reproduce the paper: the relative domain is Figure 6; the absolute domain is Figure 7
with its misprint fixed (the second effect is (HasOrientation ?o2 ?j1)) and a static
``(Moves ?l ?j)`` so that only physical rotations are admitted. Options add upstream rotations
(``RotateUpstream*``) and joint limits (``InRange`` facts).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from functools import lru_cache

from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Goal
from planhrc.model.orientations import OrientationSet
from planhrc.model.rotation import MotionModel
from planhrc.model.task import Formulation, PlanningTask
from planhrc.pddl.names import ACTIONS, joint_name, link_name, orientation_name
from planhrc.pddl.schema import (
    ActionSchema,
    Conditional,
    DomainDescription,
    Literal,
    PredicateDecl,
    neg,
    pos,
)

Fact = tuple[str, ...]

#: Every predicate of every generated domain; a domain declares those its schemas use, in this
#: order. The first four are the paper's (eq. 8–10, 14); the rest are the options' statics.
PREDICATES = (
    PredicateDecl("Connected", "?j - Joint ?l - Link", note="eq. 8", paper=True),
    PredicateDecl(
        "HasOrientation", "?o - Orientation ?j - Joint", owl_args=(2, 1), note="eq. 9", paper=True
    ),
    PredicateDecl("OrientationOrd", "?o1 ?o2 - Orientation", note="eq. 10", paper=True),
    PredicateDecl("Affected", "?j2 - Joint ?l - Link ?j1 - Joint", note="eq. 14", paper=True),
    PredicateDecl("Moves", "?l - Link ?j - Joint", note="link turning about jk"),
    PredicateDecl("MovesUpstream", "?l - Link ?j - Joint", note="upstream rotations"),
    PredicateDecl("Precedes", "?jp ?j - Joint", note="j(k-1), jk"),
    PredicateDecl(
        "InRange",
        "?j - Joint ?oprev ?onext - Orientation",
        owl_class="InRangeAfter",
        note="absolute joint limits: jk may take arg3 when j(k-1) has arg2",
    ),
    PredicateDecl("Base", "?j - Joint", note="the base joint j1"),
    PredicateDecl("Upstream", "?l - Link ?j - Joint", note="upstream link"),
    PredicateDecl("InRange", "?j - Joint ?o - Orientation", note="relative joint limits"),
)
_SPELLING = {(p.name.lower(), p.arity): p.name for p in PREDICATES}


#: The rotation actions: (clockwise?, upstream?) → name.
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

    @property
    def key(self) -> str:
        """``relative-upstream-bounded``: names the domain (and its ontology individuals)."""
        suffix = ("-upstream" if self.upstream else "") + ("-bounded" if self.bounded else "")
        return self.formulation.value + suffix

    @property
    def domain_name(self) -> str:
        """The PDDL domain's name."""
        return f"articulated-object-{self.key}"


def _ord(a: str, b: str, sign: int) -> Literal:
    """OrientationOrd a b one step clockwise, or b a anticlockwise (eq. 10)."""
    return pos("OrientationOrd", a, b) if sign > 0 else pos("OrientationOrd", b, a)


def _ho(o: str, j: str) -> Literal:
    return pos("HasOrientation", o, j)


def _turn(sign: int, exclude_self: bool) -> Conditional:
    """Every joint affected by the rotation of ?l1 about ?j1 turns one step (eq. 7, Figure 7)."""
    cond: tuple[Literal, ...] = (pos("Affected", "?j2", "?l1", "?j1"),)
    cond += (neg("=", "?j2", "?j1"),) if exclude_self else ()
    cond += (_ho("?o3", "?j2"), _ord("?o3", "?o4", sign))
    effect = (neg("HasOrientation", "?o3", "?j2"), _ho("?o4", "?j2"))
    return Conditional("?j2 - Joint ?o3 ?o4 - Orientation", cond, effect)


_HELD = (pos("Connected", "?j1", "?l1"), pos("Connected", "?j1", "?l2"), neg("=", "?l1", "?l2"))
_STEP = (neg("HasOrientation", "?o1", "?j1"), _ho("?o2", "?j1"))


def _relative(sign: int, upstream: bool, bounded: bool) -> ActionSchema:
    """Figure 6: θr_k steps; upstream, θr_1 += step and θr_k −= step (docs/spec.md §2.1)."""
    name = ACTIONS[sign > 0, upstream]
    pre: tuple[Literal, ...]
    if not upstream:
        pre = (*_HELD, _ho("?o1", "?j1"), _ord("?o1", "?o2", sign))
        pre += (pos("InRange", "?j1", "?o2"),) if bounded else ()
        return ActionSchema(name, "?l1 ?l2 - Link ?j1 - Joint ?o1 ?o2 - Orientation", pre, _STEP)
    pre = (pos("Upstream", "?l1", "?j1"), pos("Connected", "?j1", "?l2"), neg("=", "?l1", "?l2"))
    pre += (pos("Base", "?j0"), neg("=", "?j1", "?j0"), _ho("?o1", "?j1"))
    pre += (_ord("?o2", "?o1", sign), _ho("?o3", "?j0"), _ord("?o3", "?o4", sign))
    pre += (pos("InRange", "?j1", "?o2"), pos("InRange", "?j0", "?o4")) if bounded else ()
    eff = (*_STEP, neg("HasOrientation", "?o3", "?j0"), _ho("?o4", "?j0"))
    params = "?l1 ?l2 - Link ?j1 ?j0 - Joint ?o1 ?o2 ?o3 ?o4 - Orientation"
    return ActionSchema(name, params, pre, eff)


def _absolute(sign: int, upstream: bool, bounded: bool) -> ActionSchema:
    """Figure 7: θa of every downstream link steps; upstream, of every link before jk."""
    name = ACTIONS[sign > 0, upstream]
    pre: tuple[Literal, ...]
    if not upstream:
        params = "?l1 ?l2 - Link ?j1 - Joint ?o1 ?o2 - Orientation"
        pre = (*_HELD, pos("Moves", "?l1", "?j1"), _ho("?o1", "?j1"), _ord("?o1", "?o2", sign))
        if bounded:
            params += " ?jh - Joint ?oh - Orientation"
            pre += (pos("Precedes", "?jh", "?j1"), _ho("?oh", "?jh"))
            pre += (pos("InRange", "?j1", "?oh", "?o2"),)
        return ActionSchema(name, params, pre, _STEP, (_turn(sign, exclude_self=True),))
    params = "?l1 ?l2 - Link ?j1 - Joint"
    pre = (*_HELD, pos("MovesUpstream", "?l1", "?j1"))
    if bounded:
        params += " ?jm ?jb ?jr - Joint ?om1 ?om2 ?oh ?ob1 ?ob2 ?oref - Orientation"
        pre += (pos("Precedes", "?jm", "?j1"), _ho("?om1", "?jm"), _ord("?om1", "?om2", sign))
        pre += (_ho("?oh", "?j1"), pos("InRange", "?j1", "?om2", "?oh"), pos("Base", "?jb"))
        pre += (pos("Precedes", "?jr", "?jb"), _ho("?ob1", "?jb"), _ord("?ob1", "?ob2", sign))
        pre += (_ho("?oref", "?jr"), pos("InRange", "?jb", "?oref", "?ob2"))
    return ActionSchema(name, params, pre, (), (_turn(sign, exclude_self=False),))


@lru_cache(maxsize=64)
def describe_domain(opts: DomainOptions) -> DomainDescription:
    """The domain of a formulation and options: its schemas and the predicates they use."""
    build = _relative if opts.formulation is Formulation.RELATIVE else _absolute
    actions: list[ActionSchema] = []
    for sign in (1, -1):
        actions.append(build(sign, False, opts.bounded))
        if opts.upstream:
            actions.append(build(sign, True, opts.bounded))
    used = {(lit.predicate, lit.arity) for a in actions for lit in a.literals()}
    preds = tuple(p for p in PREDICATES if (p.name, p.arity) in used)
    return DomainDescription(opts.domain_name, preds, tuple(actions))


def fluent_preconditions(schema: ActionSchema, args: tuple[str, ...], n: int) -> frozenset[Fact]:
    """A ground action's precondition on the perceived predicates: HasOrientation on j1..jn."""
    binding = schema.binding(args)
    joints = {joint_name(k) for k in range(1, n + 1)}
    out = set()
    for lit in schema.precondition:
        if lit.positive and lit.predicate == "HasOrientation":
            fact = (lit.predicate.lower(), *lit.bind(binding)[1:])
            if fact[2] in joints:
                out.add(fact)
    return frozenset(out)


def spell(fact: Fact) -> str:
    """``(HasOrientation angle90 j2)``: a fact in the domain's spelling."""
    return "(" + " ".join((_SPELLING[fact[0], len(fact) - 1], *fact[1:])) + ")"


# -- the ground facts of a task (eq. 20–23 and the options' statics) --------------------------
def order_facts(o: OrientationSet) -> list[Fact]:
    """OrientationOrd pairs successive values of O: a ring when circular (eq. 10–11)."""
    names = [orientation_name(a) for a in o.angles]
    m = len(names)
    order = [(i, i + 1) for i in range(m - 1)] + ([(m - 1, 0)] if o.circular else [])
    return [("orientationord", names[a], names[b]) for a, b in order]


def connected_facts(obj: ArticulatedObject) -> list[Fact]:
    """The object's structure (eq. 20): jk joins l(k−1) and lk; j1 ties l1 to l0."""
    facts: list[Fact] = [("connected", "j1", link_name(0))] if obj.anchored else []
    facts.append(("connected", "j1", "l1"))
    for k in range(2, obj.n + 1):
        facts += [("connected", joint_name(k), link_name(k - 1))]
        facts += [("connected", joint_name(k), link_name(k))]
    return facts


def orientation_facts(config: Configuration, formulation: Formulation) -> list[Fact]:
    """HasOrientation facts in the formulation's frame (eq. 22)."""
    return next(orientation_facts_along([config], formulation))


def orientation_facts_along(
    configs: Iterable[Configuration], formulation: Formulation
) -> Iterator[list[Fact]]:
    """:func:`orientation_facts` of each configuration of one object (O's names made once)."""
    names: list[str] | None = None
    joints: list[str] = []
    for config in configs:
        if names is None:
            names = [orientation_name(a) for a in config.object.orientations.angles]
            joints = [joint_name(k) for k in range(1, config.object.n + 1)]
        indices = config.to(formulation.frame).indices
        yield [("hasorientation", names[i], j) for i, j in zip(indices, joints, strict=True)]


def goal_facts(goal: Goal, formulation: Formulation) -> list[Fact]:
    """The predicates a goal asserts (partial goals assert fewer)."""
    g = goal.to(formulation.frame)
    o = goal.object.orientations
    return [
        ("hasorientation", orientation_name(o.angle(t)), joint_name(k))
        for k, t in enumerate(g.targets, 1)
        if t is not None
    ]


def option_facts(
    obj: ArticulatedObject, moves: MotionModel, formulation: Formulation
) -> list[Fact]:
    """The static facts the options add: who moves about each joint, and the joint limits."""
    names = [orientation_name(a) for a in obj.orientations.angles]
    n, m = obj.n, len(names)
    up = sorted(moves.upstream)
    facts: list[Fact] = []
    if formulation is Formulation.RELATIVE:
        if up:
            facts.append(("base", "j1"))
            facts += [("upstream", link_name(k - 1), joint_name(k)) for k in up]
        if obj.bounded:
            for k in range(1, n + 1):
                facts += [("inrange", joint_name(k), names[i]) for i in obj.ranges[k - 1].positions]
        return facts
    for k in sorted(moves.downstream):
        facts.append(("moves", link_name(k), joint_name(k)))
        facts += [
            ("affected", joint_name(j), link_name(k), joint_name(k)) for j in range(k + 1, n + 1)
        ]
    for k in up:
        facts.append(("movesupstream", link_name(k - 1), joint_name(k)))
        facts += [("affected", joint_name(j), link_name(k - 1), joint_name(k)) for j in range(1, k)]
    if obj.bounded:
        facts.append(("hasorientation", names[0], "j0"))
        if up:
            facts.append(("base", "j1"))
        for k in range(1, n + 1):
            facts.append(("precedes", joint_name(k - 1), joint_name(k)))
            for a in range(m):
                facts += [
                    ("inrange", joint_name(k), names[a], names[(a + r) % m])
                    for r in obj.ranges[k - 1].positions
                ]
    return facts


def static_facts(
    obj: ArticulatedObject, moves: MotionModel, formulation: Formulation
) -> list[Fact]:
    """What the problem's init states besides the structure and the state: O's order, options."""
    return order_facts(obj.orientations) + option_facts(obj, moves, formulation)


def init_facts(task: PlanningTask) -> list[Fact]:
    """The problem's init in PDDL order: O's order, structure, initial state, options."""
    obj = task.object
    return (
        order_facts(obj.orientations)
        + connected_facts(obj)
        + orientation_facts(task.initial, task.formulation)
        + option_facts(obj, task.moves, task.formulation)
    )


def objects(task: PlanningTask) -> tuple[list[str], list[str], list[str]]:
    """The problem's links, joints (j0 in bounded absolute problems) and orientations."""
    obj = task.object
    links = [link_name(k) for k in range(0 if obj.anchored else 1, obj.n + 1)]
    use_j0 = task.formulation is Formulation.ABSOLUTE and obj.bounded
    joints = [joint_name(k) for k in range(0 if use_j0 else 1, obj.n + 1)]
    return links, joints, [orientation_name(a) for a in obj.orientations.angles]
