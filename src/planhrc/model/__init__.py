"""The model: orientations, links and joints, configurations, rotations (docs/spec.md §1, §2)."""

from planhrc.model.articulated import ArticulatedObject, Link
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.orientations import JointLimits, JointRange, OrientationSet
from planhrc.model.rotation import Direction, MotionModel, MovingSide, Rotation

__all__ = [
    "ArticulatedObject",
    "Configuration",
    "Direction",
    "Frame",
    "Goal",
    "JointLimits",
    "JointRange",
    "Link",
    "MotionModel",
    "MovingSide",
    "OrientationSet",
    "Rotation",
]
