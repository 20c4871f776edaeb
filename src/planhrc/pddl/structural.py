"""A problem of a recognised articulated-object domain read into the model, names kept as written.

The chain comes from the connection facts (a path alternating joints and links), the orientation
set from the order facts (a ring or a chain: the orientations' names carry no angle), and in the
absolute case the direction of the chain from the Affected facts: turning a link about a joint must
move that joint and every joint after it (a downstream rotation, docs/spec.md §2.1); any admitted
(link, joint) pair that moves something else is refused with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass

from planhrc.errors import PDDLError, PlanhrcError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.orientations import FULL_TURN, OrientationSet
from planhrc.model.rotation import Direction, MotionModel, MovingSide, Rotation
from planhrc.model.task import Formulation, PlanningTask
from planhrc.pddl.actions import GroundAction, StateView
from planhrc.pddl.frontend import CheckedPDDL, one_orientation_each
from planhrc.pddl.recognise import DomainStructure, RotationSchema
from planhrc.pddl.sexpr import Atom, SList

Fact = tuple[str, ...]


@dataclass(frozen=True)
class StructuralVocabulary:
    """The file's own actions: schema per sign, our joints and links by the file's names."""

    structure: DomainStructure
    joints: tuple[str | None, ...]  # our j1..jn (None: j1 not in the file)
    movers: tuple[tuple[str, str] | None, ...]  # per joint: (moving link, held link)
    orientations: tuple[str, ...]  # by index
    absolute: bool
    object: ArticulatedObject

    def _schema(self, sign: int) -> RotationSchema:
        return next(s for s in self.structure.schemas if s.sign == sign)

    def render(self, rotation: Rotation, state: StateView) -> GroundAction:
        """The file's ground action for a downstream step, in its parameter order."""
        k, sign = rotation.joint, rotation.direction.sign
        joint, mover = self.joints[k - 1], self.movers[k - 1]
        if rotation.moving is not MovingSide.DOWNSTREAM or joint is None or mover is None:
            raise PDDLError(f"{rotation.describe()} is not an action of this domain")
        cur = state.absolute(k) if self.absolute else state.relative(k)
        if self.absolute:
            nxt = (cur + sign) % len(self.orientations)
        else:
            step = self.object.ranges[k - 1].step(cur, sign)
            assert step is not None
            nxt = step
        schema = self._schema(sign)
        values = {
            schema.joint: joint,
            schema.moving: mover[0],
            schema.held: mover[1],
            schema.source: self.orientations[cur],
            schema.target: self.orientations[nxt],
        }
        return GroundAction(schema.name, tuple(values[p] for p in schema.params))

    def interpret(self, action: GroundAction) -> Rotation:
        """The rotation one of the file's ground actions performs."""
        for s in self.structure.schemas:
            if s.name == action.name and len(s.params) == len(action.args):
                joint = action.args[s.params.index(s.joint)]
                if joint in self.joints:
                    return Rotation(self.joints.index(joint) + 1, Direction.of_sign(s.sign))
        raise PDDLError(f"{action} is not a rotation of this problem")


def _atoms(node: SList | None, what: str) -> list[Fact]:
    out: list[Fact] = []
    items = node.items[1:] if node is not None else []
    for item in items:
        if isinstance(item, SList) and item.head == "and":
            out += _atoms(item, what)
        elif isinstance(item, SList) and not item.lists() and item.head not in ("not", "="):
            out.append(tuple(a.text for a in item.items if isinstance(a, Atom)))
        else:
            raise _Refuse(f"the {what} is not a conjunction of atoms")
    return out


class _Refuse(Exception):
    """Why the problem does not fit the model (turned into a reason string)."""


def read_structural(
    pddl: CheckedPDDL, structure: DomainStructure, name: str
) -> tuple[PlanningTask, StructuralVocabulary] | str:
    """The task and vocabulary of a recognised domain's problem, or the reason it does not fit."""
    try:
        return _read(pddl, structure, name)
    except _Refuse as exc:
        return str(exc)


def _ring(order: list[Fact]) -> tuple[list[str], bool]:
    succ = dict((a, b) for a, b in order)
    preds = {b for _, b in order}
    if len(succ) != len(order) or len(preds) != len(order):
        raise _Refuse("the order facts do not order the orientations as a ring or a chain")
    starts = [a for a in succ if a not in preds]
    first = starts[0] if starts else min(succ)
    seq = [first]
    while seq[-1] in succ and succ[seq[-1]] != first:
        seq.append(succ[seq[-1]])
        if len(seq) > len(order) + 1:
            raise _Refuse("the order facts do not order the orientations as a ring or a chain")
    circular = not starts
    if len(seq) != len(order) + (0 if circular else 1) or len(starts) > 1:
        raise _Refuse("the order facts do not order the orientations as one ring or one chain")
    return seq, circular


def _path(conn: list[tuple[str, str]]) -> list[str]:
    """The chain as alternating joint and link names from one end ("j:" / "l:" prefixed)."""
    nbr: dict[str, list[str]] = {}
    for j, lk in conn:
        nbr.setdefault("j:" + j, []).append("l:" + lk)
        nbr.setdefault("l:" + lk, []).append("j:" + j)
    ends = sorted(n for n, adj in nbr.items() if len(adj) == 1)
    if len(ends) != 2 or any(len(adj) > 2 for adj in nbr.values()):
        raise _Refuse("the connection facts do not form one chain of joints and links")
    path, prev = [ends[0]], ""
    while len(path) < len(nbr):
        nxt = [x for x in nbr[path[-1]] if x != prev]
        if not nxt:
            raise _Refuse("the connection facts do not form one chain of joints and links")
        prev = path[-1]
        path.append(nxt[0])
    return path


