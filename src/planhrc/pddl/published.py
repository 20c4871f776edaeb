"""Reading PDDL problems back into the model: the paper's published benchmark and our own files.

The published files (EmaroLab/paco_synthetic_test, GPL-3.0) come in four vocabularies, all with
HasAngle/AngleOrd over ``angleX`` constants; this module reads each into a task with the same
physics and writes plans back in the file's own actions and parameter order:

- ``relative`` (Figure 6): links link1..linkN, joints joint1..joint(N-1) between them; a free
  object whose base angle is not represented (our j1 is left free, our jk is jointk-1).
- ``oriented``: an anchored object (link_ground, joint_ground = our j1) with upstream rotations
  (the 8-parameter overloads, IsParentOf). Its effects — an upstream step moves the root and the
  joint in the same sense — make physical sense only if the root angle is measured from link1 to
  the ground, so we read θr_1 as the negated root angle.
- ``legacy`` (Figure 7 style): absolute angles of joint1..jointN, link_ground Fixed; each
  (moving link, joint) pair turns the joints its Affected facts list. We classify every pair's
  effect as a downstream rotation (a suffix of links turns) or an upstream one (a prefix turns).
- ``simplified``: absolute angles of the links themselves, with Affected(ls, child).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

from planhrc.errors import PDDLError, PlanhrcError
from planhrc.files import read_input_text
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.orientations import JointLimits, OrientationSet
from planhrc.model.rotation import Direction, MotionModel, MovingSide, Rotation
from planhrc.model.task import Formulation, PlanningTask
from planhrc.pddl.actions import GroundAction, NativeVocabulary, StateView
from planhrc.pddl.encoding import Encoding
from planhrc.pddl.frontend import CheckedPDDL, InitIndex, check_pddl, one_orientation_each
from planhrc.pddl.sexpr import Atom, SList, render
from planhrc.pddl.signatures import typed_list

Fact = tuple[str, ...]


def _read(path: Path, what: str) -> str:
    try:
        return read_input_text(path, what)
    except PlanhrcError as exc:
        raise PDDLError(str(exc)) from None


def _typed(section: SList | None) -> list[tuple[Atom, tuple[str, ...]]]:
    return typed_list(section.items[1:]) if section is not None else []


def _fact(node: Atom | SList) -> Fact:
    """A ground atom of ``:init`` (names lowercased)."""
    if isinstance(node, Atom) or node.lists() or node.head in ("not", "=", ""):
        raise PDDLError(f"only ground atoms are supported in :init, got {render(node)}")
    return tuple(a.text for a in node.atoms())


def _goal_facts(goal: SList | None) -> list[Fact]:
    """The atoms of a goal that is a conjunction of them."""
    items: list[Atom | SList] = list(goal.items[1:]) if goal is not None else []
    out: list[Fact] = []
    while items:
        node = items.pop(0)
        if isinstance(node, SList) and node.head == "and":
            items = list(node.items[1:]) + items
            continue
        if isinstance(node, Atom) or node.lists() or node.head in ("not", "=", ""):
            raise PDDLError(
                f"only conjunctions of facts are supported in goals, got {render(node)}"
            )
        out.append(tuple(a.text for a in node.atoms()))
    return out


def _angle_of(name: str) -> Fraction:
    m = re.fullmatch(r"angle(\d+)(?:_(\d+))?", name)
    if m is None:
        raise PDDLError(f"orientation {name!r} is not named by its angle (angle0, angle90, ...)")
    return Fraction(m.group(1) + ("." + m.group(2) if m.group(2) else ""))


@dataclass
class _Problem:
    objects: dict[str, str]
    init: list[Fact]
    goal: list[Fact]
    index: InitIndex
    pred: dict[str, list[Fact]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for f in self.init:
            self.pred.setdefault(f[0], []).append(f[1:])

    def of(self, name: str) -> list[Fact]:
        return self.pred.get(name, [])


def _orientations(p: _Problem, ord_pred: str) -> tuple[OrientationSet, dict[str, int], list[str]]:
    names = sorted(
        (o for o, t in p.objects.items() if t in ("angle", "orientation")), key=_angle_of
    )
    if len(names) < 2:
        raise PDDLError("the problem declares fewer than two orientations")
    angles = [_angle_of(nm) for nm in names]
    pairs = {(a, b) for a, b in p.of(ord_pred)}
    chain = {(names[i], names[i + 1]) for i in range(len(names) - 1)}
    ring = chain | {(names[-1], names[0])}
    if pairs == ring:
        circular = True
    elif pairs == chain:
        circular = False
    else:
        raise PDDLError(f"{ord_pred} facts do not order the angles as a ring or a chain")
    o = OrientationSet(tuple(angles), circular)
    return o, {nm: i for i, nm in enumerate(names)}, names


def _chain_links(p: _Problem, joints: list[str]) -> list[list[str]]:
    return [sorted(lk for j, lk in p.of("connected") if j == jn) for jn in joints]


def _numbered(objects: dict[str, str], kind: str, prefix: str) -> list[str]:
    found = [o for o, t in objects.items() if t == kind and re.fullmatch(prefix + r"\d+", o)]
    return sorted(found, key=lambda s: int(s[len(prefix) :]))


def _angles_of(
    p: _Problem, pred: str, holders: list[str], idx: dict[str, int], where: str
) -> list[int]:
    """The orientation index :init gives each holder (exactly one each, else a PDDLError with
    the line)."""
    facts = [((pred, a, h), a, h) for a, h in p.of(pred)]
    given = one_orientation_each(p.index, facts, holders, pred)
    return [idx[given[h]] for h in holders]


def _goal_angles(
    p: _Problem, pred: str, holders: list[str], idx: dict[str, int]
) -> list[int | None]:
    out: list[int | None] = [None] * len(holders)
    for f in p.goal:
        if f[0] != pred or len(f) != 3 or f[2] not in holders or f[1] not in idx:
            raise PDDLError(f"goal fact ({' '.join(f)}) is not ({pred} <angle> <holder>)")
        out[holders.index(f[2])] = idx[f[1]]
    return out


@dataclass(frozen=True)
class TableVocabulary:
    """A vocabulary given by a table: each rotation's action template and how to fill it."""

    render_table: dict[tuple[int, Direction, MovingSide], Callable[[StateView], GroundAction]]
    interpret_table: dict[tuple[str, tuple[str, ...]], Rotation]
    arg_keys: Callable[[GroundAction], tuple[str, ...]]

    def render(self, rotation: Rotation, state: StateView) -> GroundAction:
        """The file's ground action for a step."""
        key = (rotation.joint, rotation.direction, rotation.moving)
        if key not in self.render_table:
            raise PDDLError(f"{rotation.describe()} is not an action of this domain")
        return self.render_table[key](state)

    def interpret(self, action: GroundAction) -> Rotation:
        """The rotation of one of the file's ground actions."""
        key = (action.name, self.arg_keys(action))
        if key not in self.interpret_table:
            raise PDDLError(f"{action} is not a rotation of this problem")
        return self.interpret_table[key]


