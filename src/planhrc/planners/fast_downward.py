"""Fast Downward, as bundled by ``up-fast-downward``: any alias or search string, exit codes mapped.

lama-first (the default) handles conditional effects; for an optimal plan with conditional effects
use ``astar(blind())`` (``fast-downward-opt``): lmcut and the seq-opt-lmcut alias reject them
(exit code 34, reported as unsupported).
"""

from __future__ import annotations

import importlib.util
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

from planhrc.errors import PlannerError
from planhrc.pddl.encoding import Encoding
from planhrc.planners.external import (
    DEFAULT_MEMORY_MB,
    RunFiles,
    Verdict,
    default_verdict,
    read_numbered_plans,
    refuse,
    run_external,
)
from planhrc.planning.backend import Capabilities
from planhrc.planning.process import Exit, ProcessResult
from planhrc.planning.result import PlanResult, Status

# driver/returncodes.py of Fast Downward
_UNSOLVABLE = {10: "the translator proved the task unsolvable", 11: "search proved it unsolvable"}
_MEMOUT = {20, 22, 24}
_TIMEOUT = {21, 23}
_UNSUPPORTED = {34, 37}
_ADMISSIBLE = re.compile(
    r"^astar\(\s*(blind|lmcut|hmax|ipdb|cegar|merge_and_shrink|operatorcounting|cpdbs|zopdbs|pdb|hm)\b"
)


def fast_downward_script() -> Path | None:
    """The bundled ``fast-downward.py``, or None when up-fast-downward is not installed."""
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or spec.origin is None:
        return None
    script = Path(spec.origin).parent / "downward" / "fast-downward.py"
    return script if script.exists() else None


def fast_downward_missing() -> str | None:
    """Why Fast Downward cannot run here, or None."""
    if fast_downward_script() is None:
        return "not installed (pip install 'planhrc[planners]' for up-fast-downward)"
    return None


def _verdict(proc: ProcessResult) -> Verdict:
    code = proc.returncode
    if proc.exit is not Exit.EXITED or code is None:
        return default_verdict(proc)
    if code in _UNSOLVABLE:
        return Verdict(Status.UNSOLVABLE, _UNSOLVABLE[code])
    if code == 12:
        return Verdict(Status.ERROR, "incomplete search ended without a plan")
    if code in _MEMOUT:
        return Verdict(Status.MEMOUT, f"Fast Downward ran out of memory (exit {code})")
    if code in _TIMEOUT:
        return Verdict(Status.TIMEOUT, f"Fast Downward ran out of time (exit {code})")
    if code in _UNSUPPORTED:
        return Verdict(
            Status.UNSUPPORTED, f"the configuration does not support the task (exit {code})"
        )
    if code == 0:
        return Verdict(Status.ERROR, "exited 0 without writing a plan")
    return Verdict(Status.ERROR, f"Fast Downward failed (exit {code})")


@dataclass(frozen=True)
class FastDownwardPlanner:
    """Fast Downward with an alias (default lama-first) or a search string such as astar(blind())."""

    name: str = "fast-downward"
    alias: str | None = "lama-first"
    search: str | None = None
    memory_mb: int | None = DEFAULT_MEMORY_MB
    capabilities: Capabilities = field(init=False)

    def __post_init__(self) -> None:
        if (self.alias is None) == (self.search is None):
            raise PlannerError("Fast Downward needs exactly one of an alias or a search string")
        config = self.alias or self.search or ""
        optimal = config.startswith("seq-opt") or bool(_ADMISSIBLE.match(config))
        conditional = "lmcut" not in config
        object.__setattr__(
            self, "capabilities", Capabilities(conditional_effects=conditional, optimal=optimal)
        )

    @classmethod
    def from_spec(cls, spec: str) -> FastDownwardPlanner:
        """``lama-first`` (an alias) or ``astar(blind())`` (a search string, it has a parenthesis)."""
        name = f"fast-downward:{spec}"
        return cls(name, alias=None, search=spec) if "(" in spec else cls(name, alias=spec)

    def argv(self, files: RunFiles) -> list[str]:
        """The driver's command line for one run."""
        script = fast_downward_script()
        if script is None:
            raise PlannerError(f"{self.name}: {fast_downward_missing()}")
        head = [sys.executable, str(script), "--plan-file", str(files.plan)]
        if self.alias is not None:
            return [*head, "--alias", self.alias, str(files.domain), str(files.problem)]
        return [*head, str(files.domain), str(files.problem), "--search", str(self.search)]

    def solve(self, encoding: Encoding, timeout_s: float) -> PlanResult:
        """Run Fast Downward once in its own directory."""
        refused = refuse(self.name, fast_downward_missing(), self.capabilities, encoding)
        if refused is not None:
            return refused
        solved = Status.SOLVED_OPTIMALLY if self.capabilities.optimal else Status.SOLVED
        return run_external(
            self.name,
            encoding,
            self.argv,
            timeout_s=timeout_s,
            memory_mb=self.memory_mb,
            read_plan=read_numbered_plans,  # anytime aliases write plan.1, plan.2, …
            no_plan=_verdict,
            solved_status=solved,
        )
