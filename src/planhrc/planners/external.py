"""One run of an external PDDL planner: a temp directory, the files, the process, the plan back.

Every backend that calls a binary goes through :func:`run_external`, so each run gets its own
directory, a wall-clock timeout, a memory limit and its process group killed; the plan it wrote is
parsed, mapped back to rotations, and the outcome is a :class:`PlanResult` value, never a raise.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from planhrc.errors import ExternalToolError, PlanhrcError
from planhrc.files import read_input_bytes
from planhrc.pddl.actions import GroundAction
from planhrc.pddl.encoding import Encoding
from planhrc.pddl.plans import parse_plan
from planhrc.planning.backend import Capabilities
from planhrc.planning.process import Exit, ProcessResult, run_process
from planhrc.planning.result import PlanResult, Status

DEFAULT_MEMORY_MB = 4096
PLAN_LIMIT = 16 * 1024 * 1024  # bytes of one plan file


@dataclass(frozen=True)
class RunFiles:
    """Where one run's inputs and output live (all inside its own temporary directory)."""

    workdir: Path
    domain: Path
    problem: Path
    plan: Path

    def fill(self, template: Sequence[str]) -> list[str]:
        """An argv template with {domain} {problem} {plan} {workdir} filled in."""
        values = {
            "domain": str(self.domain),
            "problem": str(self.problem),
            "plan": str(self.plan),
            "workdir": str(self.workdir),
        }
        try:
            return [part.format(**values) for part in template]
        except (KeyError, IndexError, ValueError) as exc:
            raise ExternalToolError(
                f"bad argv template {' '.join(template)!r}: {exc}; "
                "use only {domain}, {problem}, {plan} and {workdir}"
            ) from None


@dataclass(frozen=True)
class Verdict:
    """What a backend concludes from a finished process: a status and why."""

    status: Status
    reason: str


def default_verdict(proc: ProcessResult) -> Verdict:
    """The verdict for a run that left no plan, from how the process ended."""
    if proc.exit is Exit.TIMEOUT:
        return Verdict(Status.TIMEOUT, f"no plan within {proc.wall_s:.1f} s; process group killed")
    if proc.exit is Exit.MEMOUT:
        if proc.signal is not None:
            return Verdict(Status.MEMOUT, f"ran out of memory: {proc.describe_signal()}")
        return Verdict(Status.MEMOUT, "ran out of memory")
    if proc.exit is Exit.SIGNALLED:
        return Verdict(Status.ERROR, f"killed by {proc.describe_signal()}")
    if proc.returncode:
        return Verdict(Status.ERROR, f"exited with code {proc.returncode} and no plan")
    return Verdict(Status.ERROR, "exited normally without writing a plan")


def read_plan_text(path: Path) -> str:
    """A plan file's text: a regular file of at most 16 MiB (a planner may write anything)."""
    return read_input_bytes(path, "plan", limit=PLAN_LIMIT).decode("utf-8", errors="replace")


PlanReader = Callable[[RunFiles, ProcessResult], str | None]
VerdictRule = Callable[[ProcessResult], Verdict]


def read_plan_file(files: RunFiles, proc: ProcessResult) -> str | None:
    """The text of the plan file, or None when the planner did not write one."""
    if not os.path.lexists(files.plan):
        return None
    return read_plan_text(files.plan)


def read_numbered_plans(files: RunFiles, proc: ProcessResult) -> str | None:
    """The last of plan.1, plan.2, … (anytime planners such as Probe: the last is the best)."""
    numbered = []
    for p in files.workdir.glob(files.plan.name + ".*"):
        suffix = p.name[len(files.plan.name) + 1 :]
        if suffix.isdigit():
            numbered.append((int(suffix), p))
    if not numbered:
        return read_plan_file(files, proc)
    return read_plan_text(max(numbered)[1])


def refuse(
    name: str, missing: str | None, capabilities: Capabilities, encoding: Encoding
) -> PlanResult | None:
    """The result for a backend that cannot run (not installed, or the encoding unsupported)."""
    if missing is not None:
        return PlanResult(Status.ERROR, name, reason=missing)
    why = capabilities.unsupported(encoding)
    if why is not None:
        return PlanResult(Status.UNSUPPORTED, name, reason=why)
    return None


