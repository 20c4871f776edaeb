"""Plan quality beyond length: runs per joint and direction reversals (the paper's H2, H4)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from planhrc.model.rotation import Rotation


@dataclass(frozen=True)
class PlanQuality:
    """Runs: maximal blocks of consecutive steps on one joint. Reversals: direction changes."""

    length: int
    runs: int
    joints_touched: int
    reversals: int

    @property
    def runs_per_joint(self) -> float:
        """1.0 when every joint is worked in one block (H4)."""
        return self.runs / self.joints_touched if self.joints_touched else 0.0

    def as_dict(self) -> dict[str, float | int]:
        """For JSON and CSV."""
        return {
            "length": self.length,
            "runs": self.runs,
            "joints_touched": self.joints_touched,
            "runs_per_joint": round(self.runs_per_joint, 3),
            "reversals": self.reversals,
        }


def plan_quality(plan: Sequence[Rotation]) -> PlanQuality:
    """Measure a plan."""
    runs = sum(1 for i, r in enumerate(plan) if i == 0 or plan[i - 1].joint != r.joint)
    last_dir: dict[int, int] = {}
    reversals = 0
    for r in plan:
        s = r.direction.sign
        if r.joint in last_dir and last_dir[r.joint] != s:
            reversals += 1
        last_dir[r.joint] = s
    return PlanQuality(len(plan), runs, len({r.joint for r in plan}), reversals)
