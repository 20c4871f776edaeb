"""Compiled inner loops of marker reading (numba): the edge fit and the code check.

Why compiled: a followed frame of a 20-link cable samples 40,000 edge-profile points and 8,400
cell points; in numpy the profile analysis (gradient, its peak, the centroid around it, the
robust threshold, the line fits and their intersections) and the code check were some 80 calls
over short rows, most of their cost per call. Here each is one loop per marker: a window of the
marker's pixels is made grey once (``cv2.cvtColor(BGR2GRAY)``'s own fixed-point weights, checked
against it by the tests over every colour), and every sample is the bilinear interpolation
``cv2.remap`` reads (edge pixels replicated) on exact coordinates (remap rounds them to 1/32 px);
no grey copy of the frame and no profile array is made (a frame that is not C-contiguous is
copied once, as it is).

The kernels are plain Python that numba compiles: until ``warm()`` is called they run as
Python (the same code, slower per marker but without numba's import and cache load, about 1.3 s
of a process: one image from the command line is read this way); ``warm()`` compiles them once
per machine and caches them on disk beside this file (numba's ``cache=True``; its user-wide cache
directory when this one is read-only; no cache at all, and a compilation in every process, when
neither is writable), or loads them from that cache. The wrappers (``fit``, ``codes``,
``sample``) pass them one set of argument types only (C-contiguous, read-only), the one
``warm()`` compiles, so that no decision of a loop that warmed them pays for a compilation; they
give numpy's float semantics either way (a division by zero gives inf or NaN, never raises).
"""

from __future__ import annotations

import functools
import math
import sys
import threading
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numpy as np
import numpy.typing as npt

F = TypeVar("F", bound=Callable[..., Any])
FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

#: points per edge, profile samples on each edge's normal, half-width (px) of the centroid window
SAMPLES_ALONG = 20
SAMPLES_ACROSS = 25
WINDOW_PX = 1.5

#: The kernels by name, with their numba options, in the order they are defined (callees first).
_KERNELS: list[tuple[str, dict[str, Any]]] = []
_LOADING = threading.Lock()


def _compiled(fn: F) -> F:
    """A kernel: Python until ``warm()`` compiles it (see ``_load``)."""
    _KERNELS.append((fn.__name__, {}))
    return fn


def _inlined(fn: F) -> F:
    """A small kernel, inlined where it is called once compiled (a call per sample costs more
    than the sample: the image and window arrays are passed by value)."""
    _KERNELS.append((fn.__name__, {"inline": "always"}))
    return fn


def _njit(numba: Any, fn: F, **options: Any) -> F:
    """``numba.njit`` releasing the GIL, with numpy's float semantics (a division by zero gives
    inf or NaN, never raises), cached on disk when there is a writable place for the cache
    (else compiled in every process), typed for mypy as the function itself."""
    try:
        return cast(F, numba.njit(cache=True, nogil=True, error_model="numpy", **options)(fn))
    except RuntimeError:  # "cannot cache function ...: no locator available" (read-only)
        return cast(F, numba.njit(cache=False, nogil=True, error_model="numpy", **options)(fn))


def _load() -> None:
    """Replace every kernel of this module by its compiled version (numba is imported here
    only): a compiled kernel calls the compiled kernels it names, and the wrappers call the
    compiled ones from now on (the first call of each compiles it or loads it from the cache)."""
    with _LOADING:
        if loaded():
            return
        import numba

        space = globals()
        for name, options in _KERNELS:
            space[name] = _njit(numba, space[name], **options)


def loaded() -> bool:
    """True once the compiled kernels replaced the Python ones (``warm``)."""
    return hasattr(globals()[_KERNELS[-1][0]], "py_func")


@_inlined
def _mix(
    top_left: float, top_right: float, bottom_left: float, bottom_right: float, fx: float, fy: float
) -> float:
    """Bilinear interpolation of four neighbouring pixels at fractions (fx, fy) (every sampler
    here uses this one formula)."""
    top = top_left * (1.0 - fx) + top_right * fx
    bottom = bottom_left * (1.0 - fx) + bottom_right * fx
    return float(top * (1.0 - fy) + bottom * fy)


