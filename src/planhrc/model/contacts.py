"""Which contact tests to use: the pure-Python ones for a small check, numpy's for a large one.

:class:`planhrc.model.geometry.Feasibility` (numpy, vectorised over every pair of links) and
:class:`planhrc.model.scalar.ScalarFeasibility` (the same tests, pair by pair in pure Python) give
the same verdicts. Numpy pays for itself only on large objects or many motions: importing it costs
more (100–150 ms on the reference host) than checking a 20-link plan of 20 steps in pure Python,
and for a handful of links its per-call overhead exceeds the scalar loops. This module is the one
place that chooses, from the size of the work (links × states or motions to check).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Protocol

from planhrc.model.articulated import ArticulatedObject
from planhrc.model.physical import Contact, Geometry

#: Largest links × (motions + 1) checked in pure Python while numpy is not loaded yet: below it
#: the scalar check costs less than numpy's import plus its check (benchmarks/contact_kernels.py:
#: they cross near 40,000 for a zigzag, whose scalar cost grows fastest, and 100,000 folded tight).
SCALAR_WORK_COLD = 30_000
#: The same once numpy is loaded (its import already paid): per call they cross near 18,000
#: (a zigzag of 135 links) and 90,000 (folded tight).
SCALAR_WORK_WARM = 12_000


class ContactTests(Protocol):
    """The state and motion tests of one object in one geometry (either implementation)."""

    @property
    def object(self) -> ArticulatedObject:
        """The object tested."""
        ...

    @property
    def geometry(self) -> Geometry:
        """Its geometry."""
        ...

    @property
    def fold_limits(self) -> tuple[float, ...]:
        """Per joint j1..jn, the largest |θr_k| (degrees) a state may have (inf: no fold)."""
        ...

    def state_contact(self, angles_deg: Sequence[float], base: Sequence[float]) -> Contact | None:
        """The first contact of the state, or None."""
        ...

    def motion_contact(
        self,
        angles_deg: Sequence[float],
        base: Sequence[float],
        joint: int,
        degrees: float,
        upstream: bool = False,
        check_start: bool = True,
    ) -> Contact | None:
        """The first contact while turning one side of ``joint`` by ``degrees``, or None."""
        ...


def contact_tests(obj: ArticulatedObject, geometry: Geometry | None, motions: int) -> ContactTests:
    """The contact tests for checking a state and ``motions`` motions of ``obj``: pure Python when
    that is cheaper than numpy (its import included when it is not loaded yet), else numpy's."""
    work = obj.n * (motions + 1)
    if work <= (SCALAR_WORK_WARM if "numpy" in sys.modules else SCALAR_WORK_COLD):
        from planhrc.model.scalar import ScalarFeasibility

        return ScalarFeasibility(obj, geometry)
    from planhrc.model.geometry import Feasibility

    return Feasibility(obj, geometry)
