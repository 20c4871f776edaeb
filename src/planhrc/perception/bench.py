"""Perception benchmark: detection rate, angle error and time per frame against image conditions."""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from planhrc.errors import InvalidValueError
from planhrc.model.articulated import ArticulatedObject, Link
from planhrc.model.configuration import Configuration, Frame
from planhrc.model.orientations import OrientationSet, wrap180
from planhrc.model.perception import Perception
from planhrc.model.pose import ObjectPose
from planhrc.perception.analysis import SceneReader
from planhrc.perception.convention import FloatArray, MarkerConvention, marker_corners, marker_size
from planhrc.perception.render import Camera, Hand, Imaging, Scene, link_rect, render


def bench_object(n: int, orientations: int = 8) -> ArticulatedObject:
    """n links of the paper's 15.5 × 3 cm, shortened past 7 links so that the chain fits in view."""
    length = min(0.155, 1.2 / n)
    return ArticulatedObject(
        tuple(Link(length, 0.03, k) for k in range(n)), OrientationSet.uniform(orientations)
    )


def random_pose(
    obj: ArticulatedObject, rng: np.random.Generator, jitter: float = 4.0, tries: int = 5000
) -> ObjectPose:
    """A random pose near a configuration of O whose links neither cross nor cover a marker."""
    o = obj.orientations
    step = 360.0 / o.size
    for _ in range(tries):
        start = rng.integers(o.size) * step
        turns = rng.choice([-2, -1, 0, 1, 2], size=obj.n - 1, p=[0.1, 0.25, 0.3, 0.25, 0.1])
        nominal = start + np.concatenate([[0.0], np.cumsum(turns) * step])
        angles = tuple(float(a % 360.0) for a in nominal + rng.uniform(-jitter, jitter, obj.n))
        pose = ObjectPose(obj, (0.0, 0.0), angles)
        if not self_overlapping(pose):
            return pose
    raise InvalidValueError(f"no non-overlapping pose of {obj.n} links found in {tries} tries")


def self_overlapping(pose: ObjectPose) -> bool:
    """True when two non-adjacent links cross, or a link lies over another's marker label."""
    pts = pose.joints()
    rects, labels = [], []
    for k, (link, a) in enumerate(zip(pose.object.links, pose.angles, strict=True)):
        rects.append(link_rect(pts[k], a, link.length, link.width))
        labels.append(marker_corners(pose.link_centres()[k], a, link.width * 1.1))
    for i in range(len(rects)):
        for j in range(len(rects)):
            if i == j:
                continue
            if abs(i - j) > 1 and j > i and _convex_overlap(rects[i], rects[j]):
                return True
            if _convex_overlap(labels[i], rects[j]):
                return True
    return False


def _convex_overlap(p: FloatArray, q: FloatArray) -> bool:
    """Separating-axis test for two convex polygons."""
    for poly in (p, q):
        for i in range(len(poly)):
            edge = poly[(i + 1) % len(poly)] - poly[i]
            axis = np.array([-edge[1], edge[0]])
            a, b = p @ axis, q @ axis
            if a.max() < b.min() or b.max() < a.min():
                return False
    return True


@dataclass(frozen=True)
class Condition:
    """One benchmark setting: a swept variable's value, the link count and image degradations."""

    sweep: str
    value: float
    links: int = 5
    imaging: Imaging = field(default_factory=Imaging)
    hand: float = 0.0
    view: str = "framing"


