"""A simulated episode run for the dashboard: paced to the wall clock, observed, steerable."""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import IO, Any

from planhrc.app.episode import attach_stills, build_episode
from planhrc.dashboard.bus import EventBus
from planhrc.dashboard.camera import CameraTap
from planhrc.dashboard.control import OperatorControls, take_all
from planhrc.execution.trace import goal_json
from planhrc.knowledge.base import KnowledgeBase
from planhrc.sim.episode import Episode, EpisodeSummary
from planhrc.sim.pacing import WallClockPacer
from planhrc.sim.scenario import Scenario
from planhrc.sim.world import World


@dataclass(frozen=True)
class LiveOptions:
    """Simulated seconds per wall second, live samples per second, whether the run goes on,
    and whether a physics run renders the storyboard's stills."""

    speed: float = 1.0
    tick_hz: float = 10.0
    keep_monitoring: bool = True
    stills: bool = True

    def __post_init__(self) -> None:
        if not self.speed > 0 or not self.tick_hz > 0:
            raise ValueError("speed and tick_hz must be positive")


class OperatorHand:
    """The page's hand on the simulated table, applied at each tick of the world's clock."""

    def __init__(self, session: LiveSession, wall: Callable[[], float] = time.monotonic) -> None:
        self.session = session
        self.wall = wall
        self._last_tick = -math.inf

    def act(self, world: World) -> None:
        """Record the operator's notes, apply their drags, and sample the pose for the viewers."""
        s = self.session
        for note in take_all(s.controls.notes):
            s.episode.trace.add({**note, "t": round(world.now(), 6)})
        for drag in take_all(s.controls.drags):
            world.rotate_joint(drag.joint, drag.degrees, actor="human (dashboard)")
        now = self.wall()
        if now - self._last_tick >= 1.0 / s.options.tick_hz:
            self._last_tick = now
            s.bus.tick(self.sample(world))

    def sample(self, world: World) -> dict[str, Any]:
        """The live tick: true pose, the motion in progress and its arms, help, pause, camera."""
        pose = world.pose
        activity = None
        a = world.activity
        if a is not None:
            hold, move = self._arms_of(a.ordinal)
            activity = {
                "ordinal": a.ordinal,
                "joint": a.command.rotation.joint,
                "held": a.command.held_link,
                "moving": a.command.moving_link,
                "hold_arm": hold,
                "move_arm": move,
                "progress": round(min(1.0, (world.now() - a.start) / a.duration), 3)
                if a.duration > 0
                else 1.0,
            }
        tap = self.session.camera
        return {
            "t": round(world.now(), 3),
            "angles": [round(v, 3) for v in pose.angles],
            "base": [round(v, 5) for v in pose.base],
            "activity": activity,
            "help": world.help_reason,
            "paused": self.session.controls.paused(),
            "camera": tap.count if tap is not None else None,
        }

    def _arms_of(self, ordinal: int) -> tuple[str | None, str]:
        """The arms motion ``ordinal`` took, as the robot recorded them when it began (both
        simulated robots keep ``arms_in_use``; duck-typed: the dashboard does not import the
        physics world, an optional extra)."""
        used = getattr(self.session.episode.monitor.robot, "arms_in_use", {})
        arms: tuple[str | None, str] = used.get(ordinal, (None, ""))
        return arms

    def pending(self, world: World) -> bool:
        """The page's hand keeps an episode open while the robot asks for help (a person at the
        page may give it), never otherwise."""
        return world.help_since is not None


class LiveSession:
    """One episode wired to an event bus, the operator's controls, a pacer and the camera tap."""

    def __init__(
        self,
        scenario: Scenario,
        knowledge: KnowledgeBase | None = None,
        knowledge_label: str | None = None,
        stream: IO[str] | None = None,
        options: LiveOptions | None = None,
    ) -> None:
        self.options = options or LiveOptions()
        # the goal reached does not end monitoring (docs/spec.md §5.6)
        if self.options.keep_monitoring:
            timing = dataclasses.replace(
                scenario.timing, settle_s=math.inf, time_limit_s=math.inf, max_decisions=2**62
            )
            scenario = dataclasses.replace(scenario, timing=timing)
        self.scenario = scenario
        self.bus = EventBus()
        self.controls = OperatorControls()
        self.camera: CameraTap | None = None
        self.pacer = WallClockPacer(self.options.speed)
        self.hand = OperatorHand(self)
        self.episode: Episode = build_episode(
            scenario,
            knowledge,
            stream=stream,
            extra_humans=(self.hand, self.pacer),
            knowledge_label=knowledge_label,
        )
        monitor = self.episode.monitor
        monitor.gate = self.controls
        if CameraTap.fits(monitor.perceiver):
            self.camera = CameraTap(monitor.perceiver)
            monitor.perceiver = self.camera
        for event in self.episode.trace.events:  # what build_episode recorded before the bus
            self.bus.publish(event)
        self.episode.trace.sinks.append(self.bus.record)
        self.summary: EpisodeSummary | None = None
        self.error: str | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def world(self) -> World:
        """The simulated table."""
        return self.episode.world

    def start(self) -> None:
        """Run the episode in its own thread."""
        self._thread = threading.Thread(target=self._run, name="planhrc-episode", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 10.0) -> None:
        """End the episode between two passes of the monitor and wait for it."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)

    @property
    def running(self) -> bool:
        """True while the episode's thread is alive."""
        return self._thread is not None and self._thread.is_alive()

    def _run(self) -> None:
        try:
            if self.scenario.world == "physics" and self.options.stills:
                # the storyboard's panels rendered as in `run`, here in the thread that steps
                # the world (the renderer's GL context is bound to it)
                attach_stills(self.episode)
            self.summary = self.episode.run(stop=self._between_passes)
            self.episode.trace.add({"event": "end", "reason": self.summary.end_reason})
        except Exception as exc:  # shown on the page and re-raised by wait(), never swallowed
            self.error = f"{type(exc).__name__}: {exc}"
            self.bus.publish({"event": "error", "reason": self.error})
            raise

    def _between_passes(self) -> bool:
        """Apply new goals between two passes of the monitor; True once asked to stop."""
        for goal in take_all(self.controls.goals):
            self.episode.monitor.set_goal(goal)
            self.world.set_goal(goal)
            self.episode.trace.add(
                {
                    "event": "goal",
                    "t": round(self.world.now(), 6),
                    "by": "operator",
                    **goal_json(goal),
                }
            )
        return self._stop.is_set()

    def wait(self, timeout: float | None = None) -> EpisodeSummary | None:
        """Wait for the episode to end (by itself or by ``stop``); its summary."""
        if self._thread is not None:
            self._thread.join(timeout)
        return self.summary