def _step(rng_obj: ArticulatedObject, k: int, idx: int, sign: int) -> int:
    nxt = rng_obj.ranges[k - 1].step(idx, sign)
    if nxt is None:
        raise PDDLError(f"j{k} cannot turn past its limit")
    return nxt


def load_encoding(
    domain_path: Path,
    problem_path: Path,
    texts: tuple[str, str, CheckedPDDL] | None = None,
) -> Encoding:
    """Read a domain and problem (published or planhrc-generated) into an encoding: checked by
    the front end (``frontend.check_pddl``; ``texts``: already read and checked), then read from
    their s-expressions."""
    if texts is None:
        dtext, ptext = _read(domain_path, "domain"), _read(problem_path, "problem")
        checked = check_pddl(dtext, str(domain_path), ptext, str(problem_path))
    else:
        dtext, ptext, checked = texts
    dom, prob = checked.domain, checked.problem
    objects = {a.text: types[0] for a, types in _typed(prob.child(":objects"))}
    init = prob.child(":init")
    facts = [_fact(item) for item in (init.items[1:] if init is not None else [])]
    index = InitIndex.of(prob, str(problem_path))
    p = _Problem(objects, facts, _goal_facts(prob.child(":goal")), index)
    predicates = dom.child(":predicates")
    preds = {x.head for x in predicates.lists()} if predicates is not None else set()
    name = checked.domain_name
    where = str(problem_path)
    if name.startswith("articulated-object-"):
        task = _read_native(p, name, where)
        return Encoding.of_texts(
            task, dtext, ptext, NativeVocabulary(task), f"native-{task.formulation.value}"
        )
    if "hasangle" not in preds:
        raise PDDLError(
            f"{domain_path}: unknown domain {name!r}; planhrc reads its own domains "
            "(articulated-object-*) and the published joint_bar vocabularies"
        )
    if "isroot" in preds:
        return _read_oriented(p, dtext, ptext, where)
    if "fixed" in preds:
        return _read_legacy(p, dtext, ptext, where)
    if "affected" in preds:
        return _read_simplified(p, dtext, ptext, where)
    return _read_relative(p, dtext, ptext, where)


