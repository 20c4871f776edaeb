"""Any external PDDL planner as an argv template with {domain} {problem} {plan}; Probe, Madagascar.

The paper's planners are presets, called as their real binaries want:

- Probe (``probe -d {domain} -i {problem} -o {plan}``): an anytime planner; the paper's build
  writes ``PLAN.1``, ``PLAN.2``, … (the last the best), the IPC-2014 build writes ``PLAN``; both
  are read.
- Madagascar (``MpC``, ``Mp``, ``M`` or ``nplan``): called ``-Q`` (as the IPC-2014 run scripts and
  the paper's scripts do) and with ``-m`` set below planhrc's memory limit (its own default is
  8192 MB, above planhrc's 4 GB address-space limit, so it would die instead of stopping). Its plan
  is read in both of its formats: ``STEP 0: act(a,b) act(c,d)`` (without ``-Q``) and
  ``0 : (act a b)`` (with ``-Q``).

Both run in their own temporary directory, so the ``*.stats`` files they drop in the working
directory go with it. Binaries are looked up on PATH, or given by path in ``PLANHRC_PROBE`` /
``PLANHRC_MADAGASCAR``.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import string
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path

from planhrc.errors import PlannerError
from planhrc.pddl.encoding import Encoding
from planhrc.planners.external import (
    DEFAULT_MEMORY_MB,
    RunFiles,
    read_numbered_plans,
    read_plan_file,
    refuse,
    run_external,
)
from planhrc.planning.backend import Capabilities
from planhrc.planning.process import ProcessResult
from planhrc.planning.result import PlanResult

PLACEHOLDERS = ("{domain}", "{problem}", "{plan}")
#: Every name a template may fill (``RunFiles.fill``).
FIELDS = ("domain", "problem", "plan", "workdir")


def template_problem(part: str) -> str | None:
    """What is wrong with one word of an argv template (a stray brace, an unknown or indexed
    placeholder), or None when ``str.format`` fills it with the known files."""
    try:
        fields = [f for _, f, _, _ in string.Formatter().parse(part) if f is not None]
    except ValueError as exc:  # "Single '}' encountered", "expected '}' before end of string"
        brace = "'}'" if str(exc).startswith("Single '}'") else "'{'"
        return f"a stray {brace} in {part!r} (write {{{{ or }}}} for a literal brace)"
    for f in fields:
        if f not in FIELDS:
            shown = "{" + f + "}" if f else "{}"
            return f"unknown placeholder {shown} in {part!r}"
    return None


class PlanRule(StrEnum):
    """Where the planner leaves its plan."""

    FILE = "file"  # exactly the {plan} path
    NUMBERED = "numbered"  # {plan}.1, {plan}.2, …: the last is the best (Probe)


def resolve_executable(candidates: tuple[str, ...]) -> Path | None:
    """The first candidate that is an executable path or a name found on PATH."""
    for c in candidates:
        if os.sep in c:
            p = Path(c).expanduser()
            if p.is_file() and os.access(p, os.X_OK):
                return p
            continue
        found = shutil.which(c)
        if found is not None:
            return Path(found)
    return None


@dataclass(frozen=True)
class CommandPlanner:
    """An external planner: argv template, executables to try for argv[0], and its plan rule."""

    name: str
    template: tuple[str, ...]
    executables: tuple[str, ...] = ()
    plan_rule: PlanRule = PlanRule.FILE
    memory_mb: int | None = DEFAULT_MEMORY_MB
    capabilities: Capabilities = field(default_factory=Capabilities)
    translate: Callable[[str], str] | None = None  # the planner's plan format to IPC lines

    def __post_init__(self) -> None:
        if not self.template:
            raise PlannerError(f"{self.name}: empty command template")
        joined = " ".join(self.template)
        for part in self.template:
            problem = template_problem(part)
            if problem is not None:
                raise PlannerError(
                    f"{self.name}: command template {joined!r}: {problem}; "
                    "use only {domain}, {problem}, {plan} and {workdir}"
                )
        missing = [p for p in PLACEHOLDERS if p not in joined]
        if missing:
            raise PlannerError(
                f"{self.name}: command template {joined!r} lacks {', '.join(missing)}; "
                "write e.g. 'probe -d {domain} -i {problem} -o {plan}'"
            )
        if not self.executables:
            object.__setattr__(self, "executables", (self.template[0],))

    @classmethod
    def from_template(cls, text: str, plan_rule: PlanRule = PlanRule.FILE) -> CommandPlanner:
        """A planner from a shell-like template string: ``/opt/probe -d {domain} …``."""
        try:
            argv = tuple(shlex.split(text))
        except ValueError as exc:
            raise PlannerError(f"command template {text!r}: {exc}") from None
        name = f"command:{Path(argv[0]).name}" if argv else "command"
        return cls(name, argv, plan_rule=plan_rule)

    def missing(self) -> str | None:
        """Why the planner cannot run here, or None."""
        if resolve_executable(self.executables) is not None:
            return None
        names = ", ".join(self.executables)
        where = "at the given path" if any(os.sep in e for e in self.executables) else "on PATH"
        return f"not installed (binary not found {where}: {names})"

    def argv(self, files: RunFiles) -> list[str]:
        """The filled template, argv[0] resolved."""
        exe = resolve_executable(self.executables)
        if exe is None:
            raise PlannerError(f"{self.name}: {self.missing()}")
        return [str(exe), *files.fill(self.template[1:])]

    def solve(self, encoding: Encoding, timeout_s: float) -> PlanResult:
        """Run the command once in its own directory."""
        refused = refuse(self.name, self.missing(), self.capabilities, encoding)
        if refused is not None:
            return refused
        base = read_numbered_plans if self.plan_rule is PlanRule.NUMBERED else read_plan_file
        translate = self.translate

        def reader(files: RunFiles, proc: ProcessResult) -> str | None:
            """The plan the rule finds, in IPC lines."""
            text = base(files, proc)
            return text if text is None or translate is None else translate(text)

        return run_external(
            self.name,
            encoding,
            self.argv,
            timeout_s=timeout_s,
            memory_mb=self.memory_mb,
            read_plan=reader,
        )


def _with_env(var: str, names: tuple[str, ...]) -> tuple[str, ...]:
    given = os.environ.get(var)
    return (given, *names) if given else names


def probe() -> CommandPlanner:
    """Probe (Lipovetzky & Geffner), the paper's first planner: PLAN.1, PLAN.2, … or PLAN."""
    return CommandPlanner(
        "probe",
        ("probe", "-d", "{domain}", "-i", "{problem}", "-o", "{plan}"),
        _with_env("PLANHRC_PROBE", ("probe",)),
        PlanRule.NUMBERED,
    )


