"""A benchmark's progress as one line: done/total, ETA, and what is solved per formulation × planner."""

from __future__ import annotations

import math
from collections.abc import Iterable

from planhrc.bench.summary import is_solved
from planhrc.bench.table import Row


def _clock(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    s = round(seconds)
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    return f"{h}h{m:02d}m" if h else f"{m}m{s:02d}s"


class Tally:
    """Counts the rows of one protocol as they come (the clock's times are passed in)."""

    def __init__(self, total: int, rows: Iterable[Row], now: float) -> None:
        self.total = total
        self.start = now
        self.done = 0
        self.fresh = 0  # rows of this session: the ETA comes from their pace
        self.solved: dict[tuple[str, str], list[int]] = {}
        for row in rows:
            self._count(row)

    def _count(self, row: Row) -> None:
        self.done += 1
        cell = self.solved.setdefault((row["formulation"], row["planner"]), [0, 0])
        cell[0] += is_solved(row)
        cell[1] += 1

    def add(self, row: Row) -> None:
        """One more finished run."""
        self._count(row)
        self.fresh += 1

    def eta_s(self, now: float) -> float:
        """Seconds left at this session's pace (infinite before its first row)."""
        if self.fresh == 0:
            return math.inf
        return (now - self.start) / self.fresh * max(0, self.total - self.done)

    def line(self, now: float) -> str:
        """``812/5100 (16%), 0h12m, ETA 1h03m; relative probe 54/60, absolute probe 20/30``."""
        share = self.done / self.total if self.total else 1.0
        parts = [f"{f} {p} {s}/{n}" for (f, p), (s, n) in sorted(self.solved.items())]
        head = (
            f"{self.done}/{self.total} ({share:.0%}), {_clock(now - self.start)}, "
            f"ETA {_clock(self.eta_s(now))}"
        )
        return head + ("; solved " + ", ".join(parts) if parts else "")
