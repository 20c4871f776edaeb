"""The command line as a process: only the chosen subcommand loaded, closed pipes, typed angles."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from planhrc.cli import main as cli
from planhrc.cli.parsing import ArgumentParser
from planhrc.errors import OrientationError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.orientations import OrientationSet
from planhrc.model.rotation import Direction, MovingSide, Rotation
from planhrc.model.task import PlanningTask
from planhrc.planning.exact import plan_exact

from . import physics

ZEROS_300 = ",".join(["0"] * 300)
HALF_300 = ",".join(["0"] + ["180"] * 299)


def _run(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "planhrc.cli.main", *argv],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def test_the_subcommand_table_matches_what_the_modules_register() -> None:
    registered: dict[str, str] = {}
    for module in cli._command_modules():
        parser = ArgumentParser(prog="t")
        sub = parser.add_subparsers(dest="command")
        module.register(sub)
        for name in sub.choices:
            registered[name] = module.__name__.rsplit(".", 1)[1]
    assert registered == cli.COMMAND_MODULES


ZIGZAG_20 = ",".join(["0"] + ["30", "330"] * 9 + ["30"])  # benchmarks/cli_process.py's goal
SPIRAL_20 = ",".join(["0"] + ["30"] * 19)  # curls into itself: infeasible as a state


def _plan_modules(*argv: str) -> tuple[dict, list[str]]:  # type: ignore[type-arg]
    """``plan --json`` run in a fresh interpreter: its JSON, and the heavy modules it loaded."""
    code = (
        "import sys, io, json, contextlib\n"
        "from planhrc.cli.main import main\n"
        "out = io.StringIO()\n"
        "with contextlib.redirect_stdout(out):\n"
        f"    main({list(argv)!r})\n"
        "print(out.getvalue().strip())\n"
        "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in ('rich', 'numpy',"
        " 'cv2', 'owlready2', 'rclpy', 'jsonschema', 'matplotlib', 'sqlite3', 'pkgutil',"
        " 'subprocess', 'tempfile') or m in ('planhrc.planning.val', 'planhrc.planning.process', 'planhrc.pddl.native',"
        " 'planhrc.pddl.formulations', 'planhrc.pddl.schema')"
        " or m.startswith('planhrc.cli.cmd_')"
        " or m.startswith(('planhrc.execution', 'planhrc.sim', 'planhrc.app'))"
        " or (m.startswith('planhrc.planners.') and m != 'planhrc.planners.registry'))))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    result, modules = out.stdout.strip().splitlines()
    return json.loads(result), json.loads(modules)


@pytest.mark.parametrize(
    ("physical", "upstream", "goal"),
    [(False, False, SPIRAL_20), (False, True, SPIRAL_20), (True, False, ZIGZAG_20),
     (True, True, ZIGZAG_20), (True, False, SPIRAL_20)],
)  # fmt: skip
def test_plan_json_loads_neither_rich_nor_numpy_nor_the_other_subcommands(
    physical: bool, upstream: bool, goal: str
) -> None:
    """The abstract model needs no numpy; nor does the physical one (the default) on a small
    object, while the collision-ignoring optimum is free of contacts (or the goal itself is not):
    pure-Python contact tests check it (model/scalar.py). Upstream steps need numpy only when their
    free steps cannot reach every Σu (here they can). Without VAL nothing of the process machinery
    (subprocess, tempfile, val) is loaded, nor the domain description (no PDDL text is rendered)."""
    argv = ["plan", "--links", "20", "--orientations", "12", "--init", ",".join(["0"] * 20)]
    argv += ["--goal", goal, "--no-validate", "--json"]
    argv += [] if physical else ["--ignore-collisions"]
    argv += ["--upstream"] if upstream else []
    result, modules = _plan_modules(*argv)
    assert modules == []
    if not physical:
        assert result["status"] == "solved_optimally" and result["feasible"] is None
    elif goal == ZIGZAG_20:  # the plan was checked: every state and motion is clear
        assert result["status"] == "solved_optimally" and result["optimal"] is True
        assert result["feasible"] is True and result["length"] == 19
        assert result["collision_ignoring_length"] == 19
    else:
        assert result["status"] == "unsolvable" and result["feasible"] is False
        assert "goal configuration is infeasible" in result["reason"]
        assert result["infeasible"]["contact"]["kind"] == "links"


def test_plan_loads_numpy_when_the_optimum_meets_a_contact_and_the_search_runs() -> None:
    """The paper's demo on five links: the collision-ignoring optimum passes through a contact,
    so the feasible A* search (numpy) runs and finds a feasible plan of the same length."""
    argv = ["plan", "--links", "5", "--orientations", "8", "--init", "0,45,315,90,0"]
    argv += ["--goal", "0,0,90,270,45", "--no-validate", "--json"]
    result, modules = _plan_modules(*argv)
    assert "numpy" in modules and not [m for m in modules if m.split(".")[0] != "numpy"]
    assert result["status"] == "solved_optimally" and result["optimal"] is True
    assert result["feasible"] is True and result["length"] == 9
    assert result["collision_ignoring_length"] == 9
    obj = ArticulatedObject.chain(5, OrientationSet.uniform(8))
    init = Configuration.from_angles(obj, Frame.RELATIVE, ["0", "45", "315", "90", "0"])
    plan = tuple(
        Rotation(s["joint"], Direction(s["direction"]), MovingSide(s["moving"]))
        for s in result["plan"]
    )
    ok, why = physics.plan_ok(init, plan)
    assert ok, why
    relaxed = plan_exact(
        PlanningTask(
            obj, init, Goal.from_angles(obj, Frame.RELATIVE, ["0", "0", "90", "270", "45"])
        )
    )
    assert relaxed.plan is not None and relaxed.plan != plan  # the relaxed one meets a contact
    assert not physics.plan_ok(init, relaxed.plan)[0]


def test_help_still_lists_every_subcommand(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    text = capsys.readouterr().out
    assert all(name in text for name in cli.COMMAND_MODULES)


def test_a_closed_pipe_ends_quietly() -> None:
    argv = ["plan", "--links", "300", "--orientations", "72", "--no-validate", "--json"]
    argv.append("--ignore-collisions")  # a half-turn of every joint folds flat back
    cmd = [sys.executable, "-m", "planhrc.cli.main", *argv, "--init", ZEROS_300]
    cmd += ["--goal", HALF_300]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    head = proc.stdout.read(100)
    proc.stdout.close()  # what `| head -c 100` does
    err = proc.stderr.read().decode()
    proc.wait(timeout=60)
    assert head.startswith(b'{"schema_version": 1, "status": "solved_optimally"')
    assert "Traceback" not in err and err == ""
    assert proc.returncode == 141


def test_an_angle_typed_as_printed_is_the_orientation_it_was_printed_from() -> None:
    o = OrientationSet.uniform(7)
    assert o.index("51.43") == 1 and o.index("102.857") == 2 and o.index("-51.43") == 6
    with pytest.raises(OrientationError, match=r"nor within 0\.01°"):
        o.index("51.4")
    fine = OrientationSet.uniform(72000)  # 0.005° apart: a quarter gap is the bound
    assert fine.tolerance == pytest.approx(0.00125)
    with pytest.raises(OrientationError):
        fine.index("0.003")


def test_plan_shows_the_exact_orientation_of_a_rounded_angle() -> None:
    res = _run(
        "plan", "--links", "3", "--orientations", "7", "--init", "0,0,0", "--goal",
        "0,51.43,0", "--json",
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    assert data["valid"] is True and data["length"] == 1
    assert data["plan"][0]["pddl"] == "(rotateclockwise l2 l1 j2 angle0 angle51_43)"
