"""Where the physics world's engine and Baxter's model come from, and one line when they are not.

The Baxter and Rethink-gripper MJCF files and meshes are robosuite's (1.5.2), read from its
installed wheel without importing it: robosuite's Python code does not run on MuJoCo >= 3.10,
its assets load fine (docs/physics.md).
"""

from __future__ import annotations

import importlib
import importlib.metadata
from pathlib import Path

from planhrc.errors import UnsupportedError

#: What to install for the physics world.
INSTALL = "pip install 'planhrc[physics]' (mujoco, mink and robosuite's Baxter assets)"


def require_engine() -> None:
    """Raise one line naming what to install unless MuJoCo and mink import (a missing or a
    broken install alike)."""
    for module in ("mujoco", "mink"):
        try:
            importlib.import_module(module)
        except ImportError as exc:
            raise UnsupportedError(f"--world physics needs {module} ({exc}): {INSTALL}") from None


def robosuite_assets() -> Path:
    """robosuite's ``models/assets`` folder, found through its installed distribution."""
    try:
        dist = importlib.metadata.distribution("robosuite")
    except importlib.metadata.PackageNotFoundError:
        raise UnsupportedError(
            f"--world physics needs robosuite's Baxter assets: {INSTALL}; robosuite is "
            "installed with --no-deps and never imported"
        ) from None
    root = Path(str(dist.locate_file("robosuite/models/assets")))
    for part in ("robots/baxter/robot.xml", "grippers/rethink_gripper.xml"):
        if not (root / part).is_file():
            raise UnsupportedError(f"robosuite's assets lack {part} under {root}: {INSTALL}")
    return root


def baxter_xml() -> Path:
    """Baxter's MJCF (robosuite 1.5.2)."""
    return robosuite_assets() / "robots" / "baxter" / "robot.xml"


def gripper_xml() -> Path:
    """The Rethink electric gripper's MJCF."""
    return robosuite_assets() / "grippers" / "rethink_gripper.xml"
