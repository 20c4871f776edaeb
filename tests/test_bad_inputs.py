"""Hundreds of bad inputs, each: exit 2, exactly one line on stderr, no traceback, nothing written.

The cases (``tests/badinputs.py``) cover every subcommand's numbers, angles, limits, output paths,
input files (missing, directories, FIFOs, devices, huge, not UTF-8, foreign SQLite, image bombs),
scenario files (alias bombs, NaN, huge numbers, wrong keys) and usage. They run in-process through
``planhrc.cli.main.main`` — the same code path as the console script — with an alarm so that a
hang fails the case instead of the suite; a sample runs as real processes too.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from types import FrameType

import pytest

from planhrc.cli.guard import run_guarded
from planhrc.cli.main import main
from tests.badfiles import make_inputs, snapshot
from tests.badinputs import cases

CASES = cases()
HANG_S = 60


@pytest.fixture(scope="module")
def inputs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The shared directory of prepared bad (and a few good) input files."""
    d = tmp_path_factory.mktemp("inputs")
    make_inputs(d)
    return d


class Hang(Exception):
    """A case ran past its alarm."""


@pytest.fixture
def alarm() -> Iterator[None]:
    """A case that hangs fails after HANG_S seconds instead of blocking the suite."""

    def ring(signum: int, frame: FrameType | None) -> None:
        raise Hang(f"still running after {HANG_S} s")

    previous = signal.signal(signal.SIGALRM, ring)
    signal.alarm(HANG_S)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def _argv(argv: list[str], out: Path, inputs: Path) -> list[str]:
    return [a.replace("{out}", str(out)).replace("{in}", str(inputs)) for a in argv]


@pytest.mark.parametrize(("name", "argv"), CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(
    name: str,
    argv: list[str],
    inputs: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    alarm: None,
) -> None:
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    before = snapshot(inputs)
    try:
        code = main(_argv(argv, work / "out", inputs))
    except SystemExit as exc:  # argparse's own errors
        code = exc.code if isinstance(exc.code, int) else 2
    err = capsys.readouterr().err
    lines = err.splitlines()
    log = os.environ.get("PLANHRC_BAD_INPUT_LOG")  # a reviewer's listing of every message
    if log:
        with open(log, "a") as fh:
            fh.write(f"{name}\t{code}\t{len(lines)}\t{lines[0][:300] if lines else ''}\n")
    assert "Traceback" not in err and len(lines) == 1, err[:2000]
    assert code == 2, lines
    assert lines[0].startswith("planhrc") and len(lines[0]) <= 420, lines[0][:500]
    assert "internal error" not in lines[0]
    assert sorted(p.name for p in work.iterdir()) == [], "the command wrote into the directory"
    assert snapshot(inputs) == before, "the command changed an input"


def test_the_corpus_is_large() -> None:
    assert len(CASES) >= 500, len(CASES)


SAMPLE = [
    "plan--init=nan,0,0",
    "plan--timeout=nan",
    "scenario:alias-bomb",
    "solve-domain:fifo",
    "solve-problem:latin1",
    "perceive--camera=-1",
    "perceive-bigpng",
    "oshow:garbage",
    "ontology-show:foreign.sqlite3",
    "run--out#2:{in}/a-file",
    "render--angles=nan,90,90",
    "perceive-truncatedpng",  # OpenCV's own warning would be a second line (on fd 2)
    "scenario:old-form-and-wrong",  # the deprecation warning would be a second line
    "scenario:tolerance-tiny",
    "solve-problem:two-orientations",
    "solve-problem:no-orientation",
    "solve-problem:undeclared-object",
    "solve-problem:wrong-type",
    "plan-planner-cmd-missing",
    "plan-planner-cmd-brace",
]


@pytest.mark.parametrize("name", SAMPLE)
def test_bad_input_in_a_real_process(name: str, inputs: Path, tmp_path: Path) -> None:
    """The same as the console script sees it: no traceback at exit either, nothing written."""
    argv = dict(CASES)[name]
    before = snapshot(inputs)
    res = subprocess.run(
        [sys.executable, "-m", "planhrc.cli.main", *_argv(argv, tmp_path / "out", inputs)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=HANG_S,
    )
    assert res.returncode == 2 and len(res.stderr.splitlines()) == 1, res.stderr[:2000]
    assert "Traceback" not in res.stderr
    assert list(tmp_path.iterdir()) == [] and snapshot(inputs) == before


def test_an_unexpected_error_is_one_line_with_the_debug_hint(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """A bug in a command (here a handler that divides by zero) is one line and exit 70."""
    args = argparse.Namespace(command="plan")

    def broken() -> int:
        return 1 // 0

    assert run_guarded(args, broken) == 70
    lines = capsys.readouterr().err.splitlines()
    assert lines == [
        "planhrc plan: internal error: ZeroDivisionError: integer division or modulo by zero "
        "(run with --debug for the traceback)"
    ]
    with pytest.raises(ZeroDivisionError):
        run_guarded(args, broken, debug=True)
