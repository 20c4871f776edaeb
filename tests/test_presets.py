"""The Probe and Madagascar presets against the real binaries' command lines and plan formats."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import pytest

from planhrc.model.configuration import Goal
from planhrc.pddl.encoding import Encoding
from planhrc.pddl.plans import format_plan, parse_plan
from planhrc.planners.command import CommandPlanner, madagascar, madagascar_plan, probe
from planhrc.planners.external import DEFAULT_MEMORY_MB
from planhrc.planning.backend import BuiltinPlanner
from planhrc.planning.result import Status
from planhrc.planning.service import plan_and_validate

from .conftest import anchor
from .corpus import EXAMPLES

FAKES = Path(__file__).parent / "fakes"
ENC = Encoding.native(next(e for e in EXAMPLES if e.name == "wooden-5-8").task)


def test_madagascar_step_format_is_read() -> None:
    text = "STEP 0: rotateclockwise(l2,l1,j2,angle0,angle45) rotateclockwise(l3,l2,j3,a,b)\n"
    text += "STEP 1: noargs()\n"
    steps = parse_plan(madagascar_plan(text))
    assert [str(a) for a in steps] == [
        "(rotateclockwise l2 l1 j2 angle0 angle45)",
        "(rotateclockwise l3 l2 j3 a b)",
        "(noargs)",
    ]


def test_madagascar_quiet_format_is_read() -> None:
    text = "0 : (rotateclockwise l2 l1 j2 angle0 angle45)\n0 : (rotateclockwise l3 l2 j3 a b)\n"
    assert madagascar_plan(text) == text
    assert [a.name for a in parse_plan(madagascar_plan(text))] == ["rotateclockwise"] * 2


def test_madagascar_garbage_is_left_for_the_reader_to_name() -> None:
    assert madagascar_plan("STEP 0: what is this\n") == "STEP 0: what is this\n"


def _wrapper(tmp_path: Path, script: str) -> Path:
    exe = tmp_path / script.removesuffix(".py")
    exe.write_text(f'#!/bin/sh\nexec "{sys.executable}" "{FAKES / script}" "$@"\n')
    exe.chmod(0o755)
    return exe


@pytest.fixture
def optimal_plan(tmp_path: Path) -> Path:
    result = BuiltinPlanner().solve(ENC, 10)
    path = tmp_path / "solution.plan"
    path.write_text(format_plan(result.actions))
    return path


@pytest.mark.parametrize("quiet", [True, False])
def test_madagascar_preset_calls_and_reads_the_binary(
    quiet: bool, tmp_path: Path, optimal_plan: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PLANHRC_MADAGASCAR", str(_wrapper(tmp_path, "madagascar.py")))
    monkeypatch.setenv("PLANHRC_FAKE_PLAN", str(optimal_plan))
    monkeypatch.setenv("PLANHRC_FAKE_ARGV", str(tmp_path / "argv"))
    monkeypatch.chdir(tmp_path)
    backend = madagascar()
    if not quiet:  # what the preset used to do: M DOMAIN PROBLEM -o PLAN
        backend = dataclasses.replace(backend, template=("M", *backend.template[4:]))
    res = plan_and_validate(ENC, backend, 20)
    assert res.status is Status.SOLVED and res.valid is True, res.reason
    assert res.length == 9
    argv = (tmp_path / "argv").read_text().split("\n")
    if quiet:
        assert argv[:3] == ["-Q", "-m", str(DEFAULT_MEMORY_MB - 512)]
    assert not list(tmp_path.glob("*.stats"))  # dropped in the run's own directory


@pytest.mark.parametrize("build", ["paper", "ipc2014"])
def test_probe_preset_reads_plan_1_and_plan(
    build: str, tmp_path: Path, optimal_plan: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PLANHRC_PROBE", str(_wrapper(tmp_path, "probe.py")))
    monkeypatch.setenv("PLANHRC_FAKE_PLAN", str(optimal_plan))
    monkeypatch.setenv("PLANHRC_FAKE_BUILD", build)
    monkeypatch.chdir(tmp_path)
    res = plan_and_validate(ENC, probe(), 20)
    assert res.status is Status.SOLVED and res.valid is True and res.length == 9, res.reason
    assert not list(tmp_path.glob("*.stats"))


def test_an_empty_plan_for_a_goal_that_needs_steps_is_an_error(tmp_path: Path) -> None:
    argv = (sys.executable, str(FAKES / "empty_plan.py"), "{domain}", "{problem}", "{plan}")
    res = plan_and_validate(ENC, CommandPlanner("empty", argv), 20)
    assert res.status is Status.ERROR
    assert res.reason == "the planner returned an empty plan, but the goal does not hold initially"


def test_an_empty_plan_for_a_goal_already_met_is_a_plan(tmp_path: Path) -> None:
    task = ENC.task
    same = Encoding.native(type(task)(task.object, task.initial, Goal.of(task.initial)))
    argv = (sys.executable, str(FAKES / "empty_plan.py"), "{domain}", "{problem}", "{plan}")
    res = plan_and_validate(same, CommandPlanner("empty", argv), 20)
    assert res.status is Status.SOLVED and res.length == 0 and res.valid is True


MPC = anchor("MpC")


@pytest.mark.integration
@pytest.mark.skipif(MPC is None, reason="MpC is not in ../shared/anchors/bin (or PLANHRC_ANCHORS)")
def test_the_real_mpc_aborting_at_the_memory_limit_is_a_memout() -> None:
    """MpC told it may use 3,000 MB under a 600 MB address-space limit fails an allocation and
    aborts (``ownalloc: Assertion `ptr' failed``, SIGABRT): a memout, not an error."""
    from planhrc.bench.grid import make_instance
    from planhrc.model.task import Formulation

    enc = Encoding.native(make_instance(12, 6, 0).task(Formulation.ABSOLUTE))
    template = (str(MPC), "-Q", "-m", "3000", "{domain}", "{problem}", "-o", "{plan}")
    res = CommandPlanner("mpc", template, memory_mb=600).solve(enc, 60)
    assert res.status is Status.MEMOUT, res.reason
    assert "SIGABRT" in res.reason and "of the 600 MB limit" in res.reason