def run_external(
    name: str,
    encoding: Encoding,
    argv: Callable[[RunFiles], Sequence[str]],
    *,
    timeout_s: float,
    memory_mb: int | None = DEFAULT_MEMORY_MB,
    read_plan: PlanReader = read_plan_file,
    no_plan: VerdictRule = default_verdict,
    solved_status: Status = Status.SOLVED,
    domain_text: str | None = None,
    rename: Mapping[str, str] | None = None,
    env: Mapping[str, str] | None = None,
) -> PlanResult:
    """Run a planner on the encoding's PDDL and turn whatever happened into a PlanResult."""
    with tempfile.TemporaryDirectory(prefix=f"planhrc-{name}-") as tmp:
        files = RunFiles(
            Path(tmp), Path(tmp) / "domain.pddl", Path(tmp) / "problem.pddl", Path(tmp) / "plan"
        )
        files.domain.write_text(domain_text if domain_text is not None else encoding.domain)
        files.problem.write_text(encoding.problem)
        try:
            cmd = list(argv(files))
            proc = run_process(
                cmd,
                cwd=files.workdir,
                timeout_s=timeout_s,
                memory_mb=memory_mb,
                env=env,
                cleanup=files.workdir,
            )
        except (PlanhrcError, OSError, subprocess.SubprocessError) as exc:
            # not installed (any more), a bad template, or exec refused (e.g. no shebang: ENOEXEC)
            return PlanResult(Status.ERROR, name, reason=f"could not start: {exc}")
        try:
            text = read_plan(files, proc)
        except (OSError, PlanhrcError) as exc:  # a directory, a FIFO, /dev/zero, too large, …
            verdict = f"plan file unreadable: {exc}"
            return PlanResult(
                Status.ERROR, name, reason=verdict, log=proc.log, time_s=proc.wall_s,
                cpu_s=proc.cpu_s,
            )  # fmt: skip
    return interpret_run(name, encoding, proc, text, no_plan, solved_status, rename)


def interpret_run(
    name: str,
    encoding: Encoding,
    proc: ProcessResult,
    text: str | None,
    no_plan: VerdictRule,
    solved_status: Status,
    rename: Mapping[str, str] | None = None,
) -> PlanResult:
    """The result of a finished run: its plan read back as rotations, or the verdict."""
    if text is None:
        verdict = no_plan(proc)
        return PlanResult(
            verdict.status,
            name,
            reason=verdict.reason,
            log=proc.log,
            time_s=proc.wall_s,
            cpu_s=proc.cpu_s,
        )
    try:
        parsed = parse_plan(text, source=f"{name} plan")
        actions = tuple(GroundAction((rename or {}).get(a.name, a.name), a.args) for a in parsed)
        vocabulary = encoding.vocabulary
        plan = () if vocabulary is None else tuple(vocabulary.interpret(a) for a in actions)
    except PlanhrcError as exc:  # not a plan of this domain: bad syntax, action or joint
        reason = f"unreadable plan: {exc}"
        return PlanResult(
            Status.ERROR, name, reason=reason, log=proc.log, time_s=proc.wall_s, cpu_s=proc.cpu_s
        )
    if not actions and not encoding.goal_holds_initially():
        reason = "the planner returned an empty plan, but the goal does not hold initially"
        return PlanResult(
            Status.ERROR, name, reason=reason, log=proc.log, time_s=proc.wall_s, cpu_s=proc.cpu_s
        )
    status = solved_status
    if proc.exit is not Exit.EXITED or proc.returncode not in (0, None):
        status = Status.SOLVED  # a plan found before a limit hit: not proven optimal
    return PlanResult(
        status,
        name,
        plan,
        actions,
        optimal=True if status is Status.SOLVED_OPTIMALLY else None,
        log=proc.log,
        time_s=proc.wall_s,
        cpu_s=proc.cpu_s,
    )