@dataclass
class Result:
    """What one condition measured over its frames."""

    sweep: str
    value: float
    links: int
    frames: int
    visible: int = 0
    detected: int = 0
    within_1deg: int = 0
    frames_all_within_1deg: int = 0
    hidden_frames: int = 0
    hidden_reported: int = 0
    silently_wrong: int = 0
    followed: int = 0
    errors: list[float] = field(default_factory=list, repr=False)
    times_ms: list[float] = field(default_factory=list, repr=False)
    cpu_ms: list[float] = field(default_factory=list, repr=False)
    sides_px: list[float] = field(default_factory=list, repr=False)
    followed_errors: list[float] = field(default_factory=list, repr=False)
    followed_cpu_ms: list[float] = field(default_factory=list, repr=False)

    def row(self) -> dict[str, object]:
        """The summary row (rates, error statistics and time)."""
        errs = sorted(self.errors) or [math.nan]
        lists = ("errors", "times_ms", "cpu_ms", "sides_px", "followed_errors", "followed_cpu_ms")
        d = {k: v for k, v in asdict(self).items() if k not in lists}
        followed = self.followed_errors or [math.nan]
        d.update(
            detection_rate=self.detected / self.visible if self.visible else math.nan,
            within_1deg_rate=self.within_1deg / self.visible if self.visible else math.nan,
            mean_err_deg=statistics.fmean(errs),
            p95_err_deg=errs[min(len(errs) - 1, int(0.95 * len(errs)))],
            max_err_deg=errs[-1],
            marker_px=statistics.median(self.sides_px) if self.sides_px else math.nan,
            median_ms=statistics.median(self.times_ms),
            mean_ms=statistics.fmean(self.times_ms),
            p95_ms=sorted(self.times_ms)[int(0.95 * (len(self.times_ms) - 1))],
            median_cpu_ms=statistics.median(self.cpu_ms),
            followed_rate=self.followed / self.frames if self.frames else math.nan,
            followed_mean_err_deg=statistics.fmean(followed),
            followed_max_err_deg=max(followed),
            followed_median_cpu_ms=(
                statistics.median(self.followed_cpu_ms) if self.followed_cpu_ms else math.nan
            ),
        )
        return d


def default_conditions() -> Iterator[Condition]:
    """The sweeps of docs/perception.md: noise, blur, light, occlusion, link count, view."""
    for s in (0.0, 3.0, 6.0, 10.0, 15.0, 20.0):
        yield Condition("noise", s, imaging=Imaging(noise=s))
    for b in (0.0, 0.8, 1.5, 2.5):
        yield Condition("blur", b, imaging=Imaging(blur=b))
    for g in (0.0, 0.3, 0.6):
        yield Condition("light", g, imaging=Imaging(light=g))
    for h in (0.0, 0.6, 1.0, 1.4):
        yield Condition("hand", h, hand=h)
    for n in (1, 5, 10, 15, 20):
        yield Condition("links", n, links=n)
    yield Condition("view", 1.7, view="table")


def run_condition(cond: Condition, frames: int, seed: int) -> Result:
    """Render ``frames`` random scenes under one condition and read each one."""
    rng = np.random.default_rng(seed)
    obj = bench_object(cond.links)
    conv = MarkerConvention()
    reader = SceneReader(obj, conv)
    res = Result(cond.sweep, cond.value, cond.links, frames)
    for k in range(frames):
        pose = random_pose(obj, rng)
        pts = np.array(pose.joints())
        if cond.view == "table":
            pose = ObjectPose(obj, tuple(-(pts.min(axis=0) + pts.max(axis=0)) / 2), pose.angles)
            camera = Camera.overhead((0.0, 0.0), 1.7)
        else:
            camera = Camera.framing(pose, margin=0.1)
        hand = None
        if cond.hand > 0:
            c = pose.link_centres()[int(rng.integers(obj.n))]
            hand = Hand((c[0], c[1]), float(rng.uniform(0, 360)), cond.hand)
        frame = render(Scene(pose, hand), camera, conv, cond.imaging, rng)
        t0, c0 = time.perf_counter(), time.process_time()
        reading = reader.read(frame.image, 0.0, frame.homography)
        res.times_ms.append((time.perf_counter() - t0) * 1000)
        res.cpu_ms.append((time.process_time() - c0) * 1000)
        res.sides_px.extend(marker_size(m.corners) for m in reading.markers if m.marker_id < obj.n)
        _score(res, pose, reading.perception, frame.visibility)
        # the same scene again, fresh noise (its own generator: the frames above do not change),
        # read by following the markers of the first frame, as the loop's perceiver does
        again = render(
            Scene(pose, hand), camera, conv, cond.imaging, np.random.default_rng([seed, k])
        )
        c0 = time.process_time()
        second = reader.read(again.image, 0.0, again.homography, near=reading)
        if second.tracked:
            res.followed_cpu_ms.append((time.process_time() - c0) * 1000)
            res.followed += 1
            measured = second.perception.measured
            for truth, seen, vis in zip(pose.angles, measured, again.visibility, strict=True):
                if seen is not None and vis >= 0.999:  # visible links, as for the first frame
                    res.followed_errors.append(abs(wrap180(seen - truth)))
    return res


