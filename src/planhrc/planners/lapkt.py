"""LAPKT (the ``lapkt`` package, grounding with Tarski and clingo): BFWS by default, any planner.

LAPKT exits 0 whether or not it finds a plan, so the outcome is read from the plan file and the
``Plan found with cost: N`` line of its log. Its grounder rejects domains that overload an action
name by arity (the published "oriented" domain); such domains are handed over with one name per
overload and the plan's steps renamed back.
"""

from __future__ import annotations

import importlib.util
import re
import sys
from dataclasses import dataclass, field

from planhrc.pddl.encoding import Encoding
from planhrc.planners.external import (
    DEFAULT_MEMORY_MB,
    RunFiles,
    Verdict,
    default_verdict,
    read_plan_text,
    refuse,
    run_external,
)
from planhrc.planning.backend import Capabilities
from planhrc.planning.process import Exit, ProcessResult
from planhrc.planning.result import PlanResult, Status
from planhrc.planning.val import disambiguate_overloads

# lapkt_cmd.py of the lapkt package, run with this interpreter (argv after "-c" goes to LAPKT).
_RUNNER = (
    "from lapkt.parseargs import process_arguments\n"
    "from lapkt.load_planner import Planner\n"
    "planner = Planner(process_arguments())\n"
    "print('PLANNER_EXIT_CODE:', planner.solve())\n"
)
_FOUND = re.compile(r"Plan found with cost:\s*(\d+(?:\.\d+)?)")
_FINISHED = "***Finished LAPKT_SOLVE_TASK"

PLANNERS = {
    "BFWS": "best-first width search (DUAL-BFWS), the default",
    "SIW_Planner": "serialized iterated width (incomplete)",
    "BFS_f_Planner": "greedy best-first search with novelty f",
    "SIW_Plus_Planner": "SIW+ (incomplete)",
    "DFS_Plus_Planner": "DFS+ (incomplete)",
    "SIW_PLUS_BFS_F_Planner": "SIW+ then BFS(f)",
    "IW_Planner": "iterated width (incomplete)",
    "BRFS_Planner": "breadth-first search",
}


def lapkt_missing() -> str | None:
    """Why LAPKT cannot run here, or None."""
    for module in ("lapkt", "tarski", "clingo"):
        if importlib.util.find_spec(module) is None:
            return f"not installed ({module} is missing; pip install 'planhrc[planners]')"
    return None


@dataclass(frozen=True)
class LapktPlanner:
    """One LAPKT planner (BFWS, SIW_Planner, BFS_f_Planner, …) with extra command-line options."""

    name: str = "lapkt"
    planner: str = "BFWS"
    options: tuple[str, ...] = ()
    memory_mb: int | None = DEFAULT_MEMORY_MB
    capabilities: Capabilities = field(default_factory=Capabilities)

    def argv(self, files: RunFiles) -> list[str]:
        """The command line of one run."""
        return [
            sys.executable,
            "-c",
            _RUNNER,
            self.planner,
            "-d",
            str(files.domain),
            "-p",
            str(files.problem),
            "--plan_file",
            str(files.plan),
            "--log_file",
            str(files.workdir / "search.log"),
            *self.options,
        ]

    def _verdict(self, proc: ProcessResult) -> Verdict:
        if proc.exit is not Exit.EXITED or proc.returncode != 0:
            return default_verdict(proc)
        if _FINISHED in proc.stdout:
            return Verdict(
                Status.ERROR,
                f"{self.planner} ended without a plan (LAPKT does not prove unsolvability)",
            )
        return Verdict(Status.ERROR, "LAPKT exited 0 before searching (see the log)")

    def _read(self, files: RunFiles, proc: ProcessResult) -> str | None:
        found = _FOUND.search(proc.stdout)
        if found is None:
            return None
        if not files.plan.exists():
            return "" if float(found.group(1)) == 0 else None
        return read_plan_text(files.plan)

    def solve(self, encoding: Encoding, timeout_s: float) -> PlanResult:
        """Run LAPKT once in its own directory."""
        refused = refuse(self.name, lapkt_missing(), self.capabilities, encoding)
        if refused is not None:
            return refused
        domain, renames = disambiguate_overloads(encoding.domain)
        return run_external(
            self.name,
            encoding,
            self.argv,
            timeout_s=timeout_s,
            memory_mb=self.memory_mb,
            read_plan=self._read,
            no_plan=self._verdict,
            domain_text=domain if renames else None,
            rename={new: old for (old, _), new in renames.items()},
        )