def _read(
    pddl: CheckedPDDL, st: DomainStructure, name: str
) -> tuple[PlanningTask, StructuralVocabulary]:
    init = _atoms(pddl.problem.child(":init"), "initial state")
    goal = _atoms(pddl.problem.child(":goal"), "goal")
    of = {p: [f[1:] for f in init if f[0] == p] for p in {f[0] for f in init}}
    names, circular = _ring([(a, b) for a, b in of.get(st.order, [])])
    idx = {o: i for i, o in enumerate(names)}
    at = st.connected_joint_at
    path = _path([(f[at], f[1 - at]) for f in of.get(st.connected, [])])
    if st.absolute:
        path, movers = _orient(path, of, st)
    else:
        if path[0].startswith("l:") and path[-1].startswith("j:"):
            path.reverse()
        movers = {
            path[i][2:]: (path[i + 1][2:], path[i - 1][2:])
            for i in range(1, len(path) - 1)
            if path[i].startswith("j:")
        }
    joints = [p[2:] for p in path if p.startswith("j:")]
    base_joint = path[0].startswith("j:")
    file_joints: list[str | None] = list(joints) if base_joint or st.absolute else [None, *joints]
    n = len(file_joints)
    fixture = st.absolute and not base_joint  # the first link is l0, held by the table
    if len([p for p in path if p.startswith("l:")]) != n + (1 if fixture else 0):
        raise _Refuse("the connection facts do not form a chain of links joined by joints")
    if st.absolute and not (circular and len(names) >= 3):
        raise _Refuse("the absolute formulation needs the orientations ordered as a ring")
    m = len(names)
    o = (
        OrientationSet.uniform(m)
        if circular
        else OrientationSet(tuple(FULL_TURN * i / m for i in range(m)), False)
    )
    obj = ArticulatedObject.chain(n, o, anchored=fixture)
    h = st.orientation
    # the problem is one of this domain's objects: a joint with two orientations or none is a
    # malformed problem (refused with the line), not another kind of problem
    facts = [
        ((h.pred, *f), f[h.orientation_at], f[1 - h.orientation_at]) for f in of.get(h.pred, [])
    ]
    given = one_orientation_each(pddl.init_index(), facts, joints, h.pred, h.orientation_at)
    if any(o not in idx for o in given.values()):
        raise _Refuse("an initial orientation is not one of the ordered orientations")
    value = {j: idx[o] for j, o in given.items()}
    targets: list[int | None] = [None] * n
    for f in goal:
        if f[0] != h.pred or len(f) != 3 or f[2 - h.orientation_at] not in joints:
            raise _Refuse(f"goal fact ({' '.join(f)}) does not give a joint an orientation")
        targets[file_joints.index(f[2 - h.orientation_at])] = idx[f[1 + h.orientation_at]]
    start = [value[j] if j is not None else 0 for j in file_joints]
    per_joint = tuple(movers.get(j) if j is not None else None for j in file_joints)
    movable = frozenset(k for k, mv in enumerate(per_joint, start=1) if mv is not None)
    frame = Frame.ABSOLUTE if st.absolute else Frame.RELATIVE
    try:
        task = PlanningTask(
            obj,
            Configuration(obj, frame, tuple(start)),
            Goal(obj, frame, tuple(targets)),
            Formulation.ABSOLUTE if st.absolute else Formulation.RELATIVE,
            MotionModel(movable, frozenset()),
            name=name,
        )
    except PlanhrcError as exc:
        raise _Refuse(str(exc)) from None
    vocab = StructuralVocabulary(st, tuple(file_joints), per_joint, tuple(names), st.absolute, obj)
    return task, vocab


def _orient(
    path: list[str], of: dict[str, list[Fact]], st: DomainStructure
) -> tuple[list[str], dict[str, tuple[str, str]]]:
    """The chain from its base, and each joint's (moving, held) links, from the Affected facts.

    Every admitted (link, joint) pair — all links of a joint, or those the guard names — must turn
    that joint and every joint after it, in one direction of the chain: a downstream rotation.
    """
    affected = st.schemas[0].affected
    turned: dict[tuple[str, str], set[str]] = {}
    for j2, lk, j in of.get(affected or "", []):
        turned.setdefault((lk, j), set()).add(j2)
    guard = next((s for s in st.schemas if s.guard is not None), None)
    allowed: set[tuple[str, str]] | None = None
    if guard is not None and guard.guard is not None:
        li = guard.guard.args.index(guard.moving)
        allowed = {(f[li], f[1 - li]) for f in of.get(guard.guard.pred, [])}
    why = ""
    for cand in (path, path[::-1]):
        joints = [p[2:] for p in cand if p.startswith("j:")]
        movers: dict[str, tuple[str, str]] = {}
        ok = True
        for i, node in enumerate(cand):
            if not node.startswith("j:") or i == 0 or i == len(cand) - 1:
                continue
            j = node[2:]
            for lk in (cand[i - 1][2:], cand[i + 1][2:]):
                if allowed is not None and (lk, j) not in allowed:
                    continue
                moved = turned.get((lk, j), set()) | {j}
                if moved != set(joints[joints.index(j) :]):
                    ok, why = False, f"turning {lk} about {j} moves {sorted(moved)}, not a rotation"
                    break
                other = cand[i - 1][2:] if lk == cand[i + 1][2:] else cand[i + 1][2:]
                movers.setdefault(j, (lk, other))
            if not ok:
                break
        if ok:
            return cand, movers
    raise _Refuse(
        f"{why} of the chain (a downstream rotation moves its joint and every joint after it)"
    )