def _dir_name(sign: int) -> str:
    return "increase_angle" if sign > 0 else "decrease_angle"


def _read_relative(p: _Problem, dtext: str, ptext: str, where: str) -> Encoding:
    o, idx, names = _orientations(p, "angleord")
    links = _numbered(p.objects, "link", "link")
    joints = _numbered(p.objects, "joint", "joint")
    n = len(links)
    if len(joints) != n - 1:
        raise PDDLError(f"{where}: {n} links need {n - 1} joints, found {len(joints)}")
    for i, pair in enumerate(_chain_links(p, joints)):
        if pair != sorted([links[i], links[i + 1]]):
            raise PDDLError(f"{where}: {joints[i]} must connect {links[i]} and {links[i + 1]}")
    obj = ArticulatedObject.chain(n, o)
    init = [0, *_angles_of(p, "hasangle", joints, idx, where)]
    goal = [None, *_goal_angles(p, "hasangle", joints, idx)]
    task = PlanningTask(
        obj,
        Configuration(obj, Frame.RELATIVE, tuple(init)),
        Goal(obj, Frame.RELATIVE, tuple(goal)),
        Formulation.RELATIVE,
        MotionModel.for_object(obj),
        name=Path(where).stem,
    )
    render: dict[tuple[int, Direction, MovingSide], Callable[[StateView], GroundAction]] = {}
    interp: dict[tuple[str, tuple[str, ...]], Rotation] = {}
    for k in range(2, n + 1):
        for sign in (1, -1):
            d = Direction.of_sign(sign)
            jn, la, lb = joints[k - 2], links[k - 2], links[k - 1]

            def fn(
                s: StateView,
                k: int = k,
                sign: int = sign,
                jn: str = jn,
                la: str = la,
                lb: str = lb,
            ) -> GroundAction:
                r = s.relative(k)
                return GroundAction(
                    _dir_name(sign), (la, lb, jn, names[r], names[_step(obj, k, r, sign)])
                )

            render[(k, d, MovingSide.DOWNSTREAM)] = fn
            interp[(_dir_name(sign), (jn,))] = Rotation(k, d)
    vocab = TableVocabulary(render, interp, lambda a: (a.args[2],) if len(a.args) == 5 else a.args)
    return Encoding.of_texts(task, dtext, ptext, vocab, "published-relative")


