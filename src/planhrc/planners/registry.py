"""The lazy registry of planner backends by name; an unavailable backend is listed with its reason.

Names: ``builtin``, ``fast-downward`` (lama-first), ``fast-downward-opt`` (astar(blind())),
``fast-downward:ALIAS`` or ``fast-downward:SEARCH``, ``lapkt`` (BFWS), ``lapkt-siw``, ``lapkt-bfsf``,
``lapkt:PLANNER``, ``probe``, ``madagascar``, ``command:TEMPLATE`` (``{domain} {problem} {plan}``;
``command+numbered:`` for planners writing plan.1, plan.2, …), portfolios ``a,b`` (first valid) or
``shortest:a,b``, and the portfolio presets ``external`` and ``paper``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

from planhrc.errors import PlannerError
from planhrc.planning.backend import BUILTIN_DESCRIPTION, BuiltinPlanner, PlannerBackend

if TYPE_CHECKING:
    from planhrc.planners.portfolio import Portfolio

# The external backends are imported when one is asked for, so that ``builtin`` (the command
# line's default) does not pay for subprocess, tempfile and the backends' modules.
ModeName = Literal["first", "shortest"]  # planhrc.planners.portfolio.Mode's values


@dataclass(frozen=True)
class Entry:
    """A registered name: how to build the backend and how to tell whether it can run here."""

    name: str
    description: str
    build: Callable[[], PlannerBackend]
    missing: Callable[[], str | None]


@dataclass(frozen=True)
class Availability:
    """Whether a registered backend can run on this machine, and if not, why."""

    name: str
    description: str
    reason: str | None

    @property
    def available(self) -> bool:
        """True when nothing is missing."""
        return self.reason is None


def _nothing_missing() -> str | None:
    return None


def _fast_downward() -> PlannerBackend:
    from planhrc.planners.fast_downward import FastDownwardPlanner

    return FastDownwardPlanner()


def _fast_downward_opt() -> PlannerBackend:
    from planhrc.planners.fast_downward import FastDownwardPlanner

    return FastDownwardPlanner("fast-downward-opt", alias=None, search="astar(blind())")


def _fast_downward_missing() -> str | None:
    from planhrc.planners.fast_downward import fast_downward_missing

    return fast_downward_missing()


def _lapkt(name: str = "lapkt", planner: str | None = None) -> Callable[[], PlannerBackend]:
    def build() -> PlannerBackend:
        from planhrc.planners.lapkt import LapktPlanner

        return LapktPlanner() if planner is None else LapktPlanner(name, planner)

    return build


def _lapkt_missing() -> str | None:
    from planhrc.planners.lapkt import lapkt_missing

    return lapkt_missing()


def _probe() -> PlannerBackend:
    from planhrc.planners.command import probe

    return probe()


def _madagascar() -> PlannerBackend:
    from planhrc.planners.command import madagascar

    return madagascar()


def _probe_missing() -> str | None:
    from planhrc.planners.command import probe

    return probe().missing()


def _madagascar_missing() -> str | None:
    from planhrc.planners.command import madagascar

    return madagascar().missing()


def _all_missing(*names: str) -> Callable[[], str | None]:
    def missing() -> str | None:
        reasons = [f"{n}: {r}" for n in names if (r := ENTRIES[n].missing()) is not None]
        return "; ".join(reasons) if len(reasons) == len(names) else None

    return missing


ENTRIES: dict[str, Entry] = {
    e.name: e
    for e in (
        Entry("builtin", BUILTIN_DESCRIPTION, BuiltinPlanner, _nothing_missing),
        Entry(
            "fast-downward",
            "Fast Downward, alias lama-first (conditional effects; satisficing)",
            _fast_downward,
            _fast_downward_missing,
        ),
        Entry(
            "fast-downward-opt",
            "Fast Downward, astar(blind()) (optimal, conditional effects)",
            _fast_downward_opt,
            _fast_downward_missing,
        ),
        Entry("lapkt", "LAPKT BFWS (DUAL-BFWS)", _lapkt(), _lapkt_missing),
        Entry(
            "lapkt-siw",
            "LAPKT SIW (incomplete)",
            _lapkt("lapkt-siw", "SIW_Planner"),
            _lapkt_missing,
        ),
        Entry("lapkt-bfsf", "LAPKT BFS(f)", _lapkt("lapkt-bfsf", "BFS_f_Planner"), _lapkt_missing),
        Entry("probe", "Probe (the paper's; anytime, plan.N)", _probe, _probe_missing),
        Entry("madagascar", "Madagascar MpC/Mp/M (the paper's)", _madagascar, _madagascar_missing),
    )
}

PRESETS: dict[str, tuple[ModeName, tuple[str, ...]]] = {
    "external": ("first", ("fast-downward", "lapkt")),
    "paper": ("first", ("probe", "madagascar")),
}


def list_planners() -> list[Availability]:
    """Every registered name and preset with its availability (nothing hidden)."""
    out = [Availability(e.name, e.description, e.missing()) for e in ENTRIES.values()]
    for name, (mode, members) in PRESETS.items():
        desc = f"portfolio ({mode} valid plan) of " + ", ".join(members)
        out.append(Availability(name, desc, _all_missing(*members)()))
    return out


def availability(name: str) -> Availability:
    """The availability of one registered name."""
    for a in list_planners():
        if a.name == name:
            return a
    raise PlannerError(_unknown(name))


def planner_missing(name: str) -> str | None:
    """Why the planner a name denotes cannot run here (not installed, an unknown name), or None.
    A portfolio (``a+b`` or ``a,b``) can run when any member can."""
    spec = name.replace("+", ",").strip()
    if spec in ENTRIES or spec in PRESETS:
        return availability(spec).reason
    try:
        backend = get_planner(spec)
    except PlannerError as exc:
        return str(exc)
    missing = getattr(backend, "missing", None)
    reason = missing() if callable(missing) else None
    return None if reason is None else str(reason)


def _unknown(name: str) -> str:
    names = [*ENTRIES, *PRESETS]
    return (
        f"unknown planner {name!r}; available: {', '.join(names)}, fast-downward:ALIAS|SEARCH, "
        "lapkt:PLANNER, command:'TEMPLATE', a,b or shortest:a,b"
    )


def _portfolio(name: str, mode: ModeName, specs: list[str]) -> Portfolio:
    from planhrc.planners.portfolio import Mode, Portfolio

    if specs and all(not s.strip() for s in specs):
        raise PlannerError(f"portfolio {name!r} names no planners")
    if any(not s.strip() for s in specs):
        raise PlannerError(f"portfolio {name!r} has an empty member; write a,b or shortest:a,b")
    members = tuple(get_planner(s.strip()) for s in specs)
    if len(members) < 1:
        raise PlannerError(f"portfolio {name!r} names no planners")
    return Portfolio(name, members, Mode(mode))


def get_planner(name: str, check_program: bool = True) -> PlannerBackend:
    """The backend a name denotes; raises PlannerError naming the valid forms.
    ``check_program=False``: a ``command:`` planner's program need not be on this machine's
    PATH (a cluster's client: the workers are asked whether they have it)."""
    spec = name.strip()
    if spec == "builtin":
        return BuiltinPlanner()
    if spec.startswith("command:") or spec.startswith("command+numbered:"):
        from planhrc.planners.command import CommandPlanner, PlanRule

        head, _, template = spec.partition(":")
        rule = PlanRule.NUMBERED if head == "command+numbered" else PlanRule.FILE
        command = CommandPlanner.from_template(template, rule)
        missing = command.missing() if check_program else None
        if missing is not None:  # a command that can never run here is bad input, not an outcome
            raise PlannerError(
                f"--planner {spec!r}: the program {command.template[0]!r} is {missing}"
            )
        return command
    if spec.startswith("shortest:"):
        return _portfolio(spec, "shortest", spec.removeprefix("shortest:").split(","))
    if "," in spec:
        return _portfolio(spec, "first", spec.split(","))
    if spec in PRESETS:
        mode, members = PRESETS[spec]
        return _portfolio(spec, mode, list(members))
    if spec.startswith("fast-downward:"):
        from planhrc.planners.fast_downward import FastDownwardPlanner

        return FastDownwardPlanner.from_spec(spec.partition(":")[2])
    if spec.startswith("lapkt:"):
        from planhrc.planners.lapkt import PLANNERS as LAPKT_PLANNERS
        from planhrc.planners.lapkt import LapktPlanner

        planner = spec.partition(":")[2]
        if planner not in LAPKT_PLANNERS:
            raise PlannerError(
                f"unknown LAPKT planner {planner!r}; choose one of " + ", ".join(LAPKT_PLANNERS)
            )
        return LapktPlanner(spec, planner)
    entry = ENTRIES.get(spec)
    if entry is None:
        raise PlannerError(_unknown(name))
    return entry.build()
