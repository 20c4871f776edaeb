"""HermiT consistency checks with explanations, and the ``planhrc ontology`` commands."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

pytest.importorskip(
    "owlready2", reason="the ontology extra is not installed: pip install '.[ontology]'"
)

from planhrc.cli.main import main
from planhrc.ontology.kb import OntologyKnowledgeBase
from planhrc.ontology.reasoner import hermit_file
from planhrc.planning.exact import plan_exact
from tests.corpus import EXAMPLES

pytestmark = pytest.mark.skipif(shutil.which("java") is None, reason="HermiT needs java on PATH")

TASK = next(e.task for e in EXAMPLES if e.name == "paper-3-4")


@pytest.fixture(scope="module")
def kb() -> OntologyKnowledgeBase:
    kb = OntologyKnowledgeBase(TASK.object, formulation=TASK.formulation)
    kb.set_goal(TASK.goal, TASK.formulation)
    kb.perceive(TASK.initial, 0.0)
    kb.store_plan(TASK.initial, plan_exact(TASK).plan)
    return kb


def test_a_planned_knowledge_base_is_consistent(kb: OntologyKnowledgeBase) -> None:
    verdict = kb.check()
    assert verdict.consistent and not verdict.violations
    assert verdict.explain().startswith("consistent (HermiT")


def test_a_joint_in_two_orientations_is_inconsistent(kb: OntologyKnowledgeBase) -> None:
    kb.perceive_facts(
        [
            ("hasorientation", "angle0", "j1"),
            ("hasorientation", "angle90", "j2"),
            ("hasorientation", "angle180", "j2"),
            ("hasorientation", "angle0", "j3"),
        ],
        1.0,
    )
    verdict = kb.check()
    assert not verdict.consistent and verdict.confirmed
    (v,) = verdict.violations
    assert "j2 is perceived in 2 orientations at once (90° and 180°)" in v.message
    assert "exactly one orientation per joint (eq. 9)" in v.message
    kb.perceive(TASK.initial, 2.0)


def test_an_orientation_outside_o_is_inconsistent_and_goes_away(kb: OntologyKnowledgeBase) -> None:
    kb.perceive_facts(
        [
            ("hasorientation", "angle0", "j1"),
            ("hasorientation", "angle100", "j2"),
            ("hasorientation", "angle0", "j3"),
        ],
        3.0,
    )
    verdict = kb.check()
    assert not verdict.consistent and verdict.confirmed
    (v,) = verdict.violations
    assert (
        "j2 is perceived at 100°, which is not an allowed orientation: O = {0, 90, 180, 270}"
        in v.message
    )
    kb.perceive(TASK.initial, 4.0)  # a good reading replaces it, and the stray angle is removed
    assert kb.abox.index.find("angle100") is None
    assert kb.check().consistent


def test_the_export_loads_in_the_owl_api(kb: OntologyKnowledgeBase, tmp_path: Path) -> None:
    out = kb.export(tmp_path / "kb.owl")
    ok, message = hermit_file(out)  # HermiT parses with the OWL API, as Protégé does
    assert ok, message


def test_cli_plan_show_check_export(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    db = tmp_path / "kb.sqlite3"
    obj = ["--links", "3", "--orientations", "4"]
    assert (
        main(["ontology", "plan", "--db", str(db), *obj, "--init", "0,270,0", "--goal", "0,0,90"])
        == 0
    )
    assert main(["ontology", "show", "--db", str(db)]) == 0
    shown = capsys.readouterr().out
    assert "plan_c" in shown and "j1=0 j2=0 j3=90" in shown and "se_1" in shown
    bad = ["--perceived", "j1=0,j2=90,j2=180,j3=0"]
    assert main(["ontology", "check", "--db", str(db), *bad]) == 1
    assert "2 orientations at once" in capsys.readouterr().out
    assert main(["ontology", "show", "--db", str(db)]) == 0  # the what-if left the store alone
    assert "perceived (state_c): j1=0 j2=270 j3=0" in capsys.readouterr().out
    assert main(["ontology", "show", "--db", str(db), "--pddl", "domain"]) == 0
    assert "(:action RotateClockwise" in capsys.readouterr().out
    assert main(["ontology", "show", "--db", str(db), "--pddl", "problem"]) == 0
    assert "(:goal (and" in capsys.readouterr().out
    assert main(["ontology", "export", "--db", str(db), str(tmp_path / "kb.owl")]) == 0
    assert "triples (RDF/XML)" in capsys.readouterr().out
    assert main(["ontology", "show", "--db", str(tmp_path / "missing.sqlite3")]) == 2
    assert "does not exist" in capsys.readouterr().err
