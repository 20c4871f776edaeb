"""``planhrc bench`` on Dask distributed: one task per run, each holding one whole core.

Dask schedules; planhrc only checks the workers and keeps the table. Each run is one task that
needs the worker resource ``core=1``, so two planner runs never share a core and the times stay
honest. Before any run is sent, every worker says which planners it can run and on what CPU
(``bench/task.py``); a run goes only to workers that can run its planner. Only this process writes
the CSV (``bench/table.py``), one row per finished run, keyed as without a cluster, so:

- a worker that dies mid-run has its run sent again, to the workers left: the scheduler fails a
  task whose worker died at once (``allowed-failures`` 0), and this process decides from the
  start events each run sends: a run that had not started, or had started once, is sent again; a
  run whose worker died under it twice is not tried a third time, its row is ``error`` with that
  reason; every row says its tries and the worker that finished it;
- a client killed and started again reads the CSV and sends only the runs not in it.

At most one run per core is running and two more per worker wait on it (so a core goes from one
run to the next without a round trip to this process); Dask's resources keep the waiting ones
from starting before a core is free.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
import uuid
from collections import defaultdict, deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from planhrc.bench.runner import BenchConfig, Job, Row, RunKey, failed_row, job_key, pending, stamp
from planhrc.bench.table import Table
from planhrc.bench.task import CORE, START_TOPIC, Survey, run_task, survey
from planhrc.errors import InvalidValueError

if TYPE_CHECKING:
    from distributed import Client, Future

#: The scheduler fails a task whose worker died at once; the client counts the starts.
ALLOWED_FAILURES = 0
#: A run whose worker died under it this many times is recorded as an error, not tried again.
MAX_CRASHES = 2
#: Runs waiting on each worker for a core, so that it goes from run to run without a round trip.
WAITING = 2
POLL_S = 1.0  # how often the workers are looked at while runs are in flight

Say = Callable[[str], None]
OnRow = Callable[[Job, Row], None]


@dataclass(frozen=True)
class WorkerInfo:
    """A worker as checked: its cores (the ``core`` resource), its survey, or why it is unusable."""

    address: str
    cores: int
    survey: Survey | None
    error: str | None = None

    def can_run(self, planner: str) -> bool:
        """True when the worker is usable and has the planner."""
        return self.usable and self.survey is not None and self.survey.missing[planner] is None

    @property
    def usable(self) -> bool:
        """Surveyed without error and offering at least one core."""
        return self.error is None and self.survey is not None and self.cores >= 1

    def describe(self) -> str:
        """``tcp://127.0.0.1:4000: AMD EPYC, 1 core; probe: not installed (...)``."""
        if self.error is not None:
            return f"{self.address}: not used ({self.error})"
        assert self.survey is not None
        lacks = [f"{p}: {why}" for p, why in self.survey.missing.items() if why is not None]
        cores = f"{self.cores} core" + ("s" if self.cores != 1 else "")
        text = f"{self.address}: {self.survey.cpu_model}, {cores}"
        return text + ("; " + "; ".join(lacks) if lacks else "")


def _quiet_dask() -> None:
    """Dask's own log lines off: planhrc says what happened, in one line each."""
    for name in ("distributed", "bokeh", "tornado"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


def _set_allowed_failures(n: int) -> Callable[..., int]:
    def allowed_failures(dask_scheduler: Any) -> int:  # runs on the scheduler, pickled by value
        dask_scheduler.allowed_failures = n
        return n

    return allowed_failures


@contextlib.contextmanager
def connect(address: str | None, workers: int | None, timeout_s: float) -> Iterator[Client]:
    """A client of the scheduler at ``address``, or of an embedded cluster of ``workers`` worker
    processes on 127.0.0.1 (one thread and one core each); closed on exit."""
    import dask
    from distributed import Client, LocalCluster

    _quiet_dask()
    settings = {
        "distributed.scheduler.allowed-failures": ALLOWED_FAILURES,
        "distributed.comm.timeouts.connect": f"{timeout_s}s",
    }
    with dask.config.set(settings):
        if address is not None:
            try:
                _answers(address, timeout_s)  # bounded: a port that never speaks hangs a Client
                client = Client(address, timeout=timeout_s, set_as_default=True)
            except (OSError, TimeoutError, ValueError) as exc:
                why = " ".join(str(exc).split()) or "no answer"
                raise InvalidValueError(
                    f"--cluster {address}: no Dask scheduler answered within {timeout_s:g} s "
                    f"({why[:160]})"
                ) from None
            with client:
                client.run_on_scheduler(_set_allowed_failures(ALLOWED_FAILURES))
                yield client
            return
        assert workers is not None
        with (
            LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                resources={CORE: 1},
                host="127.0.0.1",
                dashboard_address="127.0.0.1:0",
                worker_dashboard_address=None,
                silence_logs=logging.CRITICAL,
            ) as cluster,
            Client(cluster, set_as_default=True) as client,
        ):
            yield client


