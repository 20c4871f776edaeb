"""What a cluster's worker runs: its survey (which planners it can run, its CPU) and one run.

Imported on the workers by name, so they need planhrc installed (with the extras and binaries of
the planners they are to run); the survey says what each one has before any run is sent to it.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

from planhrc.bench import machine
from planhrc.bench.runner import Job, Row, job_key, run_job, stamp
from planhrc.planning.backend import PlannerBackend

#: The topic a run announces its start on (the client counts the tries from it).
START_TOPIC = "planhrc-bench-start"
#: The worker resource one run needs: a whole core, so that two runs never share one.
CORE = "core"


@dataclass(frozen=True)
class Survey:
    """One worker's answer: its CPU, the planhrc it runs, and why it cannot run a planner."""

    cpu_model: str
    cores: int
    python: str
    planhrc: str
    missing: dict[str, str | None]


def survey(planners: Sequence[str]) -> Survey:
    """What this process can run, checked here (binaries on its PATH, extras installed)."""
    from planhrc import __version__
    from planhrc.planners.registry import planner_missing

    version = f"{sys.version_info.major}.{sys.version_info.minor}.{sys.version_info.micro}"
    missing = {p: planner_missing(p) for p in planners}
    return Survey(machine.cpu_model(), machine.cores(), version, __version__, missing)


@lru_cache(maxsize=32)
def _backend(name: str) -> PlannerBackend:
    from planhrc.planners.registry import get_planner

    return get_planner(name.replace("+", ","))


def run_task(job: Job, timeout_s: float, validate: bool) -> Row:
    """One run on this worker, announced first (so the client counts the tries), stamped with
    the worker's address."""
    from distributed import get_worker

    worker = get_worker()
    key = list(job_key(job))
    worker.log_event(START_TOPIC, {"key": key, "worker": worker.address})
    row = run_job(job, _backend(job.planner), timeout_s, validate)
    return stamp(row, worker.address)