#: Address space Madagascar needs besides its ``-m`` pool (code, stack, the parser's structures).
MADAGASCAR_HEADROOM_MB = 512


def madagascar(memory_mb: int = DEFAULT_MEMORY_MB) -> CommandPlanner:
    """Madagascar (Rintanen), the paper's second planner: MpC, Mp, M or nplan, with -Q and -m."""
    pool = max(64, memory_mb - MADAGASCAR_HEADROOM_MB)
    return CommandPlanner(
        "madagascar",
        ("M", "-Q", "-m", str(pool), "{domain}", "{problem}", "-o", "{plan}"),
        _with_env("PLANHRC_MADAGASCAR", ("MpC", "Mp", "M", "nplan")),
        memory_mb=memory_mb,
        translate=madagascar_plan,
    )


_STEP_LINE = re.compile(r"^\s*STEP\s+(\d+)\s*:(.*)$", re.IGNORECASE)
_CALL = re.compile(r"([^\s(),]+)\(([^()]*)\)")


def madagascar_plan(text: str) -> str:
    """Madagascar's plan as IPC lines: ``STEP 0: a(x,y) b(z)`` → ``(a x y)`` ``(b z)``.

    Lines already in the ``-Q`` format (``0 : (a x y)``) and comments pass through unchanged.
    """
    out = []
    for line in text.splitlines():
        m = _STEP_LINE.match(line)
        if m is None:
            out.append(line)
            continue
        rest = m.group(2).strip()
        calls = _CALL.findall(rest)
        if _CALL.sub("", rest).strip():
            out.append(line)  # not Madagascar's format after all: let the plan reader name it
            continue
        for name, args in calls:
            parts = [a.strip() for a in args.split(",") if a.strip()]
            out.append(f"{m.group(1)} : (" + " ".join([name, *parts]) + ")")
    return "\n".join(out) + "\n"