def _read_oriented(p: _Problem, dtext: str, ptext: str, where: str) -> Encoding:
    o, idx, names = _orientations(p, "angleord")
    m = o.size
    links = _numbered(p.objects, "link", "link")
    joints = _numbered(p.objects, "joint", "joint")
    roots = [j for (j,) in p.of("isroot")]
    if len(roots) != 1 or "link_ground" not in p.objects:
        raise PDDLError(f"{where}: an oriented problem needs one IsRoot joint and link_ground")
    root = roots[0]
    n = len(links)
    if len(joints) != n - 1:
        raise PDDLError(f"{where}: {n} links need {n - 1} joints besides the root")
    all_joints = [root, *joints]
    all_links = ["link_ground", *links]
    for i, pair in enumerate(_chain_links(p, all_joints)):
        if pair != sorted([all_links[i], all_links[i + 1]]):
            raise PDDLError(
                f"{where}: {all_joints[i]} must connect {all_links[i]} and {all_links[i + 1]}"
            )
    obj = ArticulatedObject.chain(n, o, anchored=True)
    raw = _angles_of(p, "hasangle", all_joints, idx, where)
    init = [(-raw[0]) % m, *raw[1:]]
    graw = _goal_angles(p, "hasangle", all_joints, idx)
    goal = [None if graw[0] is None else (-graw[0]) % m, *graw[1:]]
    motion = MotionModel(frozenset(range(1, n + 1)), frozenset(range(2, n + 1)))
    task = PlanningTask(
        obj,
        Configuration(obj, Frame.RELATIVE, tuple(init)),
        Goal(obj, Frame.RELATIVE, tuple(goal)),
        Formulation.RELATIVE,
        motion,
        name=Path(where).stem,
    )
    render: dict[tuple[int, Direction, MovingSide], Callable[[StateView], GroundAction]] = {}
    interp: dict[tuple[str, tuple[str, ...]], Rotation] = {}
    for k in range(1, n + 1):
        for sign in (1, -1):
            d = Direction.of_sign(sign)
            jn, parent, child = all_joints[k - 1], all_links[k - 1], all_links[k]
            fsign = -sign if k == 1 else sign  # the root angle is read negated

            def down(
                s: StateView,
                jn: str = jn,
                parent: str = parent,
                child: str = child,
                fsign: int = fsign,
                k: int = k,
            ) -> GroundAction:
                cur = raw_angle(s, k)
                return GroundAction(
                    _dir_name(fsign), (child, parent, jn, names[cur], names[(cur + fsign) % m])
                )

            render[(k, d, MovingSide.DOWNSTREAM)] = down
            interp[(_dir_name(fsign), (jn,))] = Rotation(k, d)
            if k == 1:
                continue
            usign = -sign  # θr_k −= s and root = −θr_1 −= s: both move by −s in the file

            def up(
                s: StateView,
                jn: str = jn,
                parent: str = parent,
                child: str = child,
                usign: int = usign,
                k: int = k,
            ) -> GroundAction:
                cur, rc = raw_angle(s, k), raw_angle(s, 1)
                args = (
                    parent,
                    child,
                    jn,
                    root,
                    names[cur],
                    names[(cur + usign) % m],
                    names[rc],
                    names[(rc + usign) % m],
                )
                return GroundAction(_dir_name(usign), args)

            render[(k, d, MovingSide.UPSTREAM)] = up
            interp[(_dir_name(usign), (jn, root))] = Rotation(k, d, MovingSide.UPSTREAM)

    def raw_angle(s: StateView, k: int) -> int:
        r = s.relative(k)
        return (-r) % m if k == 1 else r

    def keys(a: GroundAction) -> tuple[str, ...]:
        return (
            (a.args[2],)
            if len(a.args) == 5
            else (a.args[2], a.args[3])
            if len(a.args) == 8
            else a.args
        )

    return Encoding.of_texts(
        task, dtext, ptext, TableVocabulary(render, interp, keys), "published-oriented"
    )


