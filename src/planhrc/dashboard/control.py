"""The operator's controls: pause, a new goal, a hand on the object; inputs checked, outcomes as values."""

from __future__ import annotations

import math
import queue
import threading
from dataclasses import dataclass
from typing import Any

from planhrc.errors import PlanhrcError
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Frame, Goal, split_values

#: The smallest turn of a joint a drag may ask for (degrees).
MIN_TURN_DEG = 0.01


@dataclass(frozen=True)
class Refusal:
    """A control request that changes nothing: the HTTP status and a message naming the problem."""

    message: str
    status: int = 400


@dataclass(frozen=True)
class Drag:
    """A human turn of joint jk by an angle (the links after it move), made from the page."""

    joint: int
    degrees: float

    def describe(self) -> str:
        """``turn j3 by +45 deg``."""
        return f"turn j{self.joint} by {self.degrees:+g} deg"


def parse_goal(obj: ArticulatedObject, body: Any) -> Goal | Refusal:
    """``{"goal": "0,0,90,*,45", "frame": "relative"}`` → a goal, by the CLI's own parsing."""
    if not isinstance(body, dict) or not isinstance(body.get("goal"), str):
        return Refusal('send {"goal": "A1,A2,...,An", "frame": "relative" or "absolute"}')
    frame = body.get("frame", "relative")
    if frame not in ("relative", "absolute"):
        return Refusal(f"frame {frame!r} is not relative or absolute")
    try:
        return Goal.from_angles(obj, Frame(frame), split_values(body["goal"]))
    except PlanhrcError as exc:
        return Refusal(f"goal {body['goal']!r}: {exc}")


def parse_drag(obj: ArticulatedObject, body: Any) -> Drag | Refusal:
    """``{"joint": 3, "degrees": 45}`` → a human turn of j3, checked against the object."""
    if not isinstance(body, dict):
        return Refusal('send {"joint": K, "degrees": D}')
    joint, degrees = body.get("joint"), body.get("degrees")
    if not isinstance(joint, int) or isinstance(joint, bool) or not 1 <= joint <= obj.n:
        return Refusal(f"joint {joint!r} is not one of j1..j{obj.n} (an integer)")
    if not isinstance(degrees, int | float) or isinstance(degrees, bool):
        return Refusal(f"degrees {degrees!r} is not a number")
    if not math.isfinite(degrees) or not MIN_TURN_DEG <= abs(degrees) <= 360:
        return Refusal(
            f"degrees {degrees!r} must be finite, within ±360 and at least {MIN_TURN_DEG}"
        )
    return Drag(joint, float(degrees))


class OperatorControls:
    """What the page asks for, held until the loop's own thread takes it (no cross-thread edits)."""

    # ``paused`` is read by the monitor between motions (its PauseGate); drags are applied by the
    # world at its next tick, so also during a motion; goals between two passes of the monitor.

    def __init__(self) -> None:
        self._paused = threading.Event()
        self.drags: queue.SimpleQueue[Drag] = queue.SimpleQueue()
        self.goals: queue.SimpleQueue[Goal] = queue.SimpleQueue()
        self.notes: queue.SimpleQueue[dict[str, Any]] = queue.SimpleQueue()

    def paused(self) -> bool:
        """True while the operator holds the robot (the monitor's PauseGate)."""
        return self._paused.is_set()

    def pause(self) -> bool:
        """Hold the robot after its current motion; False when it was already held."""
        if self._paused.is_set():
            return False
        self._paused.set()
        self.notes.put({"event": "operator", "what": "pause"})
        return True

    def resume(self) -> bool:
        """Let the robot go on; False when it was not held."""
        if not self._paused.is_set():
            return False
        self._paused.clear()
        self.notes.put({"event": "operator", "what": "resume"})
        return True


def take_all(q: queue.SimpleQueue[Any]) -> list[Any]:
    """Everything waiting in a queue, without blocking."""
    out = []
    while True:
        try:
            out.append(q.get_nowait())
        except queue.Empty:
            return out
