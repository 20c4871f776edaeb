"""The SQLite quadstore survives a process killed with SIGKILL; RDF/XML export parses."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

pytest.importorskip(
    "owlready2", reason="the ontology extra is not installed: pip install '.[ontology]'"
)

from planhrc.errors import InvalidValueError
from planhrc.knowledge.state import expected_states, goal_facts, state_of
from planhrc.model.rotation import replay
from planhrc.ontology.kb import OntologyKnowledgeBase
from planhrc.planning.exact import plan_exact
from tests.corpus import EXAMPLES

ROOT = Path(__file__).resolve().parents[1]
TASK = next(e.task for e in EXAMPLES if e.name == "paper-3-4-absolute")

CHILD = textwrap.dedent(
    """
    import sys
    from planhrc.model.rotation import replay
    from planhrc.ontology.kb import OntologyKnowledgeBase
    from planhrc.planning.exact import plan_exact
    from tests.corpus import EXAMPLES

    task = next(e.task for e in EXAMPLES if e.name == "paper-3-4-absolute")
    plan = plan_exact(task).plan
    kb = OntologyKnowledgeBase(task.object, sys.argv[1], formulation=task.formulation)
    kb.set_goal(task.goal, task.formulation)
    kb.perceive(task.initial, 0.0)
    kb.store_plan(task.initial, plan)
    configs = replay(task.initial, plan)
    i = 0
    while True:  # perceive forever, as the live loop does, until killed
        i += 1
        kb.perceive(configs[i % len(configs)], float(i))
        print(i, flush=True)
    """
)


def test_a_killed_process_leaves_goal_plan_expected_and_perceived_states_intact(
    tmp_path: Path,
) -> None:
    db = tmp_path / "kb.sqlite3"
    env = {**os.environ, "PYTHONPATH": f"{ROOT / 'src'}{os.pathsep}{ROOT}"}
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(db)], stdout=subprocess.PIPE, text=True, cwd=ROOT, env=env
    )
    assert child.stdout is not None
    last = 0
    for line in child.stdout:
        last = int(line)
        if last >= 200:
            break
    os.kill(child.pid, signal.SIGKILL)  # mid-write, most likely
    child.wait(timeout=10)
    assert child.returncode == -signal.SIGKILL
    # Lines printed before the kill may still sit in the pipe: the last one is what counts.
    for line in child.stdout.read().split():
        last = max(last, int(line))

    kb = OntologyKnowledgeBase(None, db)  # the object comes back from the store
    plan = plan_exact(TASK).plan
    configs = replay(TASK.initial, plan)
    assert kb.object == TASK.object and kb.formulation is TASK.formulation
    assert kb.goal_state() == goal_facts(TASK.goal, TASK.formulation)
    assert kb.plan() == plan
    assert kb.expected() == expected_states(TASK.initial, plan, TASK.formulation)
    committed = {state_of(configs[i % len(configs)], TASK.formulation) for i in (last, last + 1)}
    assert kb.current() in committed  # the last printed perception, or one committed after it
    assert kb.verify() == []
    assert kb.preconditions(0) and kb.first_compatible() is not None
    kb.close()


def test_reopening_with_another_object_is_refused(tmp_path: Path) -> None:
    db = tmp_path / "kb.sqlite3"
    OntologyKnowledgeBase(TASK.object, db).close()
    other = EXAMPLES[2].task.object
    with pytest.raises(InvalidValueError, match="another object"):
        OntologyKnowledgeBase(other, db)
    with pytest.raises(InvalidValueError, match="holds no knowledge base"):
        OntologyKnowledgeBase(None, tmp_path / "empty.sqlite3")


def test_export_is_rdf_xml_that_rdflib_parses(tmp_path: Path) -> None:
    import rdflib

    kb = OntologyKnowledgeBase(TASK.object, formulation=TASK.formulation)
    kb.set_goal(TASK.goal, TASK.formulation)
    kb.perceive(TASK.initial, 0.0)
    kb.store_plan(TASK.initial, plan_exact(TASK).plan)
    out = kb.export(tmp_path / "kb.owl")
    g = rdflib.Graph().parse(out, format="xml")
    owl, rdf = rdflib.OWL, rdflib.RDF
    tbox, abox = "http://planhrc.org/ontology/tbox#", "http://planhrc.org/ontology/abox#"
    assert set(g.subjects(rdf.type, owl.Ontology)) == {
        rdflib.URIRef("http://planhrc.org/ontology/abox")
    }
    assert (rdflib.URIRef(abox + "plan_c_a1"), rdf.type, owl.NamedIndividual) in g
    assert (rdflib.URIRef(tbox + "HasOrientation"), rdf.type, owl.Class) in g
    assert len(list(g.subjects(rdf.type, rdflib.URIRef(tbox + "State")))) >= 4  # c, g, e1..e3