def _absolute_moves(
    p: _Problem,
    joints: list[str],
    links: list[str],
    effect_of: Callable[[str, str], set[int]] | None,
    where: str,
) -> list[tuple[tuple[int, MovingSide], tuple[str, str, str]]]:
    """Classify each (moving link, joint) pair's effect on absolute angles as a rotation."""
    n = len(joints)
    out: list[tuple[tuple[int, MovingSide], tuple[str, str, str]]] = []
    fixed = {lk for (lk,) in p.of("fixed")}
    for ji, jn in enumerate(joints, start=1):
        conn = [lk for j, lk in p.of("connected") if j == jn]
        for mover in conn:
            if mover in fixed or len(conn) != 2:
                continue
            other = next(lk for lk in conn if lk != mover)
            assert effect_of is not None
            e = effect_of(mover, jn) | {ji}
            lo, hi = min(e), max(e)
            if e != set(range(lo, hi + 1)):
                raise PDDLError(
                    f"{where}: turning {mover} about {jn} moves joints {sorted(e)}, not a rotation"
                )
            if hi == n:
                key = (lo, MovingSide.DOWNSTREAM)
            elif lo == 1:
                key = (hi + 1, MovingSide.UPSTREAM)
            else:
                raise PDDLError(
                    f"{where}: turning {mover} about {jn} moves joints {sorted(e)}, not a rotation"
                )
            out.append((key, (mover, other, jn)))
    return out


def _read_legacy(p: _Problem, dtext: str, ptext: str, where: str) -> Encoding:
    o, idx, names = _orientations(p, "angleord")
    m = o.size
    joints = _numbered(p.objects, "joint", "joint")
    links = _numbered(p.objects, "link", "link")
    n = len(joints)
    if len(links) != n:
        raise PDDLError(f"{where}: {n} joints need {n} links besides link_ground")
    aff: dict[tuple[str, str], set[int]] = {}
    for js, lk, jn in p.of("affected"):
        if js != jn:
            aff.setdefault((lk, jn), set()).add(joints.index(js) + 1)
    table = _absolute_moves(p, joints, links, lambda lk, jn: aff.get((lk, jn), set()), where)
    obj = ArticulatedObject.chain(n, o, anchored=True)
    return _absolute_encoding(
        p, dtext, ptext, where, obj, joints, idx, names, m, table, "published-legacy"
    )


def _read_simplified(p: _Problem, dtext: str, ptext: str, where: str) -> Encoding:
    o, idx, names = _orientations(p, "angleord")
    m = o.size
    links = _numbered(p.objects, "link", "link")
    n = len(links)
    aff: dict[str, set[int]] = {}
    for ls, child in p.of("affected"):
        aff.setdefault(child, set()).add(links.index(ls) + 1)
    table: list[tuple[tuple[int, MovingSide], tuple[str, str, str]]] = []
    for k, lk in enumerate(links, start=1):
        e = aff.get(lk, set()) | {k}
        if e != set(range(k, n + 1)):
            raise PDDLError(
                f"{where}: turning {lk} moves links {sorted(e)}, not its downstream chain"
            )
        table.append(((k, MovingSide.DOWNSTREAM), (lk, "", "")))
    obj = ArticulatedObject.chain(n, o, anchored=True)
    return _absolute_encoding(
        p, dtext, ptext, where, obj, links, idx, names, m, table, "published-simplified"
    )


