"""What the page can watch and steer: a simulated live session (here) or a ROS 2 system (``ros``)."""

from __future__ import annotations

from typing import Any, Protocol

from planhrc.dashboard.bus import EventBus
from planhrc.dashboard.control import Refusal, parse_drag, parse_goal
from planhrc.dashboard.live import LiveSession


class Backend(Protocol):
    """A source of numbered events and the controls the page may use on it."""

    bus: EventBus
    simulation: bool

    def pause(self) -> bool | Refusal:
        """Hold the robot after its current motion; False if it was held already."""
        ...

    def resume(self) -> bool | Refusal:
        """Let the robot go on; False if it was not held."""
        ...

    def set_goal(self, body: Any) -> str | Refusal:
        """Check and queue a new goal; its text, or why not."""
        ...

    def drag(self, body: Any) -> str | Refusal:
        """Check and queue a human turn of a joint (simulation only); its text, or why not."""
        ...

    def camera_png(self) -> tuple[int, bytes] | None:
        """The latest camera frame with overlays, and its number."""
        ...


class LiveBackend:
    """The page's view of a ``LiveSession`` on the simulated table."""

    simulation = True

    def __init__(self, session: LiveSession) -> None:
        self.session = session
        self.bus = session.bus

    def pause(self) -> bool | Refusal:
        """Hold the robot after its current motion."""
        return self.session.controls.pause()

    def resume(self) -> bool | Refusal:
        """Let the robot go on."""
        return self.session.controls.resume()

    def set_goal(self, body: Any) -> str | Refusal:
        """Parse the goal as the CLI does; it enters between two passes of the monitor."""
        goal = parse_goal(self.session.scenario.task.object, body)
        if isinstance(goal, Refusal):
            return goal
        self.session.controls.goals.put(goal)
        return goal.describe()

    def drag(self, body: Any) -> str | Refusal:
        """A human turn of a joint, applied at the world's next tick."""
        drag = parse_drag(self.session.scenario.task.object, body)
        if isinstance(drag, Refusal):
            return drag
        self.session.controls.drags.put(drag)
        return drag.describe()

    def camera_png(self) -> tuple[int, bytes] | None:
        """The camera tap's latest frame, when the run perceives through the camera."""
        return None if self.session.camera is None else self.session.camera.png()
