"""The physics cell's cameras: MuJoCo's offscreen rendering, the exact table-to-image homography
of a mounted camera, and the head camera as a frame source for perception.

Why not ``mujoco.Renderer``: it takes its OpenGL backend from ``MUJOCO_GL`` as read when
``mujoco`` is first imported, so a library cannot choose EGL or OSMesa after that without
setting the variable for the whole process beforehand (robosuite does, at import). Here the
backend is chosen when the first camera is made: ``MUJOCO_GL`` if the user set it, else EGL,
else OSMesa; the rest is MuJoCo's own scene update, render and read-back calls.
"""

from __future__ import annotations

import contextlib
import gc
import importlib
import os
import sys
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt

from planhrc.errors import UnsupportedError
from planhrc.perception.convention import Homography
from planhrc.perception.render import NO_DEGRADATION, Imaging, degrade
from planhrc.perception.sources import Frame
from planhrc.sim.physics.cell import CameraMount
from planhrc.sim.physics.engine import Engine
from planhrc.sim.physics.scene import GROUP_SCENE

Image = npt.NDArray[np.uint8]

#: What to install when no OpenGL backend can be made (Debian's package names).
GL_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri (EGL), or libosmesa6 (OSMesa)"
_BACKENDS = {"egl": "mujoco.egl", "osmesa": "mujoco.osmesa"}


def gl_context(width: int, height: int) -> Any:
    """An offscreen OpenGL context: ``MUJOCO_GL``'s backend, else EGL, else OSMesa."""
    asked = os.environ.get("MUJOCO_GL", "").strip().lower()
    names = [asked] if asked in _BACKENDS else list(_BACKENDS)
    errors = []
    # A context that fails half-made fails again in its __del__ (mujoco's OSMesa one reads an
    # attribute never set): silence that, or the one-line error comes with a traceback.
    hook = sys.unraisablehook
    sys.unraisablehook = lambda _: None
    try:
        for name in names:
            try:
                module = importlib.import_module(_BACKENDS[name])
                ctx = module.GLContext(width, height)
                ctx.make_current()
                return ctx
            except Exception as exc:  # a missing library shows here as any of several errors
                text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                errors.append(f"{name}: {text}")
        gc.collect()
    finally:
        sys.unraisablehook = hook
    raise UnsupportedError(
        f"--world physics cannot render: no OpenGL backend ({'; '.join(errors)}); "
        f"install {GL_PACKAGES}"
    )


def require_gl() -> None:
    """Raise one line naming what to install unless an offscreen OpenGL context can be made.
    The context is freed at once: one is bound to the thread that makes it, and the renderer
    makes its own in the thread that renders (the world's)."""
    gl_context(16, 16).free()


class Renderer:
    """Renders the cell's cameras offscreen, made on first use; ``close`` frees the context."""

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        m = engine.model
        self.width, self.height = int(m.vis.global_.offwidth), int(m.vis.global_.offheight)
        self._ctx: Any = None
        self._scene: Any = None
        self._mjr: Any = None
        self.option = mujoco.MjvOption()
        self.option.geomgroup[:] = 0
        self.option.geomgroup[1] = 1  # robosuite's visual meshes
        self.option.geomgroup[GROUP_SCENE] = 1  # the table, links, markers, hands
        self.option.sitegroup[:] = 0
        self.frames = 0

    def _open(self) -> None:
        m = self.engine.model
        self._ctx = gl_context(self.width, self.height)
        self._scene = mujoco.MjvScene(m, maxgeom=4000)
        self._mjr = mujoco.MjrContext(m, mujoco.mjtFontScale.mjFONTSCALE_100.value)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._mjr)

    def render(self, mount: CameraMount) -> Image:
        """An RGB image (rows top to bottom) from a mounted camera, as the state is now."""
        if self._ctx is None:
            self._open()
        self._ctx.make_current()
        m, d = self.engine.model, self.engine.data
        w, h = mount.size
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        cam.fixedcamid = m.camera(mount.name).id
        mujoco.mjv_updateScene(
            m, d, self.option, None, cam, mujoco.mjtCatBit.mjCAT_ALL.value, self._scene
        )
        rect = mujoco.MjrRect(0, 0, w, h)
        mujoco.mjr_render(rect, self._scene, self._mjr)
        out = np.empty((h, w, 3), dtype=np.uint8)
        mujoco.mjr_readPixels(out, None, rect, self._mjr)
        self.frames += 1
        return np.ascontiguousarray(np.flipud(out))

    def close(self) -> None:
        """Free the GL context (OSMesa errors at exit otherwise), its own made current first:
        MuJoCo frees a render context's textures and buffers in whichever GL context is current,
        and freed in another renderer's (a soak's next episode) it took that one's marker
        textures, every marker then unseen."""
        if self._ctx is None:
            return
        try:
            self._ctx.make_current()
            own = True
        except Exception:  # current in another thread (a live session's world thread): freed
            own = False  # from here, the textures would be whichever context's is current here
        if own:
            self._mjr.free()
        self._ctx.free()
        self._ctx = self._mjr = self._scene = None

    def __del__(self) -> None:
        # the same when dropped unclosed (an episode the soak let go): never in another's context
        with contextlib.suppress(Exception):
            self.close()


def homography(engine: Engine, mount: CameraMount, height: float) -> Homography:
    """The exact map from table points (x, y) at ``height`` above the floor to image pixels
    (OpenCV's convention: a pixel's centre at integer coordinates)."""
    d = engine.data
    cid = engine.model.camera(mount.name).id
    r = d.cam_xmat[cid].reshape(3, 3)
    c = d.cam_xpos[cid]
    w, h = mount.size
    f = mount.focal_px
    cx, cy = w / 2 - 0.5, h / 2 - 0.5
    # table (X, Y, 1) -> camera (x, y, z): columns X, Y, and the plane's origin
    a = np.column_stack([r.T[:, 0], r.T[:, 1], r.T @ (np.array([0.0, 0.0, height]) - c)])
    m = np.array([[f, 0.0, -cx], [0.0, -f, -cy], [0.0, 0.0, -1.0]])
    return Homography.of(m @ a)


def marker_homography(engine: Engine, mount: CameraMount) -> Homography:
    """The homography of the plane of the markers on the links' tops, as perception reads a
    mounted camera's frames with it; needs the compiled cell, no renderer (a process that only
    reads the frames computes it from the cell rebuilt from the scenario)."""
    top = engine.cell.table_height + engine.physics.thickness + 0.0004
    mujoco.mj_forward(engine.model, engine.data)
    return homography(engine, mount, top)


class PhysicsFrames:
    """The head camera as perception's frame source: the rendered image (BGR, with the camera's
    sensor noise) and the homography of the plane of the markers on the links."""

    def __init__(
        self,
        renderer: Renderer,
        mount: CameraMount,
        imaging: Imaging = NO_DEGRADATION,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.renderer = renderer
        self.mount = mount
        self.imaging = imaging
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.homography = marker_homography(renderer.engine, mount)
        # the last frame, as perception's other sources keep it (the dashboard's tap reads it)
        self.last: Frame | None = None
        self.render_s = 0.0

    def grab(self) -> Frame:
        """The camera's view now."""
        import time

        t0 = time.perf_counter()
        try:
            rgb = self.renderer.render(self.mount)
            bgr = np.ascontiguousarray(rgb[:, :, ::-1])
            self.last = Frame(degrade(bgr, self.imaging, self.rng), self.homography)
            return self.last
        finally:
            self.render_s += time.perf_counter() - t0
