"""The ontology as the cooperation loop's knowledge base (Section 4.2, docs/spec.md §4).

The ABox is the source of truth: every call writes it and commits, and a reopened knowledge base
rebuilds its state from it. A Python mirror of the same facts (frozensets) answers the loop's
compatibility questions D(s) ⊑ D(s′) in microseconds; ``verify`` checks it against the ABox.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from planhrc.errors import InvalidValueError, UnsupportedError
from planhrc.knowledge.base import KnowledgeBase, checked_actions, first_compatible
from planhrc.knowledge.state import Fact, State, compatible, goal_facts, state_of
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Goal
from planhrc.model.geometry_spec import ANCHORED_NO_UPSTREAM
from planhrc.model.rotation import MotionModel, Rotation, replay
from planhrc.model.task import Formulation, PlanningTask
from planhrc.ontology import abox as ab
from planhrc.ontology.expected import GroundStep, expected_from_steps
from planhrc.ontology.facts import read_atoms
from planhrc.ontology.readback import StateReader, degrees_of
from planhrc.ontology.reasoner import Consistency, check_consistency
from planhrc.ontology.schemas import domain_model
from planhrc.ontology.store import commit, export_rdfxml, open_world
from planhrc.ontology.tbox import VERSION, define_tbox
from planhrc.ontology.translate import domain_pddl, problem_pddl
from planhrc.pddl.actions import GroundAction
from planhrc.pddl.encoding import Encoding
from planhrc.pddl.names import joint_name, orientation_name
from planhrc.pddl.native import NativeVocabulary

PERCEIVED, GOAL, PROBLEM, PLAN = "state_c", "state_g", "problem_c", "plan_c"


def _require_physical(obj: ArticulatedObject, motion: MotionModel) -> None:
    """Refuse an anchored object's upstream turns outside the abstract model (docs/spec.md §8.5)."""
    if obj.anchored and motion.has_upstream:
        raise UnsupportedError(
            f"{ANCHORED_NO_UPSTREAM}; open the knowledge base with ignore_collisions=True "
            "(planhrc: --ignore-collisions) for the paper's abstract model"
        )


