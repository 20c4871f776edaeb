"""The command line as a process: only the chosen subcommand loaded, closed pipes, typed angles."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from planhrc.cli import main as cli
from planhrc.cli.parsing import ArgumentParser
from planhrc.errors import OrientationError
from planhrc.model.orientations import OrientationSet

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


@pytest.mark.parametrize(("physical", "upstream"), [(False, False), (False, True), (True, False)])
def test_plan_json_loads_neither_rich_nor_numpy_nor_the_other_subcommands(
    physical: bool, upstream: bool
) -> None:
    """The abstract model needs no numpy; the physical one (the default) needs it for geometry.
    Upstream steps need it only when their free steps cannot reach every Σu (here they can).
    Without VAL nothing of the process machinery (subprocess, tempfile, val) is loaded."""
    extra = "" if physical else ", '--ignore-collisions'"
    extra += ", '--upstream'" if upstream else ""
    heavy = "'rich', 'cv2'" if physical else "'rich', 'numpy', 'cv2'"
    code = (
        "import sys, io, contextlib\n"
        "from planhrc.cli.main import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    main(['plan', '--links', '20', '--orientations', '12', '--init', ','.join(['0'] * 20),"
        f" '--goal', ','.join(['0'] + ['30'] * 19), '--no-validate', '--json'{extra}])\n"
        f"print(sorted(m for m in sys.modules if m.split('.')[0] in ({heavy},"
        " 'owlready2', 'rclpy', 'jsonschema', 'matplotlib', 'sqlite3', 'pkgutil', 'subprocess',"
        " 'tempfile') or m in ('planhrc.planning.val', 'planhrc.planning.process')"
        " or m.startswith('planhrc.cli.cmd_')"
        " or m.startswith(('planhrc.execution', 'planhrc.sim', 'planhrc.app'))"
        " or (m.startswith('planhrc.planners.') and m != 'planhrc.planners.registry')))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert out.stdout.strip() == "[]", out.stdout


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
    assert head.startswith(b'{"status": "solved_optimally"')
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
