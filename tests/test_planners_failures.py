"""Misbehaving planners (real processes, tests/fakes) end in a status with a log: no hang, no orphan."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import pytest

from planhrc.errors import PlannerError
from planhrc.model.rotation import Direction, MovingSide, Rotation
from planhrc.pddl.actions import render_plan
from planhrc.pddl.encoding import Encoding
from planhrc.pddl.plans import format_plan
from planhrc.planners.command import CommandPlanner, PlanRule
from planhrc.planners.portfolio import Mode, Portfolio
from planhrc.planners.registry import get_planner
from planhrc.planning.backend import BuiltinPlanner
from planhrc.planning.exact import plan_exact
from planhrc.planning.result import Status
from planhrc.planning.service import plan_and_validate

from .corpus import EXAMPLES

FAKES = Path(__file__).parent / "fakes"
ENC = Encoding.native(next(e for e in EXAMPLES if e.name == "wooden-5-8").task)


def fake(
    script: str, *extra: str, rule: PlanRule = PlanRule.FILE, memory_mb: int | None = None
) -> CommandPlanner:
    """A command backend running one of the fake planners with this interpreter."""
    argv = (sys.executable, str(FAKES / script), "{domain}", "{problem}", "{plan}", *extra)
    return CommandPlanner(f"fake-{script}", argv, plan_rule=rule, memory_mb=memory_mb)


def alive(pid: int) -> bool:
    """True while a process exists and is not a zombie."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, IndexError):
        return False
    return state != "Z"


def test_crash_is_an_error_with_the_log() -> None:
    res = fake("crash.py").solve(ENC, 20)
    assert res.status is Status.ERROR
    assert "signal" in res.reason
    assert "fatal: something broke" in res.log


def test_nonzero_exit_without_plan_is_an_error() -> None:
    res = fake("exit_code.py").solve(ENC, 20)
    assert res.status is Status.ERROR
    assert "code 3" in res.reason
    assert "cannot parse" in res.log


def test_hang_times_out_quickly() -> None:
    t0 = time.perf_counter()
    res = fake("hang.py").solve(ENC, 1.0)
    assert res.status is Status.TIMEOUT
    assert time.perf_counter() - t0 < 10
    assert "searching" in res.log


def test_garbage_plan_is_an_error_not_a_traceback() -> None:
    res = plan_and_validate(ENC, fake("garbage.py"), 20)
    assert res.status is Status.ERROR
    assert res.reason.startswith("unreadable plan")


def test_claimed_success_without_plan_is_an_error() -> None:
    res = fake("no_plan.py").solve(ENC, 20)
    assert res.status is Status.ERROR
    assert "without writing a plan" in res.reason
    assert "Solution found!" in res.log


def test_stubborn_planner_and_its_child_are_killed(tmp_path: Path) -> None:
    pid_file = tmp_path / "child.pid"
    res = fake("stubborn.py", str(pid_file)).solve(ENC, 1.5)
    assert res.status is Status.TIMEOUT
    child = int(pid_file.read_text())
    deadline = time.monotonic() + 5
    while alive(child) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not alive(child), "the forked child survived the timeout"


def test_memory_hog_is_a_memout() -> None:
    res = fake("memory_hog.py", memory_mb=300).solve(ENC, 30)
    assert res.status is Status.MEMOUT


def _plan_files(tmp_path: Path) -> tuple[list[str], int]:
    optimal = plan_exact(ENC.task).plan
    assert optimal is not None
    j = optimal[0].joint
    detour = (
        Rotation(j, Direction.CLOCKWISE, MovingSide.DOWNSTREAM),
        Rotation(j, Direction.ANTICLOCKWISE, MovingSide.DOWNSTREAM),
        *optimal,
    )
    files = []
    for name, plan in (("long", detour), ("short", optimal)):
        path = tmp_path / name
        path.write_text(format_plan(render_plan(ENC.vocabulary, ENC.task.initial, plan)))
        files.append(str(path))
    return files, len(optimal)


def test_numbered_plans_take_the_last(tmp_path: Path) -> None:
    (long, short), n = _plan_files(tmp_path)
    res = plan_and_validate(ENC, fake("copy_plans.py", long, short, rule=PlanRule.NUMBERED), 20)
    assert res.status is Status.SOLVED
    assert res.length == n
    assert res.valid is True


