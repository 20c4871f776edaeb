"""Ground plan steps and the expected states se_1..se_(N+1) they produce (eq. 6–7, 26)."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

from planhrc.errors import InvalidValueError
from planhrc.knowledge.state import Fact, State


@dataclass(frozen=True)
class GroundCondition:
    """A conditional effect of a ground step: forall variables over pre_a, eff−a, eff+a (eq. 5)."""

    forall: tuple[str, ...]
    when: tuple[Fact, ...]
    when_not: tuple[Fact, ...]
    eff_neg: tuple[Fact, ...]
    eff_pos: tuple[Fact, ...]


@dataclass(frozen=True)
class GroundStep:
    """One action of a plan as the ontology stores it: pre, eff−, eff+ and condEff (eq. 4–5)."""

    action: str
    args: tuple[str, ...]
    pre: State
    pre_not: State
    eff_neg: State
    eff_pos: State
    conditions: tuple[GroundCondition, ...] = ()

    def __str__(self) -> str:
        return "(" + " ".join((self.action, *self.args)) + ")"


def _holds_not(fact: Fact, world: State) -> bool:
    if fact[0] == "=":
        return fact[1] != fact[2]
    return fact not in world


def _bind(atom: Fact, binding: dict[str, str]) -> Fact:
    return tuple(binding.get(t, t) for t in atom)


def _matches(
    atoms: Sequence[Fact], world: dict[tuple[str, int], list[Fact]], binding: dict[str, str]
) -> Iterator[dict[str, str]]:
    """Every extension of a binding under which all atoms are facts of the world."""
    if not atoms:
        yield binding
        return
    first, rest = atoms[0], atoms[1:]
    for fact in world.get((first[0], len(first)), ()):
        extended = dict(binding)
        for t, v in zip(first[1:], fact[1:], strict=True):
            t = extended.get(t, t)
            if t.startswith("?"):
                extended[t] = v
            elif t != v:
                break
        else:
            yield from _matches(rest, world, extended)


def _index(world: State) -> dict[tuple[str, int], list[Fact]]:
    out: dict[tuple[str, int], list[Fact]] = {}
    for f in sorted(world):
        out.setdefault((f[0], len(f)), []).append(f)
    return out


def successor(state: State, static: State, step: GroundStep) -> State:
    """se_(j+1) = se_j \\ (eff− ∪ C−(pre_a)) ∪ (eff+ ∪ C+(pre_a)) (eq. 6, and eq. 7 with condEff)."""
    world = state | static
    missing = [f for f in step.pre if f not in world]
    missing += [f for f in step.pre_not if not _holds_not(f, world)]
    if missing:
        raise InvalidValueError(
            f"{step} is not applicable: " + ", ".join(" ".join(f) for f in sorted(missing))
        )
    neg, pos = set(step.eff_neg), set(step.eff_pos)
    index = _index(world)
    for cond in step.conditions:
        for b in _matches(cond.when, index, {}):
            unbound = [v for v in cond.forall if v not in b]
            if unbound:
                raise InvalidValueError(f"{step}: forall variables {unbound} are not constrained")
            if all(_holds_not(_bind(f, b), world) for f in cond.when_not):
                neg |= {_bind(f, b) for f in cond.eff_neg}
                pos |= {_bind(f, b) for f in cond.eff_pos}
    return frozenset((state - neg) | pos)


def expected_from_steps(
    initial: State, static: State, steps: Sequence[GroundStep]
) -> tuple[State, ...]:
    """se_1 = s_c, se_(j+1) from se_j and a_j (eq. 26)."""
    states = [initial]
    for step in steps:
        states.append(successor(states[-1], static, step))
    return tuple(states)
