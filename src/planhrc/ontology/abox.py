"""The ABox (eq. 18–26): an object's individuals, its static facts, states, problems and plans."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import owlready2 as ow

from planhrc.knowledge.state import Fact, State
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.orientations import JointLimits, OrientationSet
from planhrc.model.rotation import MotionModel
from planhrc.model.task import Formulation
from planhrc.ontology.expected import GroundCondition, GroundStep
from planhrc.ontology.facts import FactIndex, read_atom, read_atoms, term
from planhrc.ontology.schemas import domain_model
from planhrc.pddl import formulations as desc
from planhrc.pddl.actions import GroundAction
from planhrc.pddl.names import joint_name, link_name

IRI = "http://planhrc.org/ontology/abox"


def static_facts(obj: ArticulatedObject, moves: MotionModel, formulation: Formulation) -> State:
    """What the problem's init states besides the perceived state: O's order and the options."""
    return frozenset(desc.static_facts(obj, moves, formulation))


def connected_facts(obj: ArticulatedObject) -> State:
    """The object's structure (eq. 20): jk joins l(k−1) and lk; j1 ties l1 to l0."""
    return frozenset(desc.connected_facts(obj))


def describe_object(obj: ArticulatedObject, motion: MotionModel) -> str:
    """The object and its motion model as JSON, so that a restarted process can rebuild them."""
    return json.dumps(
        {
            "links": [[lk.length, lk.width, lk.marker_id] for lk in obj.links],
            "angles": [str(a) for a in obj.orientations.angles],
            "circular": obj.orientations.circular,
            "anchored": obj.anchored,
            "limits": [None if lim is None else lim.describe() for lim in obj.limits],
            "downstream": sorted(motion.downstream),
            "upstream": sorted(motion.upstream),
        }
    )


def object_of(text: str) -> tuple[ArticulatedObject, MotionModel]:
    """The object and motion model stored by ``describe_object``."""
    from fractions import Fraction

    from planhrc.model.articulated import Link

    d = json.loads(text)
    o = OrientationSet(tuple(Fraction(a) for a in d["angles"]), d["circular"])
    links = tuple(Link(*lk) for lk in d["links"])
    limits = tuple(None if x is None else JointLimits.parse(x) for x in d["limits"])
    obj = ArticulatedObject(links, o, d["anchored"], limits)
    return obj, MotionModel(frozenset(d["downstream"]), frozenset(d["upstream"]))


@dataclass(frozen=True)
class _Condition:
    """A schema's conditional effect as read from the TBox: its variables and lifted atoms."""

    forall: tuple[Any, ...]
    variables: dict[str, Any]
    when: tuple[Fact, ...]
    when_not: tuple[Fact, ...]
    eff_neg: tuple[Fact, ...]
    eff_pos: tuple[Fact, ...]


@dataclass(frozen=True)
class _Schema:
    """An action schema as read from the TBox: the class its steps instantiate, its parameters'
    variables in order and its lifted atoms."""

    cls: Any
    variables: tuple[str, ...]
    pre: tuple[Fact, ...]
    pre_not: tuple[Fact, ...]
    eff_neg: tuple[Fact, ...]
    eff_pos: tuple[Fact, ...]
    conditions: tuple[_Condition, ...]