def _score(
    res: Result, pose: ObjectPose, perception: Perception, visibility: Sequence[float]
) -> None:
    """Count one frame: visible links detected and within 1°, hidden links reported, errors."""
    all_ok, hidden = True, False
    for truth, seen, vis in zip(pose.angles, perception.measured, visibility, strict=True):
        if vis < 0.5:
            hidden = True
        if vis < 0.999:
            continue
        res.visible += 1
        if seen is None:
            all_ok = False
            continue
        res.detected += 1
        err = abs(wrap180(seen - truth))
        res.errors.append(err)
        res.within_1deg += err <= 1.0
        all_ok = all_ok and err <= 1.0
    res.frames_all_within_1deg += all_ok
    truth_config = Configuration(
        pose.object,
        Frame.ABSOLUTE,
        tuple(pose.object.orientations.nearest(a)[0] for a in pose.angles),
    )
    if hidden:
        res.hidden_frames += 1
        res.hidden_reported += perception.configuration is None
    if perception.configuration is not None and perception.configuration != truth_config:
        res.silently_wrong += 1


def run_bench(
    conditions: Sequence[Condition], frames: int = 40, seed: int = 0
) -> list[dict[str, object]]:
    """Every condition's summary row."""
    return [run_condition(c, frames, seed + i).row() for i, c in enumerate(conditions)]


def plot_bench(rows: Sequence[dict[str, object]], path: Path) -> Path:
    """A 2×3 chart: detection and within-1° rates per sweep, and time per frame against links."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sweeps = ["noise", "blur", "light", "hand", "links"]
    labels = {
        "noise": "noise σ (grey levels)",
        "blur": "blur σ (px)",
        "light": "uneven light amplitude",
        "hand": "hand scale (0 = none)",
        "links": "links in frame",
    }
    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    for ax, sweep in zip(axes.ravel(), sweeps, strict=False):
        sel = [r for r in rows if r["sweep"] == sweep]
        xs = [float(str(r["value"])) for r in sel]
        ax.plot(xs, [r["detection_rate"] for r in sel], "o-", label="visible markers detected")
        ax.plot(xs, [r["within_1deg_rate"] for r in sel], "s-", label="visible links within 1°")
        ax.set_xlabel(labels[sweep])
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        twin = ax.twinx()
        twin.plot(xs, [r["median_ms"] for r in sel], "^--", color="grey", label="wall ms")
        twin.plot(xs, [r["median_cpu_ms"] for r in sel], "v:", color="black", label="CPU ms")
        twin.set_ylabel("ms per frame (median)", color="grey")
        twin.set_ylim(bottom=0)
        if sweep == "noise":
            twin.legend(loc="center right", fontsize=8)
    axes[0, 0].legend(loc="lower left", fontsize=8)
    ax = axes[1, 2]
    sel = [r for r in rows if r["sweep"] == "links"]
    ax.plot([r["links"] for r in sel], [r["max_err_deg"] for r in sel], "o-", label="max")
    ax.plot([r["links"] for r in sel], [r["p95_err_deg"] for r in sel], "s-", label="p95")
    ax.axhline(1.0, color="red", lw=0.8)
    ax.set_xlabel("links in frame")
    ax.set_ylabel("angle error (deg)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.suptitle("planhrc perception on simulated 1280×720 frames")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