def test_portfolio_first_skips_failing_members() -> None:
    p = Portfolio("p", (fake("crash.py"), fake("garbage.py"), BuiltinPlanner()), Mode.FIRST)
    res = plan_and_validate(ENC, p, 30)
    assert res.status.solved and res.valid is True
    assert res.planner == "p[builtin]"
    assert "fake-crash.py" in res.log


def test_portfolio_shortest_keeps_the_shortest(tmp_path: Path) -> None:
    (long, _), n = _plan_files(tmp_path)
    anytime = fake("copy_plans.py", long, rule=PlanRule.NUMBERED)
    res = Portfolio("p", (anytime, BuiltinPlanner()), Mode.SHORTEST).solve(ENC, 30)
    assert res.length == n and res.planner == "p[builtin]"


def test_portfolio_with_no_valid_plan_reports_every_member() -> None:
    res = Portfolio("p", (fake("no_plan.py"), fake("exit_code.py")), Mode.FIRST).solve(ENC, 30)
    assert res.status is Status.ERROR
    assert "fake-no_plan.py" in res.reason and "fake-exit_code.py" in res.reason


def test_command_template_must_name_the_files() -> None:
    with pytest.raises(PlannerError, match=r"lacks \{plan\}"):
        get_planner("command:probe -d {domain} -i {problem}")


@pytest.mark.parametrize(
    ("extra", "why"),
    [
        ("{bogus}", r"unknown placeholder \{bogus\}"),
        ("{}", r"unknown placeholder \{\}"),
        ("{plan[0]}", r"unknown placeholder \{plan\[0\]\}"),
        ("x}", r"a stray '\}' in 'x\}'"),
        ("{plan", r"a stray '\{' in '\{plan'"),
    ],
)
def test_command_template_that_cannot_be_filled_is_refused(extra: str, why: str) -> None:
    """A template str.format cannot fill is bad input, named when the planner is made."""
    with pytest.raises(PlannerError, match=why):
        get_planner(f"command:{sys.executable} {{domain}} {{problem}} {{plan}} {extra}")


def test_command_template_may_double_a_brace() -> None:
    planner = get_planner(f"command:{sys.executable} {{domain}} {{problem}} {{plan}} {{{{x}}}}")
    assert isinstance(planner, CommandPlanner) and planner.template[-1] == "{{x}}"


def test_command_given_by_path_that_does_not_exist() -> None:
    with pytest.raises(PlannerError, match=r"the program '/nonexistent/probe' is not installed"):
        get_planner("command:/nonexistent/probe -d {domain} -i {problem} -o {plan}")
    missing = CommandPlanner.from_template("/nonexistent/probe -d {domain} -i {problem} -o {plan}")
    res = missing.solve(ENC, 5)  # built directly: an outcome, as for a preset not installed
    assert res.status is Status.ERROR
    assert res.reason == "not installed (binary not found at the given path: /nonexistent/probe)"


def test_plan_of_another_domain_is_an_error(tmp_path: Path) -> None:
    alien = tmp_path / "alien"
    alien.write_text("(fly l1 l2 j9)\n")
    res = fake("copy_plans.py", str(alien), rule=PlanRule.NUMBERED).solve(ENC, 20)
    assert res.status is Status.ERROR and res.reason.startswith("unreadable plan")


def test_executable_the_kernel_cannot_run_is_an_error(tmp_path: Path) -> None:
    binary = tmp_path / "not-a-program"
    binary.write_bytes(b"\x00\x01garbage, no shebang, no ELF header\n")
    binary.chmod(0o755)
    res = get_planner(f"command:{binary} {{domain}} {{problem}} {{plan}}").solve(ENC, 5)
    assert res.status is Status.ERROR
    assert res.reason.startswith("could not start:")


def test_an_abort_at_the_memory_limit_is_a_memout() -> None:
    """SIGABRT with nearly all the address space taken is a failed allocation (MpC at planhrc's
    limit): memout, with the signal and the peak in the reason."""
    res = fake("abort_at_limit.py", memory_mb=400).solve(ENC, 30)
    assert res.status is Status.MEMOUT, res.reason
    assert "SIGABRT" in res.reason and "of the 400 MB limit" in res.reason


def test_an_abort_far_below_the_limit_is_an_error_naming_the_signal() -> None:
    res = fake("crash.py", memory_mb=4096).solve(ENC, 20)
    assert res.status is Status.ERROR
    assert res.reason.startswith("killed by signal 6 (SIGABRT) at "), res.reason
    assert res.reason.endswith("of the 4096 MB limit")
