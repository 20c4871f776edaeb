"""``planhrc bench --cluster`` on a real Dask scheduler and real workers on 127.0.0.1.

The test starts ``dask scheduler`` and ``dask worker`` processes, runs ``planhrc bench`` against
them as a process, and kills workers and the client with SIGKILL mid-run: every run of the grid
must end in the CSV exactly once. Planners are the fakes of ``tests/fakes`` (a Probe that one
worker has and the other lacks, a planner that works a second, one that kills its worker).
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import pytest

from planhrc.bench.summary import is_solved
from planhrc.bench.table import key_of, read_rows
from planhrc.ros.network import listening

from .processes import alive, wait_for

pytest.importorskip("distributed", reason="the cluster extra (pip install -e '.[cluster]')")
pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(not Path("/proc/self/net/tcp").exists(), reason="needs Linux /proc"),
]

FAKES = Path(__file__).parent / "fakes"
BIN = Path(sys.executable).parent
#: Dask's command line from this interpreter (the tests may run in .venv-ros, whose bin holds
#: no dask script: its packages, dask among them, come from .venv)
DASK = (sys.executable, "-m", "dask")
SLOW = "command:slow {domain} {problem} {plan} 1.5"  # found on the workers' PATH
KILLER = "command:killer {domain} {problem} {plan}"


def _script(directory: Path, name: str, fake: str) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / name
    path.write_text(f'#!/bin/sh\nexec "{sys.executable}" "{FAKES / fake}" "$@"\n')
    path.chmod(0o755)


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PLANHRC_", "DASK_"))}
    return env | extra


class Cluster:
    """A scheduler and workers started here, each a process of its own (killed at the end)."""

    def __init__(self, tmp: Path) -> None:
        self.tmp = tmp
        self.procs: list[subprocess.Popen[bytes]] = []
        self.workers: dict[str, subprocess.Popen[bytes]] = {}
        self.bin = tmp / "bin"  # the fake planners every worker has
        _script(self.bin, "slow", "sleep_then_exit.py")
        _script(self.bin, "killer", "kill_worker.py")
        info = tmp / "scheduler.json"
        self.scheduler = self._start(
            [*DASK, "scheduler", "--host", "127.0.0.1", "--port", "0",
             "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(info)],
            "scheduler",
        )  # fmt: skip
        assert wait_for(lambda: info.exists() and info.stat().st_size > 0, 60), self.log(
            "scheduler"
        )
        time.sleep(0.2)
        self.address = json.loads(info.read_text())["address"]

    def _start(self, argv: list[str], name: str, **env: str) -> subprocess.Popen[bytes]:
        log = (self.tmp / f"{name}.log").open("wb")
        proc = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=_env(**env))
        self.procs.append(proc)
        return proc

    def log(self, name: str) -> str:
        path = self.tmp / f"{name}.log"
        return path.read_text(errors="replace")[-3000:] if path.exists() else ""

    def worker(self, name: str, path: str = "", **env: str) -> subprocess.Popen[bytes]:
        """A worker with one thread and one core, no nanny (a SIGKILL ends it for good); its PATH
        is the fake planners' directory, ``path``, then /usr/bin and /bin."""
        env["PATH"] = ":".join(p for p in (str(self.bin), path, "/usr/bin:/bin") if p)
        proc = self._start(
            [*DASK, "worker", self.address, "--name", name, "--host", "127.0.0.1",
             "--nthreads", "1", "--resources", "core=1", "--no-nanny",
             "--dashboard-address", "127.0.0.1:0"],
            name, **env,
        )  # fmt: skip
        self.workers[name] = proc
        return proc

    def wait_workers(self, n: int) -> None:
        from distributed import Client

        with Client(self.address, timeout=30, set_as_default=False) as client:
            client.wait_for_workers(n, timeout=60)

    def close(self) -> None:
        for proc in self.procs:
            if proc.poll() is None:
                proc.kill()
            proc.wait()


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[Cluster]:
    c = Cluster(tmp_path)
    try:
        yield c
    finally:
        c.close()


