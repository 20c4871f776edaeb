"""Execution and monitoring: the cooperation loop of Figure 5, the robot contract, the trace and
the one JSON codec. The simulator is ``planhrc.sim``; the wiring of an episode ``planhrc.app``."""

from __future__ import annotations

from typing import TYPE_CHECKING

from planhrc.lazy import lazy_getattr

if TYPE_CHECKING:
    from planhrc.execution.codec import decision_doc, decision_of, perception_doc, perception_of
    from planhrc.execution.decision import Decision, DecisionKind
    from planhrc.execution.monitor import Monitor, MonitorSettings
    from planhrc.execution.robot import MotionCommand, MotionOutcome, MotionStatus, Robot
    from planhrc.execution.trace import Trace, decode_trace, read_trace

#: Where each public name lives; imported on first use, so that importing one module of
#: the package does not load the others.
_HOME = {
    "decision_doc": "planhrc.execution.codec",
    "decision_of": "planhrc.execution.codec",
    "perception_doc": "planhrc.execution.codec",
    "perception_of": "planhrc.execution.codec",
    "Decision": "planhrc.execution.decision",
    "DecisionKind": "planhrc.execution.decision",
    "Monitor": "planhrc.execution.monitor",
    "MonitorSettings": "planhrc.execution.monitor",
    "MotionCommand": "planhrc.execution.robot",
    "MotionOutcome": "planhrc.execution.robot",
    "MotionStatus": "planhrc.execution.robot",
    "Robot": "planhrc.execution.robot",
    "Trace": "planhrc.execution.trace",
    "decode_trace": "planhrc.execution.trace",
    "read_trace": "planhrc.execution.trace",
}
__all__ = [
    "Decision",
    "DecisionKind",
    "Monitor",
    "MonitorSettings",
    "MotionCommand",
    "MotionOutcome",
    "MotionStatus",
    "Robot",
    "Trace",
    "decision_doc",
    "decision_of",
    "decode_trace",
    "perception_doc",
    "perception_of",
    "read_trace",
]


__getattr__ = lazy_getattr(__name__, _HOME)
