"""JSON documents carried in std_msgs/String where standard messages fall short (docs/ros.md).

The documents are the loop's one codec (``planhrc.execution.codec``), shared with the trace.
"""

from __future__ import annotations

from planhrc.execution.codec import (
    Document,
    behaviour_doc,
    behaviour_of,
    command_doc,
    command_of,
    configuration_doc,
    configuration_of,
    decision_doc,
    decision_of,
    dumps,
    fact_of,
    fact_text,
    goal_doc,
    goal_of,
    loads,
    outcome_doc,
    outcome_of,
    parse_goal,
    perception_doc,
    perception_of,
    rotation_doc,
    rotation_of,
    state_doc,
    state_of_doc,
)

__all__ = [
    "Document",
    "behaviour_doc",
    "behaviour_of",
    "command_doc",
    "command_of",
    "configuration_doc",
    "configuration_of",
    "decision_doc",
    "decision_of",
    "dumps",
    "fact_of",
    "fact_text",
    "goal_doc",
    "goal_of",
    "loads",
    "outcome_doc",
    "outcome_of",
    "parse_goal",
    "perception_doc",
    "perception_of",
    "rotation_doc",
    "rotation_of",
    "state_doc",
    "state_of_doc",
]