def _absolute_encoding(
    p: _Problem,
    dtext: str,
    ptext: str,
    where: str,
    obj: ArticulatedObject,
    holders: list[str],
    idx: dict[str, int],
    names: list[str],
    m: int,
    table: list[tuple[tuple[int, MovingSide], tuple[str, str, str]]],
    kind: str,
) -> Encoding:
    n = obj.n
    init = _angles_of(p, "hasangle", holders, idx, where)
    goal = _goal_angles(p, "hasangle", holders, idx)
    down = frozenset(k for (k, side), _ in table if side is MovingSide.DOWNSTREAM)
    up = frozenset(k for (k, side), _ in table if side is MovingSide.UPSTREAM)
    task = PlanningTask(
        obj,
        Configuration(obj, Frame.ABSOLUTE, tuple(init)),
        Goal(obj, Frame.ABSOLUTE, tuple(goal)),
        Formulation.ABSOLUTE,
        MotionModel(down, up),
        name=Path(where).stem,
    )
    simplified = kind == "published-simplified"
    render: dict[tuple[int, Direction, MovingSide], Callable[[StateView], GroundAction]] = {}
    interp: dict[tuple[str, tuple[str, ...]], Rotation] = {}
    for (k, side), (mover, other, jn) in table:
        # The file joint whose own angle the action changes: jn's index, or the link's.
        own = holders.index(jn) + 1 if jn else k
        for sign in (1, -1):
            d = Direction.of_sign(sign)

            def fn(
                s: StateView,
                own: int = own,
                sign: int = sign,
                mover: str = mover,
                other: str = other,
                jn: str = jn,
            ) -> GroundAction:
                cur = s.absolute(own)
                nxt = names[(cur + sign) % m]
                if simplified:
                    return GroundAction(_dir_name(sign), (mover, names[cur], nxt))
                return GroundAction(_dir_name(sign), (mover, other, jn, names[cur], nxt))

            render.setdefault((k, d, side), fn)
            interp[(_dir_name(sign), (mover, jn) if jn else (mover,))] = Rotation(k, d, side)
    if not table:
        raise PDDLError(f"{where}: no rotation is possible in {n} links")

    def keys(a: GroundAction) -> tuple[str, ...]:
        if simplified:
            return (a.args[0],) if a.args else ()
        return (a.args[0], a.args[2]) if len(a.args) == 5 else a.args

    return Encoding.of_texts(task, dtext, ptext, TableVocabulary(render, interp, keys), kind)


def _read_native(p: _Problem, domain_name: str, where: str) -> PlanningTask:
    """Our own generated problem read back (so ``solve`` works on ``plan --out`` files)."""
    o, idx, names = _orientations(p, "orientationord")
    m = o.size
    links = _numbered(p.objects, "link", "l")
    joints = [j for j in _numbered(p.objects, "joint", "j") if j != "j0"]
    n = len(joints)
    anchored = "l0" in links
    formulation = Formulation.ABSOLUTE if "-absolute" in domain_name else Formulation.RELATIVE
    up = frozenset(int(j[1:]) for _, j in p.of("upstream")) | frozenset(
        int(j[1:]) for _, j in p.of("movesupstream")
    )
    limits: list[JointLimits | None] = [None] * n
    within_rel = p.of("inrange")
    for k in range(1, n + 1):
        if formulation is Formulation.RELATIVE:
            allowed = {idx[a] for j, a in within_rel if j == f"j{k}"}
        else:
            allowed = {
                (idx[b] - idx[a]) % m for j, a, b in within_rel if j == f"j{k}" and a == names[0]
            }
        if allowed and len(allowed) < m:
            start = next(i for i in allowed if (i - 1) % m not in allowed)
            length = len(allowed)
            limits[k - 1] = JointLimits(o.angle(start), o.angle((start + length - 1) % m))
    obj = ArticulatedObject.chain(n, o, anchored=anchored, limits=limits if any(limits) else None)
    frame = formulation.frame
    init = _angles_of(p, "hasorientation", [f"j{k}" for k in range(1, n + 1)], idx, where)
    goal = _goal_angles(p, "hasorientation", [f"j{k}" for k in range(1, n + 1)], idx)
    motion = MotionModel.for_object(obj, upstream=bool(up))
    return PlanningTask(
        obj,
        Configuration(obj, frame, tuple(init)),
        Goal(obj, frame, tuple(goal)),
        formulation,
        motion,
        name=Path(where).stem,
    )
