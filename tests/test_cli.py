"""The ``planhrc`` CLI: plan and solve outputs, and one-line errors with exit code 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from planhrc.cli.main import main

PACO = Path(__file__).parent / "fixtures" / "paco"


def _json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict:  # type: ignore[type-arg]
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_plan_json(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "o"
    data = _json(
        capsys,
        [
            "plan",
            "--links",
            "3",
            "--orientations",
            "4",
            "--init",
            "0,270,0",
            "--goal",
            "0,0,90",
            "--out",
            str(out),
            "--json",
        ],
    )
    assert data["status"] == "solved_optimally" and data["length"] == 2
    assert data["optimal"] is True and data["valid"] is True and data["time_s"] >= 0
    assert data["plan"][0] == {
        "joint": 2,
        "direction": "clockwise",
        "moving": "downstream",
        "pddl": "(rotateclockwise l2 l1 j2 angle270 angle0)",
    }
    assert {p.name for p in out.iterdir()} >= {"domain.pddl", "problem.pddl", "plan.txt"}


def test_plan_absolute_upstream_dont_care(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    data = _json(
        capsys,
        [
            "plan",
            "--links",
            "4",
            "--orientations",
            "8",
            "--init",
            "0,45,90,90",
            "--goal",
            "45,*,*,90",
            "--frame",
            "absolute",
            "--formulation",
            "absolute",
            "--upstream",
            "--json",
            "--picture",
            str(tmp_path / "p.png"),
        ],
    )
    assert data["valid"] is True and data["length"] >= 1
    assert (tmp_path / "p.png").stat().st_size > 1000


def test_solve_published_oriented(capsys: pytest.CaptureFixture[str]) -> None:
    prob = PACO / "problems/simple/oriented/3_4_d1/problem_oriented_3_4_d1_n1.pddl"
    data = _json(capsys, ["solve", str(PACO / "domains/oriented/domain.pddl"), str(prob), "--json"])
    assert data["length"] == 2 and data["valid"] is True
    assert any(
        s["pddl"].startswith("(decrease_angle link2 link3 joint2 joint_ground")
        for s in data["plan"]
    )
    assert "overloads" in data["val_note"]


def test_solve_own_files(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    main(
        [
            "plan",
            "--links",
            "5",
            "--orientations",
            "6",
            "--init",
            "0,60,120,180,240",
            "--goal",
            "0,0,0,0,0",
            "--anchored",
            "--upstream",
            "--ignore-collisions",  # the paper's abstract model: anchored objects turn upstream
            "--limits=j3=-60:120",
            "--out",
            str(tmp_path),
            "--json",
        ]
    )
    first = json.loads(capsys.readouterr().out)
    data = _json(
        capsys, ["solve", str(tmp_path / "domain.pddl"), str(tmp_path / "problem.pddl"), "--json"]
    )
    assert data["length"] == first["length"] and data["valid"] is True


def test_unsolvable_exit_code(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(
        [
            "plan",
            "--links",
            "3",
            "--orientations",
            "4",
            "--init",
            "0,0,0",
            "--goal",
            "90,0,0",
            "--json",
        ]
    )
    data = json.loads(capsys.readouterr().out)
    assert code == 1 and data["status"] == "unsolvable" and "upstream" in data["reason"]


BAD = [
    (
        ["plan", "--links", "3", "--orientations", "4", "--init", "0,45,0", "--goal", "0,0,0"],
        "j2: angle 45 is not in the orientation set",
    ),
    (
        ["plan", "--links", "3", "--orientations", "4", "--init", "0,0", "--goal", "0,0,0"],
        "expected 3 angles",
    ),
    (
        [
            "plan",
            "--links",
            "3",
            "--orientations",
            "4",
            "--init",
            "0,0,0",
            "--goal",
            "0,0,0",
            "--planner",
            "nosuch",
        ],
        "unknown planner 'nosuch'",
    ),
    (
        ["plan", "--links", "3", "--orientations", "2", "--init", "0,0,0", "--goal", "0,0,0"],
        "--orientations 2: must be a whole number in 3..360",
    ),
    (
        ["plan", "--links", "3", "--orientations", "4", "--init", "0,x,0", "--goal", "0,0,0"],
        "'x' is not a number",
    ),
    (["plan", "--links", "3", "--init", "0,0,0", "--goal", "0,0,0"], "one of the arguments"),
    (
        ["solve", "/nonexistent/domain.pddl", "/nonexistent/p.pddl"],
        "/nonexistent/domain.pddl: no such domain file",
    ),
]


@pytest.mark.parametrize(("argv", "message"), BAD)
def test_bad_input_one_line_exit_2(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = int(exc.code or 0)
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("(HasAngle ?a2 ?joint)", "(HasAngel ?a2 ?joint)", "predicate 'hasangel' is not declared"),
        ("(HasAngle ?a2 ?joint)", "(HasAngle ?a9 ?joint)", "variable ?a9 is not bound"),
        (":effect", ":efect", "action increase_angle: expected one of :parameters"),
    ],
)
def test_a_malformed_action_is_refused_with_its_line(
    tmp_path: Path, old: str, new: str, message: str
) -> None:
    """solve reads published domains through the front end (not the pddl library): an action
    naming an undeclared predicate, an unbound variable or an unknown keyword is refused."""
    text = (PACO / "domains/relative/domain.pddl").read_text()
    bad = tmp_path / "domain.pddl"
    bad.write_text(text.replace(old, new, 1))
    line = text[: text.index(old)].count("\n") + 1
    prob = PACO / "problems/simple/relative/3_4_d1/problem_relative_3_4_d1_n1.pddl"
    res = subprocess.run(
        [sys.executable, "-m", "planhrc", "solve", str(bad), str(prob), "--no-validate"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr.startswith(f"planhrc solve: error: {bad}:{line}: {message}")
    assert res.stderr.count("\n") == 1


def test_malformed_pddl_subprocess(tmp_path: Path) -> None:
    bad = tmp_path / "domain.pddl"
    bad.write_text("(define (domain x) (:predicates (p ?x)")
    prob = PACO / "problems/simple/relative/3_4_d1/problem_relative_3_4_d1_n1.pddl"
    res = subprocess.run(
        [sys.executable, "-m", "planhrc.cli.main", "solve", str(bad), str(prob)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2
    assert "malformed PDDL domain" in res.stderr and "Traceback" not in res.stderr
    assert res.stderr.count("\n") == 1
