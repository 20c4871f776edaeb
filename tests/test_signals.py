"""Signals with real processes: no planner, no escaped daemon and no temp directory outlive planhrc.

The planner is ``tests/fakes/slow_solver.py``: it daemonises a child with ``setsid`` (leaving the
process group), records both pids and its working directory, and sleeps. planhrc is then sent
SIGTERM, SIGHUP, SIGINT or SIGKILL; every recorded process must be gone and the directory too.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from .processes import alive, wait_for

FAKE = Path(__file__).parent / "fakes" / "slow_solver.py"
PLAN = ["plan", "--links", "3", "--orientations", "4", "--init", "0,270,90", "--goal", "0,0,90"]


def recorded(record: Path, name: str) -> list[str]:
    """The lines the fake planner wrote into ``record/name``."""
    path = record / name
    return path.read_text().split() if path.exists() else []


def slow_planner(record: Path, delay: float) -> str:
    """A ``command:`` planner spec for the fake, recording into ``record``."""
    return f"command:{sys.executable} {FAKE} {{domain}} {{problem}} {{plan}} {record} {delay:g}"


def _default_signals() -> None:
    for s in (signal.SIGINT, signal.SIGHUP, signal.SIGTERM):
        signal.signal(s, signal.SIG_DFL)


def start(argv: list[str], cwd: Path, stdout: int = subprocess.DEVNULL) -> subprocess.Popen[str]:
    """planhrc as a real process."""
    return subprocess.Popen(
        [sys.executable, "-m", "planhrc.cli.main", *argv],
        cwd=cwd,
        preexec_fn=_default_signals,  # as from a terminal, even under nohup or a CI job
        stdout=stdout,
        stderr=subprocess.PIPE,
        text=True,
    )


def assert_nothing_left(record: Path, dirs_too: bool = True) -> None:
    """Every process the planner recorded is dead (and its directory removed)."""
    pids = [int(p) for p in recorded(record, "pids")]
    try:
        assert pids, "the fake planner never started"
        assert wait_for(lambda: not any(alive(p) for p in pids), 15), [p for p in pids if alive(p)]
        if dirs_too:
            dirs = recorded(record, "dirs")
            assert wait_for(lambda: not any(Path(d).exists() for d in dirs), 15), dirs
    finally:
        for p in pids:  # never leave a process behind, even when the test fails
            with contextlib.suppress(ProcessLookupError):
                os.kill(p, signal.SIGKILL)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT, signal.SIGKILL])
def test_a_signal_during_an_external_planner_leaves_nothing(sig: int, tmp_path: Path) -> None:
    record = tmp_path / "record"
    proc = start([*PLAN, "--planner", slow_planner(record, 60), "--no-validate"], tmp_path)
    try:
        assert wait_for(lambda: len(recorded(record, "pids")) == 2, 60), "planner did not start"
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    if sig == signal.SIGKILL:
        assert proc.returncode == -signal.SIGKILL
    else:
        assert proc.returncode == 128 + sig
        name = signal.Signals(sig).name
        assert err.strip().splitlines() == [f"planhrc plan: interrupted by {name}"]
    # SIGKILL too: the supervisor, told by the kernel (PR_SET_PDEATHSIG), kills and cleans up
    assert_nothing_left(record)


def test_the_planner_finishing_normally_takes_its_daemon_with_it(tmp_path: Path) -> None:
    record = tmp_path / "record"
    proc = start([*PLAN, "--planner", slow_planner(record, 0), "--no-validate"], tmp_path)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert_nothing_left(record)


def test_a_timeout_kills_the_daemon_too(tmp_path: Path) -> None:
    record = tmp_path / "record"
    argv = [*PLAN, "--planner", slow_planner(record, 60), "--no-validate", "--timeout", "2"]
    proc = start([*argv, "--json"], tmp_path, stdout=subprocess.PIPE)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 1 and json.loads(out)["status"] == "timeout"
    assert_nothing_left(record)


def _scenario(tmp_path: Path, record: Path, delay: float) -> Path:
    """paper-fig16 with the slow planner: each plan takes ``delay`` seconds of wall time."""
    import importlib.resources

    import yaml

    text = importlib.resources.files("planhrc") / "data" / "scenarios" / "paper-fig16.yaml"
    data = yaml.safe_load(text.read_text())
    data["planner"] = slow_planner(record, delay)
    data["validate"] = False
    path = tmp_path / "slow.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _lines(path: Path) -> list[str]:
    return path.read_text().splitlines() if path.exists() else []


def _events(path: Path) -> list[dict]:  # type: ignore[type-arg]
    return [json.loads(line) for line in _lines(path)]


RUN = ["--quiet", "--perception", "simulated"]


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_a_killed_run_keeps_its_trace_and_resumes_to_the_goal(sig: int, tmp_path: Path) -> None:
    record, out = tmp_path / "record", tmp_path / "out"
    scenario = _scenario(tmp_path, record, 1.0)
    proc = start(["run", str(scenario), "--out", str(out), "--db", str(out / "kb.sqlite3"), *RUN],
                 tmp_path)  # fmt: skip
    trace = out / "trace.jsonl"
    try:
        executed = wait_for(lambda: any('"kind": "execute"' in x for x in _lines(trace)), 120)
        assert executed, _lines(trace)
        assert wait_for(lambda: len(recorded(record, "pids")) >= 4, 60)  # in the second plan
        before = _lines(trace)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    after = _lines(trace)
    assert after[: len(before)] == before and len(after) >= len(before) > 3
    events = [json.loads(line) for line in after]  # every line whole: nothing half-written
    assert_nothing_left(record, dirs_too=sig != signal.SIGKILL)
    if sig == signal.SIGTERM:
        assert proc.returncode == 128 + sig and "interrupted by SIGTERM" in err
        assert events[-1]["event"] == "interrupted" and events[-1]["signal"] == "SIGTERM"
        assert json.loads((out / "summary.json").read_text())["interrupted"] is True
    else:
        assert proc.returncode == -signal.SIGKILL and not (out / "summary.json").exists()
    # a second writer is refused while the first holds the directory; here none does
    resumed = start(["run", "--resume", str(out), "--quiet"], tmp_path, stdout=subprocess.PIPE)
    _, err = resumed.communicate(timeout=180)
    assert resumed.returncode == 0, err
    final = _events(trace)
    assert [json.dumps(e) for e in final[: len(events)]] == [json.dumps(e) for e in events]
    kinds = [e["event"] for e in final[len(events) :]]
    assert kinds[0] == "resume" and kinds[-1] == "summary"
    assert final[-1]["reached"] is True
    summary = json.loads((out / "summary.json").read_text())
    assert summary["reached"] is True and summary["interrupted"] is False
    assert summary["resumed_at_s"] >= events[-1]["t"] - 1e-6
    assert (out / "kb.sqlite3").stat().st_size > 0


def test_a_second_writer_is_refused_with_one_line(tmp_path: Path) -> None:
    record, out = tmp_path / "record", tmp_path / "out"
    scenario = _scenario(tmp_path, record, 30.0)
    first = start(["run", str(scenario), "--out", str(out), *RUN, "--kb", "memory"], tmp_path)
    try:
        assert wait_for(lambda: len(recorded(record, "pids")) == 2, 60)
        second = start(["run", "--resume", str(out)], tmp_path)
        _, err = second.communicate(timeout=60)
        assert second.returncode == 2
        assert len(err.splitlines()) == 1 and "being written by another planhrc process" in err
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=30)
    assert_nothing_left(record)
