"""Configurations followed step by step in O(1) per rotation: the simulator for long plans.

A rotation changes one or two relative angles (docs/spec.md §2.1), so following a plan by rebuilding
and re-validating a whole :class:`Configuration` per step costs links × steps. :class:`ChainState`
keeps the relative indices in a list and the absolute ones (prefix sums, eq. 3) in a Fenwick tree,
so a step costs O(log n) and a look-up of θa_k O(log n); :class:`ExpectedStates` is the sequence of
configurations along a plan (eq. 6–7) kept as checkpoints, linear in the plan's length.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import overload

from planhrc.errors import InvalidValueError
from planhrc.model.configuration import Configuration, Frame, require_group
from planhrc.model.step import MovingSide, Rotation


class ChainState:
    """A mutable relative configuration that one rotation at a time updates (the plan's cursor)."""

    def __init__(self, config: Configuration) -> None:
        self.object = config.object
        self._m = config.object.orientations.size
        self._rel = list(config.relative_indices())
        self._tree: list[int] | None = None  # Fenwick tree of θr, built on first absolute look-up

    def relative(self, k: int) -> int:
        """θr_k as an orientation index (k is 1-based)."""
        return self._rel[k - 1]

    def absolute(self, k: int) -> int:
        """θa_k as an orientation index: Σ_{i≤k} θr_i mod |O| (eq. 3; needs a uniform ring O)."""
        tree = self._tree if self._tree is not None else self._build()
        total, i = 0, k
        while i > 0:
            total += tree[i]
            i &= i - 1
        return total % self._m

    def _build(self) -> list[int]:
        require_group(self.object, "absolute angles")
        n = len(self._rel)
        tree = [0] * (n + 1)
        for i, r in enumerate(self._rel, start=1):
            tree[i] += r
            j = i + (i & -i)
            if j <= n:
                tree[j] += tree[i]
        self._tree = tree
        return tree

    def _set(self, k: int, value: int) -> None:
        old = self._rel[k - 1]
        self._rel[k - 1] = value
        tree = self._tree
        if tree is not None:
            delta, i, n = value - old, k, len(self._rel)
            while i <= n:
                tree[i] += delta
                i += i & -i

    def can_apply(self, rotation: Rotation) -> bool:
        """True when the rotation keeps every joint in its range."""
        return self._targets(rotation) is not None

    def apply(self, rotation: Rotation) -> None:
        """Perform one rotation; raises InvalidValueError if it leaves a joint's range."""
        targets = self._targets(rotation)
        if targets is None:
            raise InvalidValueError(f"{rotation.describe()} takes a joint past its limit")
        for k, value in targets:
            self._set(k, value)

    def room(self, rotation: Rotation) -> int | None:
        """How many times in a row the rotation fits in the joints' ranges (None: unbounded)."""
        k, s, obj = rotation.joint, rotation.direction.sign, self.object
        if not 1 <= k <= obj.n:
            return 0
        moved = [(k, s)] if rotation.moving is MovingSide.DOWNSTREAM else [(1, s), (k, -s)]
        best: int | None = None
        for j, d in moved:
            rng = obj.ranges[j - 1]
            if rng.circular:
                continue
            p = rng.position(self._rel[j - 1])
            fits = rng.size - 1 - p if d > 0 else p
            best = fits if best is None else min(best, fits)
        return best

    def apply_many(self, rotation: Rotation, count: int) -> None:
        """Perform the same rotation ``count`` times; raises if that leaves a joint's range."""
        room = self.room(rotation)
        if count < 0 or (room is not None and count > room):
            raise InvalidValueError(f"{count} x {rotation.describe()} takes a joint past its limit")
        k, s = rotation.joint, rotation.direction.sign
        moved = [(k, s)] if rotation.moving is MovingSide.DOWNSTREAM else [(1, s), (k, -s)]
        for j, d in moved:
            rng = self.object.ranges[j - 1]
            p = rng.position(self._rel[j - 1]) + d * count
            self._set(j, rng.positions[p % rng.size])

    def _targets(self, rotation: Rotation) -> list[tuple[int, int]] | None:
        k, s, obj = rotation.joint, rotation.direction.sign, self.object
        if not 1 <= k <= obj.n:
            return None
        if rotation.moving is MovingSide.DOWNSTREAM:
            nxt = obj.ranges[k - 1].step(self._rel[k - 1], s)
            return None if nxt is None else [(k, nxt)]
        base = obj.ranges[0].step(self._rel[0], s)
        nxt = obj.ranges[k - 1].step(self._rel[k - 1], -s)
        return None if base is None or nxt is None else [(1, base), (k, nxt)]

    def configuration(self, frame: Frame = Frame.RELATIVE) -> Configuration:
        """The current configuration as a validated value."""
        return Configuration(self.object, Frame.RELATIVE, tuple(self._rel)).to(frame)


class ExpectedStates(Sequence[Configuration]):
    """The configurations along a plan, the initial one first, built on demand from checkpoints.

    Every step is checked against the joint ranges once, at construction; a checkpoint of the
    relative indices every n steps keeps memory linear in the plan and any state O(n) away.
    """

    def __init__(self, initial: Configuration, plan: Sequence[Rotation]) -> None:
        self.initial = initial
        self.plan = tuple(plan)
        self._every = max(1, initial.object.n)
        cursor = ChainState(initial)
        self._checkpoints: list[tuple[int, ...]] = []
        for i, r in enumerate(self.plan):
            if i % self._every == 0:
                self._checkpoints.append(tuple(cursor._rel))
            try:
                cursor.apply(r)
            except InvalidValueError:
                raise InvalidValueError(
                    f"step {i + 1} ({r.describe()}) takes a joint past its limit"
                ) from None
        self._final = tuple(cursor._rel)

    def __len__(self) -> int:
        return len(self.plan) + 1

    @overload
    def __getitem__(self, index: int) -> Configuration: ...

    @overload
    def __getitem__(self, index: slice) -> Sequence[Configuration]: ...

    def __getitem__(self, index: int | slice) -> Configuration | Sequence[Configuration]:
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        i = index + len(self) if index < 0 else index
        if not 0 <= i < len(self):
            raise IndexError(f"state {index} of {len(self)}")
        return self._at(i)

    def _at(self, i: int) -> Configuration:
        if i == len(self.plan):
            rel: list[int] = list(self._final)
        else:
            c = i // self._every
            rel = list(self._checkpoints[c])
            for r in self.plan[c * self._every : i]:
                for k, d in r.relative_delta().items():
                    step = self.initial.object.ranges[k - 1].step(rel[k - 1], d)
                    assert step is not None  # checked at construction
                    rel[k - 1] = step
        config = Configuration(self.initial.object, Frame.RELATIVE, tuple(rel))
        return config.to(self.initial.frame)

    def __iter__(self) -> Iterator[Configuration]:
        cursor = ChainState(self.initial)
        yield self.initial
        for r in self.plan:
            cursor.apply(r)
            yield cursor.configuration(self.initial.frame)

    @property
    def final(self) -> Configuration:
        """The configuration the plan reaches."""
        return self[len(self.plan)]
