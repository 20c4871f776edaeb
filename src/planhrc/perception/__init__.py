"""Perception: from camera images of fiducial markers to configurations that admit uncertainty."""

from __future__ import annotations

import importlib.util

__all__ = ["CAMERA_MIN_TOLERANCE_DEG", "CAMERA_MODULES", "camera_missing"]

#: The finest tolerance a camera reading can meet: its angle error on rendered frames is
#: 0.05–0.12° (docs/perception.md); with a finer one no reading would ever be certain.
CAMERA_MIN_TOLERANCE_DEG = 0.1

#: What the ``camera`` extra brings that reading images needs: OpenCV and numba (the kernels).
CAMERA_MODULES = ("cv2", "numba")


def camera_missing() -> str | None:
    """The first module of the ``camera`` extra that cannot be imported, or None (checked
    without importing anything: a process that only asks stays light)."""
    return next((m for m in CAMERA_MODULES if importlib.util.find_spec(m) is None), None)
