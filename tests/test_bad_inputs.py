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
import random
import signal
import sqlite3
import struct
import subprocess
import sys
import zlib
from collections.abc import Iterator
from pathlib import Path
from types import FrameType

import pytest

from planhrc.cli.guard import run_guarded
from planhrc.cli.main import main
from tests.badinputs import RUN_DIRS, SCENARIOS, cases, scenario_text

CASES = cases()
HANG_S = 60


def _png_claiming(width: int, height: int) -> bytes:
    """A PNG whose header claims ``width`` × ``height`` pixels (a decompression bomb's header)."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    idat = zlib.compress(b"\0" * 64)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat) + chunk(b"IEND", b"")


@pytest.fixture(scope="module")
def inputs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The shared directory of prepared bad (and a few good) input files."""
    d = tmp_path_factory.mktemp("inputs")
    (d / "a-file").write_text("just text\n")
    (d / "a-dir").mkdir()
    os.mkfifo(d / "fifo")
    (d / "zero-link").symlink_to("/dev/zero")
    with (d / "huge").open("wb") as fh:  # sparse: larger than every cap, costs no disk
        fh.truncate(80 * 1024 * 1024)
    (d / "latin1").write_bytes("(define (domain caf\xe9)) name: caf\xe9\n".encode("latin-1"))
    (d / "empty").write_bytes(b"")
    (d / "empty-db").write_bytes(b"")
    (d / "garbage").write_bytes(random.Random(14).randbytes(4096))
    names = ("a-dir", "fifo", "zero-link", "huge", "latin1", "empty", "garbage")
    for name, suffix in [(n, s) for n in names for s in (".yaml", ".csv")]:
        twin, src = d / f"{name}{suffix}", d / name  # the same files, named as inputs of a kind
        if src.is_symlink():
            twin.symlink_to(os.readlink(src))
        elif src.is_dir():
            twin.mkdir()
        elif name == "fifo":
            os.mkfifo(twin)
        elif name == "huge":
            with twin.open("wb") as fh:
                fh.truncate(80 * 1024 * 1024)
        else:
            twin.write_bytes(src.read_bytes())
    (d / "plain.png").write_text("not an image\n")
    (d / "nan.json").write_text('{"links": 3, "orientations": 4, "length": NaN}')
    (d / "bad.json").write_text('{"links": 3,')
    (d / "bomb.png").write_bytes(_png_claiming(65535, 65535))
    (d / "object.yaml").write_text("links: 3\norientations: 4\n")
    (d / "other.csv").write_text("a,b,c\n1,2,3\n")
    with sqlite3.connect(d / "foreign.sqlite3") as db:
        db.execute("CREATE TABLE t (x)")
    assert main(["perceive-render", "--links", "3", "--orientations", "4", "--angles",
                 "0,90,90", "--out", str(d / "good.png")]) == 0  # fmt: skip
    for name, files in RUN_DIRS.items():
        (d / "runs" / name).mkdir(parents=True)
        for filename, text in files.items():
            (d / "runs" / name / filename).write_text(text)
    scen = d / "scenarios"
    scen.mkdir()
    for name in SCENARIOS:
        (scen / f"{name}.yaml").write_text(scenario_text(name))
    return d


def snapshot(root: Path) -> dict[str, tuple[int, int, int]]:
    """Every entry under ``root`` with its mode, size and modification time (lstat: no reads)."""
    out = {}
    for base, dirs, files in os.walk(root):
        for name in dirs + files:
            st = os.lstat(Path(base) / name)
            out[str(Path(base, name).relative_to(root))] = (st.st_mode, st.st_size, st.st_mtime_ns)
    return out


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
