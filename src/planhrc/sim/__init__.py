"""The simulator: the table's true pose and clock, the human, the dual-arm robot, the simulated
perceiver, scenario files, episodes, soak runs and resuming a killed run."""

from __future__ import annotations

from typing import TYPE_CHECKING

from planhrc.lazy import lazy_getattr

if TYPE_CHECKING:
    from planhrc.sim.episode import Episode, EpisodeSummary
    from planhrc.sim.human import RandomOperator, ScriptedHuman
    from planhrc.sim.perceiver import SimulatedPerceiver
    from planhrc.sim.robot import SimulatedRobot
    from planhrc.sim.scenario import Scenario, load_scenario, parse_scenario
    from planhrc.sim.world import World, WorldEvent

#: Where each public name lives; imported on first use, so that importing one module of
#: the package does not load the others.
_HOME = {
    "Episode": "planhrc.sim.episode",
    "EpisodeSummary": "planhrc.sim.episode",
    "RandomOperator": "planhrc.sim.human",
    "ScriptedHuman": "planhrc.sim.human",
    "SimulatedPerceiver": "planhrc.sim.perceiver",
    "SimulatedRobot": "planhrc.sim.robot",
    "Scenario": "planhrc.sim.scenario",
    "load_scenario": "planhrc.sim.scenario",
    "parse_scenario": "planhrc.sim.scenario",
    "World": "planhrc.sim.world",
    "WorldEvent": "planhrc.sim.world",
}
__all__ = [
    "Episode",
    "EpisodeSummary",
    "RandomOperator",
    "Scenario",
    "ScriptedHuman",
    "SimulatedPerceiver",
    "SimulatedRobot",
    "World",
    "WorldEvent",
    "load_scenario",
    "parse_scenario",
]


__getattr__ = lazy_getattr(__name__, _HOME)