def _answers(address: str, timeout_s: float) -> None:
    """Connect to the address and complete Dask's handshake within the timeout, or raise."""
    import asyncio

    from distributed.comm.core import connect

    async def handshake() -> None:
        comm = await asyncio.wait_for(connect(address, timeout=timeout_s), timeout_s)
        await comm.close()

    asyncio.run(handshake())


def dashboard(client: Client) -> str | None:
    """The Dask dashboard's address, or None when the scheduler serves none (no bokeh)."""
    services = client.scheduler_info().get("services", {})
    return str(client.dashboard_link) if "dashboard" in services else None


class Fleet:
    """The workers as checked so far; new ones are surveyed before any run goes to them."""

    def __init__(self, client: Client, planners: list[str], say: Say) -> None:
        self.client = client
        self.planners = planners
        self.say = say
        self.workers: dict[str, WorkerInfo] = {}

    def refresh(self) -> bool:
        """Forget workers gone, survey the new ones; True when the set changed."""
        # asked afresh: the client's cached identity is refreshed without workers behind our back
        scheduler = self.client.scheduler
        assert scheduler is not None  # a connected client
        identity = self.client.sync(scheduler.identity, n_workers=-1)
        current: dict[str, Any] = identity.get("workers", {})
        gone = [a for a in self.workers if a not in current]
        for address in gone:
            del self.workers[address]
            self.say(f"worker {address} left")
        new = [a for a in current if a not in self.workers]
        if new:
            answers = self.client.run(survey, self.planners, workers=new, on_error="return")
            for address in new:
                answer = answers.get(address)
                cores = int(current[address].get("resources", {}).get(CORE, 0))
                info = _checked(address, cores, answer)
                self.workers[address] = info
                self.say(f"worker {info.describe()}")
        return bool(gone or new)

    def capable(self, planner: str) -> list[str]:
        """The addresses of the workers that can run the planner."""
        return [a for a, w in self.workers.items() if w.can_run(planner)]

    def slots(self) -> int:
        """How many runs may be in flight: the usable workers' cores, and WAITING more each."""
        return sum(w.cores + WAITING for w in self.workers.values() if w.usable)

    def why_not(self, planner: str) -> str:
        """Why no worker can run the planner."""
        reasons = {
            w.survey.missing[planner] or "" if w.survey is not None else w.error or ""
            for w in self.workers.values()
        }
        return "; ".join(sorted(r for r in reasons if r)) or "no usable worker"


def _checked(address: str, cores: int, answer: object) -> WorkerInfo:
    if isinstance(answer, Survey):
        if cores < 1:
            why = f"offers no '{CORE}' resource; start it with --resources {CORE}=N"
            return WorkerInfo(address, cores, answer, why)
        return WorkerInfo(address, cores, answer)
    if isinstance(answer, BaseException):
        text = " ".join(str(answer).split())[:160]
        return WorkerInfo(
            address, cores, None, f"its check failed: {type(answer).__name__}: {text}"
        )
    return WorkerInfo(address, cores, None, "did not answer the check")