@_compiled
def _rint(x: float) -> float:
    """``np.round`` of one value: half to even."""
    f = math.floor(x)
    d = x - f
    if d > 0.5 or (d == 0.5 and f % 2.0 == 1.0):
        return f + 1.0
    return f


#: ``cv2.cvtColor(COLOR_BGR2GRAY)``'s fixed-point weights of B, G, R (sum 2**15) and rounding
GREY_B, GREY_G, GREY_R, GREY_SHIFT = 3735, 19235, 9798, 15


@_inlined
def _grey(image: Any, y: int, x: int) -> float:
    """The grey level of one pixel of an H×W×C image (C = 3: BGR made grey as OpenCV does)."""
    if image.shape[2] == 1:
        return float(image[y, x, 0])
    b, g, r = int(image[y, x, 0]), int(image[y, x, 1]), int(image[y, x, 2])
    rounding = 1 << (GREY_SHIFT - 1)
    return float((b * GREY_B + g * GREY_G + r * GREY_R + rounding) >> GREY_SHIFT)


@_inlined
def _locate(image: Any, x: float, y: float) -> tuple[int, int, float, float]:
    """The pixel at or left of and above (x, y), clamped into the image (edge pixels replicated),
    and the fractions past it: (ix, iy, fx, fy). (x, y) must not be NaN."""
    x = min(max(x, 0.0), image.shape[1] - 1.0)
    y = min(max(y, 0.0), image.shape[0] - 1.0)
    ix, iy = math.floor(x), math.floor(y)
    return ix, iy, x - ix, y - iy


@_inlined
def _from_image(image: Any, ix: int, iy: int, fx: float, fy: float) -> float:
    """``_mix`` of the grey levels of pixel (ix, iy) and its right and lower neighbours (the edge
    pixel again past the last column or row)."""
    ix1, iy1 = min(ix + 1, image.shape[1] - 1), min(iy + 1, image.shape[0] - 1)
    a, b = _grey(image, iy, ix), _grey(image, iy, ix1)
    return _mix(a, b, _grey(image, iy1, ix), _grey(image, iy1, ix1), fx, fy)


@_compiled
def _bilinear(image: Any, x: float, y: float) -> float:
    """The grey level at (x, y) of an H×W×C image, bilinear, edge pixels replicated (what
    ``cv2.remap(..., INTER_LINEAR, borderMode=BORDER_REPLICATE)`` reads); a NaN point reads 0
    (it has no pixel: converting NaN to an index is undefined)."""
    if x != x or y != y:
        return 0.0
    ix, iy, fx, fy = _locate(image, x, y)
    return _from_image(image, ix, iy, fx, fy)


@_compiled
def _fill(image: Any, window: Any, lo_x: float, lo_y: float, hi_x: float, hi_y: float) -> Any:
    """The grey levels of the image's pixels in [lo, hi] (clipped to the image) into the
    ``window`` buffer (grown when too small): returns (buffer, x0, y0, width, height)."""
    rows, cols = image.shape[0], image.shape[1]
    x0 = min(max(math.floor(lo_x), 0), cols - 1)
    y0 = min(max(math.floor(lo_y), 0), rows - 1)
    x1 = min(max(math.floor(hi_x) + 2, x0 + 1), cols)
    y1 = min(max(math.floor(hi_y) + 2, y0 + 1), rows)
    w, h = x1 - x0, y1 - y0
    if window.shape[0] < h or window.shape[1] < w:
        window = np.empty((max(h, window.shape[0]), max(w, window.shape[1])), np.float32)
    for y in range(h):
        for x in range(w):
            window[y, x] = _grey(image, y0 + y, x0 + x)
    return window, x0, y0, w, h


@_inlined
def _read(image: Any, window: Any, x0: int, y0: int, w: int, h: int, x: float, y: float) -> float:
    """``_bilinear`` at (x, y), from the ``window`` filled by ``_fill`` when the four pixels
    are in it (else from the image: the same value; NaN reads 0)."""
    if x != x or y != y:
        return 0.0
    ix, iy, fx, fy = _locate(image, x, y)
    lx, ly = ix - x0, iy - y0
    if lx < 0 or ly < 0 or lx + 1 >= w or ly + 1 >= h:
        return _from_image(image, ix, iy, fx, fy)
    a, b = window[ly, lx], window[ly, lx + 1]
    return _mix(a, b, window[ly + 1, lx], window[ly + 1, lx + 1], fx, fy)


