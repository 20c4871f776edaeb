"""Incremental ABox writes: a knowledge base that rewrites only what changed between plans holds
the same ABox and plans from the same PDDL as a fresh one that writes everything (issue 12)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip(
    "owlready2", reason="the ontology extra is not installed: pip install '.[ontology]'"
)

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planhrc.knowledge.state import state_of
from planhrc.model.configuration import Configuration, Frame
from planhrc.model.rotation import replay
from planhrc.model.task import Formulation, PlanningTask
from planhrc.ontology.kb import OntologyKnowledgeBase
from planhrc.ontology.translate import domain_pddl
from planhrc.pddl.encoding import Encoding
from planhrc.planning.exact import plan_exact
from tests.corpus import EXAMPLES, make_task

TASKS = {
    "relative": EXAMPLES[2].task,  # the wooden object: 5 links, 8 orientations
    "absolute": make_task(
        4, 4, [0, 90, 180, 270], [0, 0, 90, 90], formulation=Formulation.ABSOLUTE
    ),
    "upstream": make_task(4, 4, [0, 90, 0, 270], [90, 0, 90, 0], upstream=True),
}


def _kb(task: PlanningTask, path: Path | None = None) -> OntologyKnowledgeBase:
    kb = OntologyKnowledgeBase(
        task.object, path, formulation=task.formulation, motion=task.moves, ignore_collisions=True
    )
    kb.set_goal(task.goal, task.formulation)
    return kb


def _plan(kb: OntologyKnowledgeBase, task: PlanningTask, c: Configuration) -> Encoding:
    """One planning decision of the loop: perceive, encode, plan, store."""
    kb.perceive(c, 1.0)
    t = dataclasses.replace(task, initial=c)
    encoding = kb.encoding(t)
    result = plan_exact(t)
    assert result.plan is not None
    kb.store_plan(c, result.plan)
    return encoding


def _names(inds: Any) -> list[str]:
    return sorted(str(i.name) for i in inds)


def _live(kb: OntologyKnowledgeBase) -> dict[str, Any]:
    """What the loop's ABox says now: every state's facts, the problem and the plan as stored."""
    idx, read = kb.abox.index, kb.abox.read_state
    problem, plan = idx.find("problem_c"), idx.find("plan_c")
    states = _names(plan.expectedState)
    k = len(states) + 1
    return {
        "perceived": read("state_c"),
        "goal": read("state_g"),
        "init": read("problem_c_init"),
        "problem": (_names(problem.init), _names(problem.goal), problem.describedBy.name),
        "plan": [(a.stepIndex, a.groundAction) for a in sorted(plan.madeof, key=str)],
        "solves": plan.solves.name,
        "expected": [(s, idx.find(s).stepIndex, read(s)) for s in states],
        "beyond": idx.find(f"state_e{k}"),  # no state of an earlier, longer plan is left
    }


configurations = st.sampled_from(sorted(TASKS)).flatmap(
    lambda name: st.tuples(
        st.just(name),
        st.lists(
            st.lists(
                st.integers(0, TASKS[name].object.orientations.size - 1),
                min_size=TASKS[name].object.n - 1,
                max_size=TASKS[name].object.n - 1,
            ),
            min_size=1,
            max_size=4,
        ),
    )
)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(configurations)
def test_incremental_writes_leave_the_abox_and_the_pddl_of_a_full_rewrite(
    case: tuple[str, list[list[int]]],
) -> None:
    name, rows = case
    task = TASKS[name]
    kb = _kb(task)
    for row in rows:  # random perceptions, each planned from like a replan of the loop
        c = Configuration(task.object, Frame.RELATIVE, (0, *row))
        encoding = _plan(kb, task, c)
        fresh = _kb(task)
        expected = _plan(fresh, task, c)
        assert (encoding.domain, encoding.problem) == (expected.domain, expected.problem)
        assert _live(kb) == _live(fresh)
        assert kb.expected() == fresh.expected() and kb.plan() == fresh.plan()
        assert kb.verify() == []
        fresh.close()
    kb.close()


def test_a_shorter_plan_removes_the_expected_states_past_its_end() -> None:
    task = TASKS["relative"]
    kb = _kb(task)
    _plan(kb, task, task.initial)
    n = len(kb.plan())
    later = replay(task.initial, kb.plan())[n - 2]  # two steps from the goal
    _plan(kb, task, later)
    assert len(kb.plan()) == 2 and kb.abox.index.find("state_e3") is not None
    assert kb.abox.index.find("state_e4") is None and kb.verify() == []


def _rows(kb: OntologyKnowledgeBase, write: Any) -> int:
    """How many quadstore rows a write changes."""
    db = kb.world.graph.db
    before = db.total_changes
    write()
    return int(db.total_changes - before)


def test_the_problem_is_rewritten_only_where_the_initial_state_changed() -> None:
    task = TASKS["relative"]
    kb = _kb(task)
    kb.perceive(task.initial, 1.0)
    whole = _rows(kb, lambda: kb.encoding(task))
    assert whole > len(kb.abox.read_state("problem_c_init"))  # the first problem: every fact
    moved = dataclasses.replace(
        task, initial=Configuration(task.object, Frame.RELATIVE, (0, 1, 6, 2, 0))
    )  # j3 turned by one step
    assert 0 < _rows(kb, lambda: kb.encoding(moved)) <= 10  # one fact out, one (new) in
    assert _rows(kb, lambda: kb.encoding(moved)) == 0  # nothing changed: nothing written
    fresh = _kb(task)
    assert kb.encoding(moved).problem == fresh.encoding(moved).problem


def test_a_replan_rewrites_the_expected_states_in_place() -> None:
    task = TASKS["relative"]
    kb = _kb(task)
    _plan(kb, task, task.initial)
    t = dataclasses.replace(
        task, initial=Configuration(task.object, Frame.RELATIVE, (0, 1, 6, 2, 0))
    )
    plan = plan_exact(t).plan
    assert plan is not None
    fresh = _kb(task)  # nothing to rewrite in place: the states are written whole
    rows = []
    for base in (kb, fresh):
        base.perceive(t.initial, 2.0)
        base.encoding(t)
        rows.append(_rows(base, lambda b=base: b.store_plan(t.initial, plan)))
    assert rows[0] < rows[1]
    assert _live(kb) == _live(fresh) and kb.verify() == []


def test_the_domain_is_generated_once_and_is_the_tboxs() -> None:
    task = TASKS["upstream"]
    kb = _kb(task)
    first = kb.domain_pddl()
    assert kb.domain_pddl() is first  # cached, not regenerated per decision
    assert first == domain_pddl(kb.tbox, task.formulation.value, True, False)
    kb.set_goal(task.goal, Formulation.ABSOLUTE)  # another formulation: another domain
    assert kb.domain_pddl() == domain_pddl(kb.tbox, "absolute", True, False) != first


def test_a_reopened_knowledge_base_keeps_rewriting_in_place(tmp_path: Path) -> None:
    task = TASKS["relative"]
    path = tmp_path / "kb.sqlite3"
    kb = _kb(task, path)
    _plan(kb, task, task.initial)
    kb.close()
    again = OntologyKnowledgeBase(path=path, ignore_collisions=True)
    later = replay(task.initial, again.plan())[3]
    _plan(again, task, later)
    fresh = _kb(task)
    _plan(fresh, task, later)
    assert _live(again) == _live(fresh) and again.verify() == []
    again.close()


def test_new_links_written_in_one_batch_are_the_triples_owlready2_writes_for_the_lists() -> None:
    task = TASKS["absolute"]
    kb = _kb(task)
    abox, db = kb.abox, kb.world.graph.db
    facts = state_of(task.initial, task.formulation) | kb.goal_state()
    batch = abox.write_state("state_batch", facts)  # a new state: the batch insert
    with abox.onto:
        lists = kb.tbox.State("state_lists")
        lists.madeof = abox.index.facts(facts)  # owlready2's own list assignment

    def rows(ind: Any) -> list[tuple[int, int, int]]:
        query = "SELECT c, p, o FROM objs WHERE s=?"
        return sorted(db.execute(query, (ind.storid,)).fetchall())

    assert rows(batch) == rows(lists) and len(rows(batch)) > len(facts)  # the type triple too
    assert abox.read_state("state_batch") == facts == abox.read_state("state_lists")
    kb.store_plan(task.initial, plan_exact(task).plan or ())
    step = kb.abox.index.find("plan_c_a1")
    again = {  # the step's lists as owlready2 reads them back from the quadstore
        p: sorted(str(v.name) for v in getattr(step, p))
        for p in ("params", "pre", "preNot", "effNeg", "effPos", "condEff")
    }
    assert again["params"] and again["pre"] and again["effPos"] and again["condEff"]
    (cond,) = step.condEff
    assert cond.forall and cond.when and cond.effPosA
    assert kb.verify() == []