class ABox:
    """The assertional ontology of one articulated object, importing the TBox."""

    def __init__(self, world: Any, tbox: Any) -> None:
        self._templates: dict[str, _Schema] = {}
        self.tbox = tbox
        self.onto = world.get_ontology(IRI + "#")
        if tbox not in self.onto.imported_ontologies:
            self.onto.imported_ontologies.append(tbox)
        self.index = FactIndex(tbox, self.onto)

    def stored_object(self) -> tuple[ArticulatedObject, MotionModel] | None:
        """The object this ABox describes and its motion model, if any."""
        ind = self.onto["object"]
        return None if ind is None else object_of(ind.specification)

    def register(self, obj: ArticulatedObject, motion: MotionModel, perceived: str) -> None:
        """Individuals of links, joints (eq. 18–19), O (eq. 11) and the perceived state (eq. 24)."""
        t, idx = self.tbox, self.index
        with self.onto:
            spec = t.ArticulatedObject("object")
            spec.specification = describe_object(obj, motion)
            for k in range(0 if obj.anchored else 1, obj.n + 1):
                idx.add_object("Link", link_name(k))
            for k in range(obj.n + 1):
                idx.add_object("Joint", joint_name(k))
            allowed = idx.add_orientations(obj.orientations)
            # O is closed: every orientation is one of its values (or a schema's variable).
            t.Orientation.is_a.append(ow.OneOf(allowed) | t.Parameter)
            # state_c: one HasOrientation per joint, whose arg2 each perception updates.
            per_joint = []
            for k in range(1, obj.n + 1):
                ind = t.HasOrientation(f"{perceived}_hasorientation_{joint_name(k)}")
                ind.arg1 = [idx.obj(joint_name(k))]
                per_joint.append(ind)
            self.state(perceived).madeof = idx.facts(connected_facts(obj)) + per_joint

    def state(self, name: str) -> Any:
        """A State individual (eq. 15), created empty if new."""
        ind = self.index.find(name)
        if ind is None:
            with self.onto:
                ind = self.tbox.State(name)
            self.index.remember(ind)
        return ind

    def write_state(self, name: str, facts: State, old: State | None = None) -> Any:
        """Set a state's ``madeof`` to the facts. ``old``: the facts the stored state has, when
        known; then only the triples of the facts that differ are written, in one batch (no
        list of every fact built, no owlready2 list callback per change), else the list is
        assigned whole."""
        known = self.index.find(name) is not None
        ind = self.state(name)
        if not known:  # a new State: its facts in one batch
            self.link_new(ind, {"madeof": self.index.facts(facts)})
            return ind
        if old is None:
            with self.onto:
                ind.madeof = self.index.facts(facts)
            return ind
        gone, new = old - facts, facts - old
        if not gone and not new:
            return ind
        world, prop = self.onto.world, self.tbox.madeof.storid
        with self.onto:
            for f in sorted(gone):
                fact = self.index.fact(f)
                world._del_obj_triple_spo(ind.storid, prop, fact.storid)
                fact.__dict__.pop("INVERSE_madeof", None)
            for f in sorted(new):
                fact = self.index.fact(f)
                self.onto._add_obj_triple_spo(ind.storid, prop, fact.storid)
                fact.__dict__.pop("INVERSE_madeof", None)
        ind.__dict__.pop("madeof", None)  # read again from the quadstore when next asked
        return ind

    def link_new(self, ind: Any, links: dict[str, list[Any]]) -> None:
        """Give a new individual (no values yet for these object properties) its values, all
        triples in one batch insert: what assigning each list does (owlready2 then adds the
        triples one by one, with a callback each), without the per-triple overhead; the
        individual's and the values' cached properties are dropped, to be read again."""
        graph = self.onto.graph
        rows = []
        for name, values in links.items():
            prop = getattr(self.tbox, name).storid
            rows += [(graph.c, ind.storid, prop, v.storid) for v in values]
            ind.__dict__.pop(name, None)
            for v in values:
                v.__dict__.pop(f"INVERSE_{name}", None)
        graph.db.executemany("INSERT OR IGNORE INTO objs VALUES (?, ?, ?, ?)", rows)

    def read_state(self, name: str) -> State:
        """The facts a state is made of."""
        ind = self.index.find(name)
        return frozenset() if ind is None else read_atoms(ind.madeof)

    def problem(
        self,
        name: str,
        init: State,
        goal: Any,
        formulation: Formulation,
        options: tuple[bool, bool],
        old_init: State | None = None,
    ) -> Any:
        """Problem(problem) with init and goal states (eq. 16, 25) and the domain it is stated in;
        with ``old_init`` (the init facts the stored problem of that name has) only the facts
        that differ are written, else the init state is written whole."""
        p = self.index.find(name)
        init_ind = self.write_state(f"{name}_init", init, old_init if p is not None else None)
        domain = domain_model(self.tbox, formulation.value, *options)
        with self.onto:
            if p is None:
                p = self.tbox.Problem(name)
                self.index.remember(p)
                p.problemName = name
                p.init = [init_ind]
            if list(p.goal) != [goal]:
                p.goal = [goal]
            if p.describedBy != domain:
                p.describedBy = domain
        return p

    def write_plan(self, name: str, problem: Any, steps: Sequence[tuple[Any, GroundAction]]) -> Any:
        """The plan's Action individuals (eq. 17) with params, pre, eff−, eff+ and condEff."""
        with self.onto:
            plan = self.tbox.Plan(name)
            plan.solves = problem
            acts = [self._write_step(f"{name}_a{j + 1}", j, s, g) for j, (s, g) in enumerate(steps)]
            plan.madeof = acts
        return plan

    def _write_step(self, name: str, j: int, schema: Any, action: GroundAction) -> Any:
        t = self._template(schema)
        binding = dict(zip(t.variables, action.args, strict=True))

        def ground(atoms: tuple[Fact, ...], variables: dict[str, Any] | None = None) -> list[Any]:
            out = []
            for atom in atoms:
                fact = tuple(binding.get(a, a) for a in atom)
                if variables is None:
                    out.append(self.index.fact(fact))
                else:
                    out.append(self.index.atom(fact, variables, name))
            return out

        idx = self.index
        act = t.cls(name)
        act.instantiates = schema
        act.stepIndex = j
        act.groundAction = str(action)
        conds = []
        for k, c in enumerate(t.conditions):
            ce = self.tbox.CondPredicate(f"{name}_cond{k + 1}")
            self.link_new(
                ce,
                {
                    "forall": list(c.forall),
                    "when": ground(c.when, c.variables),
                    "whenNot": ground(c.when_not, c.variables),
                    "effNegA": ground(c.eff_neg, c.variables),
                    "effPosA": ground(c.eff_pos, c.variables),
                },
            )
            conds.append(ce)
        self.link_new(
            act,
            {
                "params": [idx.obj(a) for a in dict.fromkeys(action.args)],
                "pre": ground(t.pre),
                "preNot": ground(t.pre_not),
                "effNeg": ground(t.eff_neg),
                "effPos": ground(t.eff_pos),
                "condEff": conds,
            },
        )
        return act

    def _template(self, schema: Any) -> _Schema:
        """A TBox schema's class, parameters and lifted atoms, read once (the TBox is fixed)."""
        t = self._templates.get(schema.name)
        if t is None:
            params = sorted(schema.params, key=lambda p: p.position)

            def atoms(inds: Any) -> tuple[Fact, ...]:
                return tuple(read_atom(a) for a in inds)

            conditions = tuple(
                _Condition(
                    tuple(c.forall),
                    {v.variableName: v for v in c.forall},
                    atoms(c.when),
                    atoms(c.whenNot),
                    atoms(c.effNegA),
                    atoms(c.effPosA),
                )
                for c in schema.condEff
            )
            t = self._templates[schema.name] = _Schema(
                next(c for c in schema.is_a if c.name != "ActionSchema"),
                tuple(str(p.variableName) for p in params),
                atoms(schema.pre),
                atoms(schema.preNot),
                atoms(schema.effNeg),
                atoms(schema.effPos),
                conditions,
            )
        return t

    def read_steps(self, plan: Any) -> tuple[GroundStep, ...]:
        """The plan's steps as stored, ordered by ``stepIndex``."""
        out = []
        for act in sorted(plan.madeof, key=lambda a: a.stepIndex):
            conds = tuple(
                GroundCondition(
                    tuple(term(v) for v in sorted(c.forall, key=lambda v: v.position)),
                    tuple(read_atom(a) for a in c.when),
                    tuple(read_atom(a) for a in c.whenNot),
                    tuple(read_atom(a) for a in c.effNegA),
                    tuple(read_atom(a) for a in c.effPosA),
                )
                for c in act.condEff
            )
            text = str(act.groundAction).strip("()").split()
            out.append(
                GroundStep(
                    text[0],
                    tuple(text[1:]),
                    read_atoms(act.pre),
                    read_atoms(act.preNot),
                    read_atoms(act.effNeg),
                    read_atoms(act.effPos),
                    conds,
                )
            )
        return tuple(out)

    def destroy_plan(
        self, plan: str | None, problem: str | None, keep_states: bool = False
    ) -> None:
        """Remove a plan, its steps and conditional effects, its expected states (unless
        ``keep_states``: they are rewritten in place by the next plan) and its problem."""
        doomed = []
        p = None if plan is None else self.index.find(plan)
        if p is not None:
            doomed.append(p)
            if not keep_states:
                doomed += p.expectedState
            for act in p.madeof:
                doomed.append(act)
                for c in act.condEff:
                    doomed += [c, *c.when, *c.whenNot, *c.effNegA, *c.effPosA]
        q = None if problem is None else self.index.find(problem)
        if q is not None:
            doomed += [q, *q.init]
        with self.onto:
            for ind in doomed:
                self.index.forget(ind.name)
                ow.destroy_entity(ind)