class Starts:
    """The start events of the runs: how many times each was tried, and where."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._where: dict[RunKey, list[str]] = defaultdict(list)

    def __call__(self, event: tuple[float, dict[str, Any]]) -> None:
        _, msg = event
        key = tuple(msg["key"])
        with self._lock:
            self._where[(str(key[0]), str(key[1]), str(key[2]), str(key[3]), int(key[4]))].append(
                str(msg["worker"])
            )

    def tries(self, key: RunKey) -> list[str]:
        """The workers the run was started on, in order."""
        with self._lock:
            return list(self._where.get(key, []))

    def forget(self, key: RunKey) -> None:
        """The run has its row."""
        with self._lock:
            self._where.pop(key, None)


def dispatch(
    client: Client, config: BenchConfig, table: Table, say: Say, on_row: OnRow | None = None
) -> list[str]:
    """Run the protocol's pending runs on the cluster, writing each row as it comes; the planners
    no worker can run are skipped (one line each), and returned."""
    from distributed import wait

    fleet = Fleet(client, list(config.planners), say)
    fleet.refresh()
    skipped = [p for p in config.planners if not fleet.capable(p)]
    for p in skipped:
        say(f"skipping {p}: no worker can run it ({fleet.why_not(p)}); its rows are not written")
    queue = deque(j for j in pending(config, table.done) if j.planner not in skipped)
    starts = Starts()
    client.subscribe_topic(START_TOPIC, starts)
    inflight: dict[Future[Row], tuple[Job, frozenset[str]]] = {}
    idle_since: float | None = None
    looked = time.monotonic()
    try:
        while queue or inflight:
            while queue and len(inflight) < fleet.slots():
                job = queue.popleft()
                allowed = fleet.capable(job.planner)
                if not allowed:  # its workers are gone: wait for one that can run it
                    queue.appendleft(job)
                    break
                inflight[_submit(client, job, config, allowed)] = (job, frozenset(allowed))
            if inflight:
                idle_since = None
                try:
                    done = wait(list(inflight), timeout=POLL_S, return_when="FIRST_COMPLETED").done
                except TimeoutError:  # none finished within the poll: look at the workers
                    done = set()
                for future in done:
                    job, _ = inflight.pop(future)
                    row = _row(future, job, config, starts, fleet)
                    if row is None:
                        queue.appendleft(job)
                        continue
                    starts.forget(job_key(job))
                    if table.write(row) and on_row is not None:
                        on_row(job, row)
            else:
                if idle_since is None:
                    idle_since = time.monotonic()
                    say("waiting for a worker that can run the remaining runs")
                time.sleep(POLL_S)
            if time.monotonic() - looked >= POLL_S:
                looked = time.monotonic()
                if fleet.refresh():
                    _requeue_stranded(inflight, fleet, queue)
    finally:
        client.unsubscribe_topic(START_TOPIC)
        for future in inflight:
            future.cancel()
    return skipped


def _submit(client: Client, job: Job, config: BenchConfig, allowed: list[str]) -> Future[Row]:
    inst = job.instance
    name = (
        f"run-{inst.label}-{job.formulation.value}-{job.planner}-{job.run}-{uuid.uuid4().hex[:8]}"
    )
    return client.submit(
        run_task,
        job,
        config.timeout_s,
        config.validate,
        key=name,
        resources={CORE: 1},
        workers=allowed,
        allow_other_workers=False,
        pure=False,
    )


def _requeue_stranded(
    inflight: dict[Future[Row], tuple[Job, frozenset[str]]], fleet: Fleet, queue: deque[Job]
) -> None:
    """Runs whose allowed workers are all gone (a restarted worker has a new address) are
    cancelled and sent again to the workers that can run them now."""
    alive = set(fleet.workers)
    for future, (job, allowed) in list(inflight.items()):
        if not allowed & alive:
            future.cancel()
            del inflight[future]
            queue.appendleft(job)


def _row(
    future: Future[Row], job: Job, config: BenchConfig, starts: Starts, fleet: Fleet
) -> Row | None:
    """The finished run's row (None: to be sent again: cancelled, or its worker died under it
    fewer than MAX_CRASHES times)."""
    from distributed.scheduler import KilledWorker

    if future.status == "cancelled":
        return None
    tried = starts.tries(job_key(job))
    if future.status == "finished":
        row: Row = future.result()
        return row | {"tries": str(max(1, len(tried)))}
    exc = future.exception()
    if isinstance(exc, KilledWorker):
        if len(tried) < MAX_CRASHES:
            return None
        last = exc.last_worker.address
        reason = (
            f"its worker died {len(tried)} times while it ran ({', '.join(tried)}); not tried again"
        )
        tries = len(tried)
    else:
        last = tried[-1] if tried else ""
        reason = f"the run failed on its worker: {type(exc).__name__}: {exc}"
        tries = max(1, len(tried))
    row = stamp(failed_row(job, reason, config.timeout_s), last, tries)
    info = fleet.workers.get(last)
    model = info.survey.cpu_model if info is not None and info.survey is not None else ""
    return row | {"cpu_model": model, "load": "", "host": "", "host_cpus": ""}
