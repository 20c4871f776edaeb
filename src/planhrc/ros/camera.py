"""The simulated cell's fixed overhead camera, shared by the world (renders) and perception (reads).

Both ends compute the same camera from the scenario, so the perception node knows the
table-to-image homography the way a calibrated fixed camera would. Needs OpenCV (camera extra).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from planhrc.errors import ExternalToolError
from planhrc.model.articulated import ArticulatedObject
from planhrc.perception import camera_missing

if TYPE_CHECKING:
    from planhrc.perception.render import Camera

#: Square frames keep the 2.5 cm markers near 30 px when the camera sees the whole reach.
SIZE = (1080, 1080)


def require_opencv() -> None:
    """Raise unless OpenCV can be imported."""
    missing = camera_missing()
    if missing is not None:
        raise ExternalToolError(
            f"--camera image needs OpenCV and numba ({missing} is missing): "
            "pip install 'planhrc[camera]' (or use --camera markers)"
        )


def overhead_camera(obj: ArticulatedObject, base: tuple[float, float]) -> Camera:
    """Straight down over the object's reach: a square of side 2L + 10 cm around its middle."""
    require_opencv()
    from planhrc.perception.render import Camera

    reach = sum(link.length for link in obj.links)
    centre = (base[0] + reach / 2, base[1])
    return Camera.overhead(centre=centre, width=2 * reach + 0.1, size=SIZE)


def object_base(obj: ArticulatedObject, base: tuple[float, float] | None) -> tuple[float, float]:
    """Where j1 lies: the scenario's base, else the object centred on the table (as ``planhrc run``)."""
    return base or (-sum(link.length for link in obj.links) / 2, 0.0)
