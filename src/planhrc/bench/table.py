"""The benchmark table: one CSV row per finished run, keyed, appended, flushed, one writer at a time.

The CSV is the state: a run whose key (instance, seed, formulation, planner, run) is already in it
is not run again, so an interrupted benchmark resumes where it stopped, with one process or a
cluster. (A CSV without a ``seed`` column holds seed 0, the default; one without the columns
added later reads them as empty.)
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

from planhrc.errors import InvalidValueError
from planhrc.files import read_input_text
from planhrc.locks import exclusive

COLUMNS = (
    "instance",
    "links",
    "orientations",
    "formulation",
    "planner",
    "run",
    "status",
    "time_s",
    "length",
    "optimal_length",
    "valid",
    "cpu_s",
    "runs",
    "reversals",
    "runs_per_joint",
    "timeout_s",
    "reason",
    "seed",
    "feasible",
    "feasible_optimal_length",
    "tries",
    "worker",
    "cpu_model",
    "load",
    "finished_at",
    "host",
    "host_cpus",
)
KEY_COLUMNS = ("instance", "formulation", "planner", "run")

Row = dict[str, str]
RunKey = tuple[str, str, str, str, int]


def key_of(row: Row) -> RunKey:
    """The identity of one run in the CSV: instance, seed, formulation, planner, run."""
    seed = row.get("seed") or "0"
    return (row["instance"], seed, row["formulation"], row["planner"], int(row["run"]))


def _complete(row: Row) -> bool:
    """False for a row cut short (an interrupted write): missing key fields or a bad run index."""
    if None in row or any(v is None for v in row.values()):
        return False  # too many fields, or too few
    if any(not row[c] for c in KEY_COLUMNS):
        return False
    return row["run"].isdigit()


def read_rows(path: Path) -> list[Row]:
    """The rows of a benchmark CSV (none when it does not exist yet or is empty)."""
    if not path.exists() or path.stat().st_size == 0:
        return []
    text = read_input_text(path, "benchmark CSV", limit=256 * 1024 * 1024)
    with io.StringIO(text, newline="") as fh:
        reader = csv.DictReader(fh)
        missing = set(COLUMNS[:11]) - set(reader.fieldnames or ())
        if missing:
            raise InvalidValueError(
                f"{path} is not a planhrc bench CSV (missing {', '.join(sorted(missing))}); "
                "choose another --csv"
            )
        return [{c: r.get(c) or "" for c in COLUMNS} | r for r in reader if _complete(r)]


def _header(path: Path) -> list[str]:
    with path.open(newline="") as fh:
        return next(csv.reader(fh), list(COLUMNS))


def _ends_with_newline(path: Path) -> bool:
    with path.open("rb") as fh:
        fh.seek(-1, 2)
        return fh.read(1) in (b"\n", b"\r")


class Table:
    """The open CSV of one benchmark: its rows so far, the keys done, and the one writer."""

    def __init__(self, path: Path, rows: list[Row], fh: IO[str], fieldnames: list[str]) -> None:
        self.path = path
        self.rows = rows
        self.done = {key_of(r) for r in rows}
        self._fh = fh
        # the existing header decides the column order, so appended rows line up with it
        self._writer = csv.DictWriter(fh, fieldnames=fieldnames, extrasaction="ignore")

    def write(self, row: Row) -> bool:
        """Append one finished run and flush it; False (nothing written) if its key is in."""
        key = key_of(row)
        if key in self.done:
            return False
        self._writer.writerow(row)
        self._fh.flush()
        self.done.add(key)
        self.rows.append(row)
        return True


@contextmanager
def open_table(path: Path, seed: int = 0) -> Iterator[Table]:
    """The table at ``path``, locked for this process alone (a second writer is refused with
    StoreBusyError rather than interleaving its rows or running the same runs twice)."""
    with exclusive(path, "the benchmark table"):
        rows = read_rows(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fresh = not path.exists() or path.stat().st_size == 0
        fieldnames = list(COLUMNS) if fresh else _header(path)
        if "seed" not in fieldnames and seed != 0:
            raise InvalidValueError(
                f"{path} has no seed column (its runs are seed 0); use another --csv for seed "
                f"{seed}"
            )
        with path.open("a", newline="") as fh:
            if fresh:
                csv.DictWriter(fh, fieldnames=fieldnames).writeheader()
            elif not _ends_with_newline(path):
                fh.write("\r\n")  # a row cut short by an interruption: the next on its own line
            fh.flush()
            yield Table(path, rows, fh, fieldnames)