def bench(cluster: Cluster, csv: Path, *args: str) -> subprocess.Popen[str]:
    """``planhrc bench --cluster`` as a process (its output in ``csv``.log)."""
    argv = [str(BIN / "planhrc"), "bench", "--cluster", cluster.address, "--csv", str(csv)]
    argv += ["--no-plots", "--no-validate", "--links", "4", "--formulations", "relative", *args]
    log = csv.with_suffix(".log").open("a")
    return subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, text=True, env=_env())


def finish(proc: subprocess.Popen[str], timeout: float = 120) -> int:
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        raise


def keys(csv: Path) -> Counter[tuple[str, str, str, str, int]]:
    return Counter(key_of(r) for r in read_rows(csv))


def planner_running(pid: int, marker: str) -> bool:
    """True while a descendant of the process runs a program whose command line has the marker."""
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes()
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        if marker.encode() in cmdline:
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            for _ in range(4):  # planner -> supervisor -> worker
                if ppid == pid:
                    return True
                try:
                    ppid = int(Path(f"/proc/{ppid}/stat").read_text().rsplit(")", 1)[1].split()[1])
                except (OSError, ValueError):
                    break
    return False


def test_a_grid_on_two_workers_with_one_lacking_probe(cluster: Cluster, tmp_path: Path) -> None:
    """Probe's runs go to the worker that has it; a planner no worker has is one line and no
    rows; every socket of the scheduler and the workers listens on 127.0.0.1 only."""
    _script(tmp_path / "probe-bin", "probe", "solving_probe.py")
    with_probe = cluster.worker("has-probe", path=str(tmp_path / "probe-bin"))
    cluster.worker("no-probe")
    cluster.wait_workers(2)
    csv = tmp_path / "b.csv"
    proc = bench(cluster, csv, "--orientations", "3..4", "--runs", "2",
                 "--planners", "builtin,probe,madagascar")  # fmt: skip
    assert finish(proc) == 0, csv.with_suffix(".log").read_text()
    out = csv.with_suffix(".log").read_text()
    assert out.count("skipping madagascar: no worker can run it") == 1
    assert "dashboard: http://127.0.0.1:" in out
    rows = read_rows(csv)
    assert set(keys(csv).values()) == {1} and len(rows) == 2 * 2 * 2
    probe_workers = {r["worker"] for r in rows if r["planner"] == "probe"}
    assert len(probe_workers) == 1 and all(is_solved(r) for r in rows)
    assert {r["tries"] for r in rows} == {"1"} and {r["cpu_model"] for r in rows} != {""}
    for p in (cluster.scheduler, *cluster.workers.values()):
        sockets = listening(p.pid)
        assert sockets and {ip for ip, _ in sockets} == {"127.0.0.1"}, sockets
    assert with_probe.poll() is None


def test_a_worker_killed_mid_run_loses_and_repeats_no_row(cluster: Cluster, tmp_path: Path) -> None:
    doomed = cluster.worker("doomed")
    cluster.worker("survivor")
    cluster.wait_workers(2)
    csv = tmp_path / "b.csv"
    proc = bench(cluster, csv, "--orientations", "3..5", "--runs", "2", "--planners", SLOW)
    assert wait_for(lambda: len(read_rows(csv)) >= 1, 180)
    assert wait_for(lambda: planner_running(doomed.pid, "sleep_then_exit"), 30)
    doomed.send_signal(signal.SIGKILL)
    assert finish(proc) == 0, csv.with_suffix(".log").read_text()
    counts = keys(csv)
    assert len(counts) == 3 * 2 and set(counts.values()) == {1}  # none lost, none twice
    rows = read_rows(csv)
    retried = [r for r in rows if r["tries"] == "2"]
    assert len(retried) == 1, [(r["tries"], r["worker"]) for r in rows]
    survivor = cluster.workers["survivor"]
    assert survivor.poll() is None and not alive(doomed.pid)
    assert "left" in csv.with_suffix(".log").read_text()


