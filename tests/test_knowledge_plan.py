"""The knowledge base owns the plan: it gives the PDDL to plan with and stores what came back."""

from __future__ import annotations

import dataclasses
import json

import pytest

from planhrc.app.episode import build_episode
from planhrc.errors import InvalidValueError, PDDLError
from planhrc.execution.trace import decision_json
from planhrc.knowledge.base import MemoryKnowledgeBase
from planhrc.model.rotation import replay
from planhrc.model.task import Formulation
from planhrc.pddl.actions import GroundAction, render_plan
from planhrc.pddl.native import DomainOptions, generate_domain, generate_problem
from planhrc.planning.backend import BuiltinPlanner
from planhrc.planning.service import plan_and_validate
from planhrc.sim.scenario import parse_scenario
from tests.corpus import EXAMPLES

SCENARIO = (
    "name: kb-owns\nobject: {links: 4, orientations: 4}\n"
    "initial: [0, 90, 0, 270]\ngoal: [0, 0, 270, 90]\nperception: {mode: simulated}\n"
)


def test_memory_knowledge_base_plans_with_the_generated_pddl() -> None:
    task = EXAMPLES[0].task
    kb = MemoryKnowledgeBase(task.formulation)
    kb.set_goal(task.goal, task.formulation)
    enc = kb.encoding(task)
    assert enc.kind == f"native-{task.formulation.value}"
    assert enc.domain == generate_domain(DomainOptions.of(task))
    assert enc.problem == generate_problem(task)
    result = plan_and_validate(enc, BuiltinPlanner(), 60.0, validate=False)
    kb.store_plan(task.initial, result.plan, result.actions)
    assert kb.actions() == result.actions and kb.plan() == result.plan
    assert kb.expected_configurations() == tuple(replay(task.initial, result.plan))


def test_stored_actions_must_perform_the_plan() -> None:
    task = EXAMPLES[0].task
    kb = MemoryKnowledgeBase(task.formulation)
    kb.set_goal(task.goal, task.formulation)
    plan = plan_and_validate(kb.encoding(task), BuiltinPlanner(), 60.0, validate=False).plan
    assert len(plan) >= 2
    vocabulary = kb.encoding(task).vocabulary
    assert vocabulary is not None
    wrong = list(render_plan(vocabulary, task.initial, plan))
    wrong[0], wrong[1] = wrong[1], wrong[0]
    if wrong[0] != wrong[1]:
        with pytest.raises(InvalidValueError, match="does not perform"):
            kb.store_plan(task.initial, plan, wrong)
    with pytest.raises(InvalidValueError, match="ground actions for a plan"):
        kb.store_plan(task.initial, plan, wrong[:1])
    with pytest.raises(PDDLError, match="'fly' is not one of the domain's"):
        kb.store_plan(task.initial, plan, [GroundAction("fly", ("l1",))] * len(plan))


onto = pytest.importorskip(
    "planhrc.ontology.kb", reason="the ontology extra is not installed: pip install '.[ontology]'"
)


@pytest.mark.parametrize("example", [e for e in EXAMPLES if e.optimal][:6], ids=lambda e: e.name)
def test_ontology_knowledge_base_plans_with_the_ontology_pddl(example) -> None:
    task = example.task
    kb = onto.OntologyKnowledgeBase(
        task.object, formulation=task.formulation, motion=task.moves, ignore_collisions=True
    )
    kb.set_goal(task.goal, task.formulation)
    enc = kb.encoding(task)
    assert enc.kind == f"ontology-{task.formulation.value}"
    assert enc.domain == kb.domain_pddl() and enc.domain != generate_domain(DomainOptions.of(task))
    assert enc.problem == kb.problem_pddl()  # the ABox's problem_c, stated from the task
    result = plan_and_validate(enc, BuiltinPlanner(), 60.0)  # VAL judges against the ontology's
    assert result.has_plan and result.valid is True
    kb.store_plan(task.initial, result.plan, result.actions)
    assert kb.actions() == result.actions
    assert kb.expected_configurations() == tuple(replay(task.initial, result.plan))
    other = (
        Formulation.ABSOLUTE if task.formulation is Formulation.RELATIVE else Formulation.RELATIVE
    )
    with pytest.raises(InvalidValueError, match="another object or formulation"):
        kb.encoding(dataclasses.replace(task, formulation=other))


def test_the_loop_with_the_ontology_plans_from_the_ontology_and_the_trace_says_so() -> None:
    scenario = parse_scenario(SCENARIO)
    task = scenario.task
    kb = onto.OntologyKnowledgeBase(
        task.object, formulation=task.formulation, motion=task.moves, ignore_collisions=True
    )
    episode = build_episode(scenario, knowledge=kb, knowledge_label="ontology")
    summary = episode.run()
    assert summary.reached
    planned = [d for d in episode.trace.decisions if d.plan]
    assert planned and {d.source for d in planned} == {"ontology-relative"}
    assert json.loads(json.dumps(decision_json(planned[0])))["source"] == "ontology-relative"
    assert kb.abox.index.find("plan_c") is not None  # the plan followed is the ABox's
    memory = build_episode(parse_scenario(SCENARIO))
    memory.run()
    assert {d.source for d in memory.trace.decisions if d.plan} == {"native-relative"}