@_compiled
def _sample_points(image: Any, xs: Any, ys: Any) -> Any:
    """``_bilinear`` at N points."""
    out = np.empty(xs.shape[0])
    for i in range(xs.shape[0]):
        out[i] = _bilinear(image, xs[i], ys[i])
    return out


@_compiled
def fit_edges(image: Any, quads: Any, cells: int) -> tuple[Any, Any]:
    """``corners.fit_corners`` for M markers of one H×W×C image: the fitted TL, TR, BR, BL
    corners (M×4×2) and whether each fit succeeded (M)."""
    m = quads.shape[0]
    out = np.empty((m, 4, 2))
    ok = np.zeros(m, dtype=np.bool_)
    n_across, n_along = SAMPLES_ACROSS, SAMPLES_ALONG
    profile = np.empty(n_across)
    grad = np.empty(n_across - 1)
    ex = np.empty((4, n_along))
    ey = np.empty((4, n_along))
    strength = np.empty((4, n_along))
    ordered = np.empty(n_along)
    cx, cy, dx, dy = np.empty(4), np.empty(4), np.empty(4), np.empty(4)
    window = np.empty((64, 64), np.float32)
    for k in range(m):
        q = quads[k]
        mx = (q[0, 0] + q[1, 0] + q[2, 0] + q[3, 0]) / 4.0
        my = (q[0, 1] + q[1, 1] + q[2, 1] + q[3, 1]) / 4.0
        perimeter = 0.0
        for e in range(4):
            j = (e + 1) % 4
            perimeter += math.hypot(q[j, 0] - q[e, 0], q[j, 1] - q[e, 1])
        cell = perimeter / 4.0 / cells
        if not (math.isfinite(mx) and math.isfinite(my) and cell < 1e6):  # no region: failed
            out[k] = q
            continue
        reach = max(1.0, 0.7 * cell)
        step = 2.0 * reach / (n_across - 1)
        half = int(max(1.0, _rint(WINDOW_PX / step)))
        # the marker's pixels made grey once: every profile point is within reach of its quad
        grow = reach + 1.0
        window, wx, wy, ww, wh = _fill(
            image,
            window,
            min(q[0, 0], q[1, 0], q[2, 0], q[3, 0]) - grow,
            min(q[0, 1], q[1, 1], q[2, 1], q[3, 1]) - grow,
            max(q[0, 0], q[1, 0], q[2, 0], q[3, 0]) + grow,
            max(q[0, 1], q[1, 1], q[2, 1], q[3, 1]) + grow,
        )
        for e in range(4):
            j = (e + 1) % 4
            ax, ay = q[e, 0], q[e, 1]
            vx, vy = q[j, 0] - ax, q[j, 1] - ay
            side = max(math.hypot(vx, vy), 1e-9)
            nx, ny = -vy / side, vx / side  # the edge's normal, pointing out of the marker
            if nx * ((ax + q[j, 0]) / 2.0 - mx) + ny * ((ay + q[j, 1]) / 2.0 - my) < 0.0:
                nx, ny = -nx, -ny
            for t in range(n_along):
                along = 0.12 + 0.76 * t / (n_along - 1)
                bx, by = ax + along * vx, ay + along * vy
                # the profile from -reach to +reach on the normal; its gradient's peak
                u0, v0 = bx - reach * nx, by - reach * ny
                du, dv = 2.0 * reach * nx / (n_across - 1), 2.0 * reach * ny / (n_across - 1)
                u1, v1 = u0 + (n_across - 1) * du, v0 + (n_across - 1) * dv
                inside = (
                    min(u0, u1) >= wx
                    and min(v0, v1) >= wy
                    and max(u0, u1) < wx + ww - 1
                    and max(v0, v1) < wy + wh - 1
                )
                if inside:  # the whole profile in the window: no clamping, no fallback
                    for s in range(n_across):
                        lu, lv = u0 + s * du - wx, v0 + s * dv - wy
                        ix, iy = int(lu), int(lv)
                        fx, fy = lu - ix, lv - iy
                        a, b = window[iy, ix], window[iy, ix + 1]
                        c, d = window[iy + 1, ix], window[iy + 1, ix + 1]
                        profile[s] = _mix(a, b, c, d, fx, fy)
                else:
                    for s in range(n_across):
                        profile[s] = _read(image, window, wx, wy, ww, wh, u0 + s * du, v0 + s * dv)
                peak = 0
                for s in range(n_across - 1):
                    grad[s] = profile[s + 1] - profile[s]
                    if grad[s] > grad[peak]:
                        peak = s
                # the centroid of the rising gradient within ``half`` samples of the peak
                num = den = 0.0
                for s in range(max(0, peak - half), min(n_across - 1, peak + half + 1)):
                    if grad[s] > 0.0:
                        num += grad[s] * s
                        den += grad[s]
                dist = -reach + (num / max(den, 1e-6) + 0.5) * step
                ex[e, t], ey[e, t] = bx + dist * nx, by + dist * ny
                strength[e, t] = grad[peak]
        fitted = True
        for e in range(4):
            # a total-least-squares line through the edge's strong points
            ordered[:] = strength[e]
            ordered.sort()
            median = (ordered[n_along // 2 - 1] + ordered[n_along // 2]) / 2.0
            floor = 0.25 * max(median, 1.0)
            count, sx, sy = 0, 0.0, 0.0
            for t in range(n_along):
                if strength[e, t] > floor:
                    count += 1
                    sx += ex[e, t]
                    sy += ey[e, t]
            if count < 4:
                fitted = False
            mean_x, mean_y = sx / max(count, 1), sy / max(count, 1)
            sxx = syy = sxy = 0.0
            for t in range(n_along):
                if strength[e, t] > floor:
                    rx, ry = ex[e, t] - mean_x, ey[e, t] - mean_y
                    sxx += rx * rx
                    syy += ry * ry
                    sxy += rx * ry
            theta = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
            cx[e], cy[e], dx[e], dy[e] = mean_x, mean_y, math.cos(theta), math.sin(theta)
        limit = max(2.0, cell)
        for e in range(4):
            p = (e + 3) % 4  # corner e is where edge e-1 meets edge e
            det = dx[p] * -dy[e] + dx[e] * dy[p]
            if abs(det) < 1e-9:
                out[k, e, 0] = out[k, e, 1] = np.nan
                fitted = False
                continue
            t_p = ((cx[e] - cx[p]) * -dy[e] + dx[e] * (cy[e] - cy[p])) / det
            out[k, e, 0], out[k, e, 1] = cx[p] + t_p * dx[p], cy[p] + t_p * dy[p]
            if not (abs(out[k, e, 0] - q[e, 0]) <= limit and abs(out[k, e, 1] - q[e, 1]) <= limit):
                fitted = False
        ok[k] = fitted
    return out, ok


@_compiled
def read_codes(
    image: Any, quads: Any, codes: Any, unit: Any, spots: int, min_contrast: float
) -> Any:
    """``tracking._code_matches`` for M quads of one H×W×C image: whether each
    reads as its code (M×C×C, True = white) with a clear contrast. ``unit``: where the cells are
    read in the unit square (``spots``×``spots`` per cell, row by row, then the ring of the white
    margin; P×2); a quad is first mapped from the unit square by the square-to-quad closed form."""
    m, cells = quads.shape[0], codes.shape[1]
    grid_points = (spots * cells) ** 2
    ring = unit.shape[0] - grid_points
    matches = np.zeros(m, dtype=np.bool_)
    grid = np.empty((cells, cells))
    margin = np.empty(ring)
    xs, ys = np.empty(unit.shape[0]), np.empty(unit.shape[0])
    window = np.empty((64, 64), np.float32)
    for k in range(m):
        q = quads[k]
        x, y = q[:, 0], q[:, 1]
        area = 0.0
        finite = True
        for i in range(4):
            j = (i + 1) % 4
            area += x[i] * y[j] - x[j] * y[i]
            finite = finite and math.isfinite(x[i]) and math.isfinite(y[i])
        if not finite or 0.5 * abs(area) <= 16.0:  # at least 4×4 px
            continue
        dx1, dx2, dx3 = x[1] - x[2], x[3] - x[2], x[0] - x[1] + x[2] - x[3]
        dy1, dy2, dy3 = y[1] - y[2], y[3] - y[2], y[0] - y[1] + y[2] - y[3]
        den = dx1 * dy2 - dx2 * dy1
        if den == 0.0:
            continue
        g = (dx3 * dy2 - dx2 * dy3) / den
        hh = (dx1 * dy3 - dx3 * dy1) / den
        a11, a12, a13 = x[1] - x[0] + g * x[1], x[3] - x[0] + hh * x[3], x[0]
        a21, a22, a23 = y[1] - y[0] + g * y[1], y[3] - y[0] + hh * y[3], y[0]
        grid[:, :] = 0.0
        seen = True  # every point in front of the horizon (z > 0): else no view of a square
        for p in range(unit.shape[0]):
            uu, vv = unit[p, 0], unit[p, 1]
            z = g * uu + hh * vv + 1.0
            seen = seen and z > 0.0
            xs[p] = (a11 * uu + a12 * vv + a13) / z
            ys[p] = (a21 * uu + a22 * vv + a23) / z
        if not seen:
            continue
        window, wx, wy, ww, wh = _fill(image, window, xs.min(), ys.min(), xs.max(), ys.max())
        p = 0
        for r in range(spots * cells):  # the cells' spots, row by row (no division per point)
            i = r // spots
            for j in range(cells):
                for _ in range(spots):
                    grid[i, j] += _read(image, window, wx, wy, ww, wh, xs[p], ys[p])
                    p += 1
        for t in range(ring):
            margin[t] = _read(image, window, wx, wy, ww, wh, xs[p + t], ys[p + t])
        margin.sort()
        half = ring // 2
        white = margin[half] if ring % 2 else (margin[half - 1] + margin[half]) / 2.0
        black = 0.0
        for i in range(cells):
            for j in range(cells):
                grid[i, j] /= spots * spots
                if i == 0 or j == 0 or i == cells - 1 or j == cells - 1:
                    black += grid[i, j]
        black /= 4 * (cells - 1)
        if white - black < min_contrast:
            continue
        threshold = (white + black) / 2.0
        same = True
        for i in range(cells):
            for j in range(cells):
                same = same and (grid[i, j] > threshold) == codes[k, i, j]
        matches[k] = same
    return matches


Image = npt.NDArray[np.uint8]


def _frozen(a: npt.ArrayLike, dtype: type[np.generic]) -> Any:
    """``a`` as a C-contiguous, read-only array of ``dtype`` (copied only when it is not one):
    numba compiles a kernel anew for every layout and writability it is given, so the wrappers
    give it one kind only (the one ``warm`` compiles)."""
    view = np.ascontiguousarray(a, dtype=dtype).view()
    view.flags.writeable = False
    return view


def _channels(image: Image) -> Image:
    """An H×W grey or H×W×3 BGR image as the read-only H×W×C array the kernels are compiled
    for; ValueError for another shape (an empty image has no pixel to read: callers check)."""
    a = np.asarray(image)
    if a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3 or a.shape[2] not in (1, 3) or a.size == 0:
        raise ValueError(f"an image must be H×W grey or H×W×3 BGR with pixels, got {a.shape}")
    frozen: Image = _frozen(a, np.uint8)
    return frozen


def _empty(image: Image) -> bool:
    """True for an image without a pixel (0 rows or columns): nothing in it can be read."""
    return np.asarray(image).size == 0


def fit(image: Image, quads: npt.ArrayLike, cells: int) -> tuple[FloatArray, BoolArray]:
    """``fit_edges`` on one grey or BGR image: fitted corners (M×4×2) and success (M)."""
    q = np.asarray(quads, dtype=np.float64).reshape(-1, 4, 2)
    if _empty(image):  # no pixel: every fit fails
        return q.copy(), np.zeros(len(q), dtype=bool)
    with np.errstate(all="ignore"):  # the compiled kernels' float semantics, also as Python
        out, ok = fit_edges(_channels(image), _frozen(q, np.float64), int(cells))
    return np.asarray(out, dtype=np.float64), np.asarray(ok, dtype=np.bool_)


def codes(
    image: Image,
    quads: npt.ArrayLike,
    printed: npt.NDArray[np.bool_],
    unit: npt.ArrayLike,
    spots: int,
    min_contrast: float,
) -> BoolArray:
    """``read_codes`` on one grey or BGR image: whether each quad reads as its printed code."""
    q = np.asarray(quads, dtype=np.float64).reshape(-1, 4, 2)
    if _empty(image):  # no pixel: no code reads
        return np.zeros(len(q), dtype=bool)
    with np.errstate(all="ignore"):
        matches = read_codes(
            _channels(image),
            _frozen(q, np.float64),
            _frozen(printed, np.bool_),
            _frozen(unit, np.float64),
            int(spots),
            float(min_contrast),
        )
    return np.asarray(matches, dtype=np.bool_)


def sample(image: Image, xs: npt.ArrayLike, ys: npt.ArrayLike) -> FloatArray:
    """The grey levels the kernels read at points (x, y) of a grey or BGR image: bilinear, edge
    pixels replicated, BGR made grey per pixel as ``cv2.cvtColor`` does."""
    x = np.asarray(xs, dtype=np.float64)
    y = np.asarray(ys, dtype=np.float64)
    if x.shape != y.shape:
        raise ValueError(f"{x.shape} x coordinates but {y.shape} y coordinates")
    with np.errstate(all="ignore"):
        values = _sample_points(
            _channels(image), _frozen(x.ravel(), np.float64), _frozen(y.ravel(), np.float64)
        )
    return np.asarray(values, dtype=np.float64).reshape(x.shape)


#: After this long, ``warm`` says on stderr that it is compiling (a cache hit takes ≈0.3 s).
COMPILING_NOTICE_S = 1.5


@functools.cache
def warm() -> None:
    """Compile the kernels, or load them from the disk cache, now rather than in a decision
    (once per process: about 1.3 s for numba's import and the cache; the first time on a
    machine it compiles for 10–15 s, and says so). Until then the kernels run as Python."""
    notice = threading.Timer(
        COMPILING_NOTICE_S,
        lambda: print(
            "planhrc: compiling the camera kernels (numba; once per machine, 10-15 s)",
            file=sys.stderr,
            flush=True,
        ),
    )
    notice.daemon = True
    notice.start()
    try:
        _load()
        _exercise()
    finally:
        notice.cancel()


def _exercise() -> None:
    """Every kernel called once with the one set of argument types the wrappers give it."""
    bgr = np.zeros((40, 40, 3), np.uint8)
    bgr[10:30, 10:30] = 255
    square = np.array([[[12.0, 12.0], [28.0, 12.0], [28.0, 28.0], [12.0, 28.0]]])
    unit = np.full((40, 2), 0.5)  # 6×6 cells read once each, then a ring of 4 points
    for image in (bgr, bgr[..., 0]):  # a BGR frame, and a grey one (the whole-frame path)
        fit(image, square, 6)
        codes(image, square, np.zeros((1, 6, 6), bool), unit, 1, 25.0)
        sample(image, [1.5], [2.5])


#: Marker readings (links × frames) a process must expect before loading the compiled kernels
#: pays: loading them costs 1.3-1.6 s, reading a frame as Python 10-12 ms more per marker than
#: compiled (5 links and the 4 table markers: +110 ms; 20 links: +230 ms; benchmarks/cli_process.py
#: times a whole ``perceive`` process both ways).
PAYING_READINGS = 100


def pay(readings: int) -> bool:
    """Whether a process that will read about ``readings`` markers (over all its frames) should
    load the compiled kernels (``warm``) rather than run them as Python."""
    return readings >= PAYING_READINGS