def test_the_client_killed_and_run_again_resumes_with_the_same_rows(
    cluster: Cluster, tmp_path: Path
) -> None:
    cluster.worker("a")
    cluster.worker("b")
    cluster.wait_workers(2)
    csv = tmp_path / "b.csv"
    args = ("--orientations", "3..5", "--runs", "2", "--planners", SLOW)
    first = bench(cluster, csv, *args)
    assert wait_for(lambda: len(read_rows(csv)) >= 2, 60)
    first.send_signal(signal.SIGKILL)
    first.wait()
    before = read_rows(csv)
    assert 2 <= len(before) < 6
    assert finish(bench(cluster, csv, *args)) == 0, csv.with_suffix(".log").read_text()
    after = read_rows(csv)
    assert after[: len(before)] == before  # the rows written before the kill are kept as they were
    counts = keys(csv)
    assert len(counts) == 6 and set(counts.values()) == {1}


def test_a_run_that_kills_its_worker_twice_is_an_error_row(
    cluster: Cluster, tmp_path: Path
) -> None:
    cluster.worker("first")
    cluster.worker("second")
    cluster.wait_workers(2)
    csv = tmp_path / "b.csv"
    proc = bench(cluster, csv, "--orientations", "3", "--runs", "1", "--planners", KILLER)
    assert finish(proc) == 0, csv.with_suffix(".log").read_text()
    (row,) = read_rows(csv)
    assert row["status"] == "error" and row["tries"] == "2"
    assert "its worker died 2 times while it ran" in row["reason"]


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.parametrize("silent", [False, True])
def test_a_scheduler_that_does_not_answer_is_one_line_and_exit_2(
    tmp_path: Path, silent: bool
) -> None:
    """A closed port, and a port that accepts and never speaks: one line, exit 2, in time."""
    with socket.socket() as listener:
        if silent:
            listener.bind(("127.0.0.1", 0))
            listener.listen()
            port = int(listener.getsockname()[1])
        else:
            port = _closed_port()
        argv = [str(BIN / "planhrc"), "bench", "--cluster", f"tcp://127.0.0.1:{port}"]
        argv += ["--connect-timeout", "2", "--csv", str(tmp_path / "b.csv"), "--no-plots"]
        start = time.monotonic()
        done = subprocess.run(argv, capture_output=True, text=True, timeout=60, env=_env())
        took = time.monotonic() - start
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "no Dask scheduler answered within 2 s" in lines[0], lines
    assert took < 30
    assert read_rows(tmp_path / "b.csv") == []


def test_embedded_workers_run_a_grid_on_loopback(tmp_path: Path) -> None:
    """``--workers 2``: a LocalCluster of two processes, everything on 127.0.0.1."""
    csv = tmp_path / "b.csv"
    argv = [str(BIN / "planhrc"), "bench", "--workers", "2", "--csv", str(csv), "--no-plots"]
    argv += ["--links", "4", "--orientations", "3..4", "--runs", "1", "--planners", SLOW]
    _script(tmp_path / "bin", "slow", "sleep_then_exit.py")
    env = _env(PATH=f"{tmp_path / 'bin'}:{os.environ['PATH']}")
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=env)  # fmt: skip
    assert wait_for(lambda: planner_running(proc.pid, "sleep_then_exit"), 60)
    family = [proc.pid, *_children(proc.pid)]
    sockets = [s for pid in family for s in listening(pid)]
    assert sockets and {ip for ip, _ in sockets} == {"127.0.0.1"}, sockets
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0, out
    assert len(keys(csv)) == 2 * 2
    assert len({r["worker"] for r in read_rows(csv)}) == 2  # both workers ran some
    assert "dashboard: http://127.0.0.1:" in out and "progress: 4/4 (100%)" in out


def _children(pid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry.name))
    return out