class OntologyKnowledgeBase:
    """A ``KnowledgeBase`` on OWL individuals (eq. 18–26) in an owlready2 World of its own."""

    _config: Configuration | None
    _goal: State
    _goal_value: Goal | None
    _current: State
    _static: State
    _time: float
    _perceived: dict[str, tuple[str, ...]]
    _plan: tuple[Rotation, ...]
    _actions: tuple[GroundAction, ...]
    _expected: tuple[State, ...]
    _configs: tuple[Configuration, ...]
    _pre: tuple[State, ...]
    _problem_of: Configuration | None
    _problem_init: State | None
    _written: tuple[State, ...]

    def __init__(
        self,
        obj: ArticulatedObject | None = None,
        path: str | Path | None = None,
        *,
        formulation: Formulation = Formulation.RELATIVE,
        motion: MotionModel | None = None,
        ignore_collisions: bool = False,
    ) -> None:
        if obj is not None and motion is not None and not ignore_collisions:
            _require_physical(obj, motion)
        self.path = Path(path) if path is not None else None
        self.world = open_world(path)
        self.tbox = define_tbox(self.world)
        self.abox = ab.ABox(self.world, self.tbox)
        stored = self.abox.stored_object()
        if stored is None:
            if obj is None:
                raise InvalidValueError(
                    f"{path} holds no knowledge base; give the object to create one"
                )
            motion = motion or MotionModel.for_object(obj)
            self.abox.register(obj, motion, PERCEIVED)
            self.abox.onto["object"].formulation = formulation.value
        else:
            if obj is not None and obj != stored[0]:
                raise InvalidValueError(f"{path} describes another object; open it without one")
            if motion is not None and motion != stored[1]:
                raise InvalidValueError(f"{path} was created with another motion model")
            obj, motion = stored
            formulation = Formulation(self.abox.onto["object"].formulation)
            if not ignore_collisions:
                try:
                    _require_physical(obj, motion)
                except UnsupportedError:
                    self.world.close()
                    raise
        self.object: ArticulatedObject = obj
        self.motion: MotionModel = motion
        self.formulation = formulation
        o = obj.orientations
        self._names = [orientation_name(a) for a in o.angles]
        self._index = {n: i for i, n in enumerate(self._names)}
        self._joints = [joint_name(k) for k in range(1, obj.n + 1)]
        self._reader = StateReader(obj, formulation)
        self._connected = ab.connected_facts(obj)
        self._problem_of = None
        self._domains: dict[tuple[str, str, bool, bool], str] = {}
        self._load()
        commit(self.world)

    # -- the KnowledgeBase protocol -------------------------------------------------------
    def set_goal(self, goal: Goal, formulation: Formulation) -> None:
        """State(state_g) with the goal's predicates; a new formulation re-expresses state_c."""
        if goal.object != self.object:
            raise InvalidValueError("the goal is for another object than the knowledge base's")
        facts = goal_facts(goal, formulation)
        if formulation is not self.formulation:
            self.formulation = formulation
            self._reader = StateReader(self.object, formulation)
            self.abox.onto["object"].formulation = formulation.value
            self._static = ab.static_facts(self.object, self.motion, formulation)
            if self._config is not None:
                self._write_perceived(self._values(self._config), self._time)
        known = self.abox.index.find(GOAL) is not None
        ind = self.abox.write_state(GOAL, facts, self._goal if known else None)
        ind.formulation = formulation.value
        self._goal, self._goal_value = facts, goal
        self.domain_pddl()  # generated once per task, not in the first planning decision
        commit(self.world)

    def perceive(self, config: Configuration, time: float) -> State:
        """Update state_c by changing only the joints whose orientation changed; commit."""
        if config.object != self.object:
            raise InvalidValueError("the perceived configuration is of another object")
        self._write_perceived(self._values(config), time)
        self._config = config
        return self._current

    def goal_state(self) -> State:
        """The goal's predicates."""
        return self._goal

    def encoding(self, task: PlanningTask) -> Encoding:
        """The PDDL to plan with, as docs/spec.md §4.2 and §4.3 say: the domain by querying the
        TBox, the problem (``problem_c``: the task's initial state to the stored goal) by querying
        the ABox."""
        if task.object != self.object or task.formulation is not self.formulation:
            raise InvalidValueError(
                "the task is for another object or formulation than the knowledge base's"
            )
        if task.moves != self.motion:
            raise InvalidValueError("the task has another motion model than the knowledge base")
        self._task(task.initial)  # a goal is stored
        self.abox.destroy_plan(PLAN, None, keep_states=True)
        self._plan, self._actions, self._expected, self._configs, self._pre = (), (), (), (), ()
        problem = self._write_problem(task.initial, PROBLEM)
        self._problem_of = task.initial
        commit(self.world)
        kind = f"ontology-{self.formulation.value}"
        return Encoding.of_texts(
            task, self.domain_pddl(), problem_pddl(problem), NativeVocabulary(task), kind
        )

    def store_plan(
        self,
        initial: Configuration,
        plan: Sequence[Rotation],
        actions: Sequence[GroundAction] | None = None,
    ) -> None:
        """Problem (eq. 25), the plan's Action individuals and se_1..se_(N+1) by eq. 6–7."""
        task = self._task(initial)
        steps = tuple(plan)
        for j, r in enumerate(steps, 1):
            if not self.motion.allows(r):
                raise InvalidValueError(
                    f"step {j} ({r.describe()}) is not a rotation the object admits"
                )
        replay(initial, steps)  # raises for a step past a joint limit
        ground = checked_actions(NativeVocabulary(task), initial, steps, actions)
        problem = self.abox.index.find(PROBLEM) if self._problem_of == initial else None
        if problem is None:  # no encoding asked for this initial state: state the problem now
            self.abox.destroy_plan(PLAN, None, keep_states=True)
            problem = self._write_problem(initial, PROBLEM)
        schemas = {s.is_a[0].pddlName[0].lower(): s for s in self._domain().hasSchema}
        plan_ind = self.abox.write_plan(PLAN, problem, [(schemas[a.name], a) for a in ground])
        self._problem_of = None
        read = self.abox.read_steps(plan_ind)
        expected = expected_from_steps(state_of(initial, self.formulation), self._static, read)
        plan_ind.expectedState = self._write_expected(expected)
        self._plan, self._actions, self._expected = steps, ground, expected
        self._configs = self._reader.configurations(expected, initial)
        self._pre = tuple(self._normative(s) for s in read)
        commit(self.world)

    def plan(self) -> tuple[Rotation, ...]:
        """The current plan."""
        return self._plan

    def actions(self) -> tuple[GroundAction, ...]:
        """The current plan's ground actions, as stored in the ABox."""
        return self._actions

    def expected_configurations(self) -> tuple[Configuration, ...]:
        """The configurations the ABox's expected states se_1..se_(N+1) describe."""
        return self._configs

    def expected(self) -> tuple[State, ...]:
        """se_1..se_(N+1) of the current plan."""
        return self._expected

    def preconditions(self, step: int) -> State:
        """pre(a_step): the step's normative preconditions on perceived predicates (Section 4.2)."""
        return self._pre[step]

    # -- more than the protocol -------------------------------------------------------------
    def current(self) -> State:
        """The last perceived state s_c."""
        return self._current

    def compatible(self, required: State) -> bool:
        """D(s_c) ⊑ D(required): every predicate of ``required`` holds in the perceived state."""
        return compatible(self._current, required)

    def first_compatible(self, start: int = 0) -> int | None:
        """The first expected state (from ``start``) the perceived state is compatible with."""
        return first_compatible(self._current, self._expected, start)

    def compatible_in_abox(self, required: str, state: str = PERCEIVED) -> bool:
        """The same question answered by reading both State individuals from the ABox."""
        return self._read(required) <= self._read(state)

    def perceive_facts(self, facts: Iterable[Fact], time: float) -> State:
        """Record raw HasOrientation facts (possibly contradictory) for the reasoner to judge."""
        values: dict[str, list[str]] = {j: [] for j in self._joints}
        for f in facts:
            if f[0] != "hasorientation" or len(f) != 3 or f[2] not in values:
                raise InvalidValueError(
                    f"{f}: a perceived fact is (hasorientation ANGLE jK), K in 1..{self.object.n}"
                )
            values[f[2]].append(f[1])
        self._write_perceived({j: tuple(v) for j, v in values.items()}, time)
        self._config = None
        return self._current

    def domain_pddl(self) -> str:
        """The PDDL domain of the current formulation and options, from the TBox: generated once
        per structural version (the TBox's version, the formulation and the options), since the
        TBox does not change while the knowledge base is open."""
        key = (VERSION, self.formulation.value, *self._options())
        text = self._domains.get(key)
        if text is None:
            text = self._domains[key] = domain_pddl(self.tbox, self.formulation.value, *key[2:])
        return text

    def problem_pddl(self, initial: Configuration | None = None, name: str = PROBLEM) -> str:
        """PDDL of a new Problem individual from ``initial`` to the goal, or of the stored one."""
        if initial is None:
            problem = self.abox.index.find(PROBLEM)
            if problem is None:
                raise InvalidValueError("no problem stored yet: store a plan first")
            return problem_pddl(problem)
        self._task(initial)
        problem = self._write_problem(initial, name)
        commit(self.world)
        return problem_pddl(problem)

    @property
    def perceived_configuration(self) -> Configuration | None:
        """The last perceived configuration (None before one, or after raw facts)."""
        return self._config

    def check(self) -> Consistency:
        """HermiT's consistency verdict on the TBox and ABox, explained (not for the live loop)."""
        per_joint = [self.abox.index.obj(f"{PERCEIVED}_hasorientation_{j}") for j in self._joints]
        values = self.object.orientations.describe()
        return check_consistency(self.world, self.abox.onto, set(self._names), per_joint, values)

    def export(self, target: str | Path) -> Path:
        """RDF/XML of the TBox and ABox in one file (Protégé opens it)."""
        commit(self.world)
        return export_rdfxml(self.world, ab.IRI, target)

    def verify(self) -> list[str]:
        """Differences between the Python mirror and the ABox (empty when they agree)."""
        out = []
        checks = [("state_c", self._current, PERCEIVED), ("state_g", self._goal, GOAL)]
        checks += [(f"state_e{i + 1}", s, f"state_e{i + 1}") for i, s in enumerate(self._expected)]
        for label, mine, name in checks:
            if self._read(name) != mine:
                out.append(f"{label} differs from the ABox")
        return out

    def close(self) -> None:
        """Commit and release the quadstore."""
        commit(self.world)
        self.world.close()

    # -- internals ----------------------------------------------------------------------------
    def _read(self, name: str) -> State:
        """A state from the ABox; the perceived one joint by joint (a joint may be unread)."""
        if name != PERCEIVED:
            return self.abox.read_state(name)
        facts = set(self._connected)
        for j in self._joints:
            ind = self.abox.index.obj(f"{PERCEIVED}_hasorientation_{j}")
            facts |= {("hasorientation", o.name, j) for o in ind.arg2}
        return frozenset(facts)

    def _options(self) -> tuple[bool, bool]:
        return self.motion.has_upstream, self.object.bounded

    def _domain(self) -> Any:
        return domain_model(self.tbox, self.formulation.value, *self._options())

    def _task(self, initial: Configuration) -> PlanningTask:
        if self._goal_value is None:
            raise InvalidValueError("no goal in the knowledge base: call set_goal first")
        return PlanningTask(
            self.object, initial, self._goal_value, self.formulation, self.motion, PROBLEM
        )

    def _write_problem(self, initial: Configuration, name: str) -> Any:
        """The problem from ``initial`` to the goal; ``problem_c`` is rewritten in place (only the
        init facts that changed since the last one), any other name is stated afresh."""
        init = state_of(initial, self.formulation) | self._static
        goal = self.abox.state(GOAL)
        if name != PROBLEM:
            self.abox.destroy_plan(None, name)
            return self.abox.problem(name, init, goal, self.formulation, self._options())
        old, self._problem_init = self._problem_init, None  # unknown should the write fail
        problem = self.abox.problem(name, init, goal, self.formulation, self._options(), old)
        self._problem_init = init
        return problem

    def _write_expected(self, expected: tuple[State, ...]) -> list[Any]:
        """State(state_e1..state_e(N+1)): the individuals of the previous plan are rewritten in
        place (only the facts that differ), the ones past N+1 removed."""
        written, self._written = self._written, ()  # unknown should a write fail
        states = []
        for i, se in enumerate(expected):
            old = written[i] if i < len(written) else None
            ind = self.abox.write_state(f"state_e{i + 1}", se, old)
            if ind.stepIndex != i:
                ind.stepIndex = i
            states.append(ind)
        k = len(expected) + 1
        while self.abox.index.find(f"state_e{k}") is not None:
            self.abox.index.destroy(f"state_e{k}")
            k += 1
        self._written = expected
        return states

    def _values(self, config: Configuration) -> dict[str, tuple[str, ...]]:
        c = config.to(self.formulation.frame)
        return {j: (self._names[i],) for j, i in zip(self._joints, c.indices, strict=True)}

    def _write_perceived(self, values: dict[str, tuple[str, ...]], time: float) -> None:
        idx = self.abox.index
        before = {o for orients in self._perceived.values() for o in orients}
        with self.abox.onto:
            for j, orients in values.items():
                if self._perceived.get(j) != orients:
                    ind = idx.obj(f"{PERCEIVED}_hasorientation_{j}")
                    ind.arg2 = [idx.orientation(o, degrees_of(o)) for o in orients]
                    self._perceived[j] = orients
            self.abox.state(PERCEIVED).perceivedAt = float(time)
            after = {o for orients in self._perceived.values() for o in orients}
            for stale in before - after - self._index.keys():
                idx.destroy(stale)  # an angle outside O that no perception asserts any more
        self._time = time
        self._current = self._connected | frozenset(
            ("hasorientation", o, j) for j, orients in self._perceived.items() for o in orients
        )
        commit(self.world)

    def _normative(self, step: GroundStep) -> State:
        joints = set(self._joints)
        return frozenset(f for f in step.pre if f[0] == "hasorientation" and f[2] in joints)

    def _load(self) -> None:
        """Rebuild the mirror from the ABox (a fresh or a reopened knowledge base)."""
        idx = self.abox.index
        self._static = ab.static_facts(self.object, self.motion, self.formulation)
        self._perceived = {}
        for j in self._joints:
            ind = idx.obj(f"{PERCEIVED}_hasorientation_{j}")
            self._perceived[j] = tuple(o.name for o in ind.arg2)
        self._current = self._connected | frozenset(
            ("hasorientation", o, j) for j, orients in self._perceived.items() for o in orients
        )
        state_c = idx.find(PERCEIVED)
        self._time = float(state_c.perceivedAt or 0.0)
        self._config = self._reader.configuration(self._current)
        self._goal = self.abox.read_state(GOAL)
        self._goal_value = self._reader.goal(self._goal) if self._goal else None
        self._plan, self._actions, self._expected, self._configs, self._pre = (), (), (), (), ()
        self._written = ()
        problem = idx.find(PROBLEM)
        inits = list(problem.init) if problem is not None else []
        self._problem_init = read_atoms(inits[0].madeof) if len(inits) == 1 else None
        plan = idx.find(PLAN)
        if plan is None or self._goal_value is None:
            return
        (problem,) = [plan.solves]
        (init,) = problem.init
        initial = self._reader.configuration(read_atoms(init.madeof))
        if initial is None:
            raise InvalidValueError(f"{PROBLEM}'s initial state is not a configuration")
        vocab = NativeVocabulary(self._task(initial))
        steps = self.abox.read_steps(plan)
        self._actions = tuple(GroundAction(s.action, s.args) for s in steps)
        self._plan = tuple(vocab.interpret(a) for a in self._actions)
        states = sorted(plan.expectedState, key=lambda s: s.stepIndex)
        self._expected = tuple(read_atoms(s.madeof) for s in states)
        names = [f"state_e{i + 1}" for i in range(len(states))]
        self._written = self._expected if [s.name for s in states] == names else ()
        self._configs = self._reader.configurations(self._expected, initial)
        self._pre = tuple(self._normative(s) for s in steps)


def _conforms(kb: OntologyKnowledgeBase) -> KnowledgeBase:
    """Static proof (mypy) that the ontology implements the loop's contract."""
    return kb
