"""The camera pipeline's commands: perceive, perceive-render, perceive-bench (docs/spec.md §6)."""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from planhrc.cli.parsing import csv_values
from planhrc.errors import InvalidValueError
from planhrc.formats import VERSIONS
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Frame
from planhrc.model.geometry import Feasibility, Geometry
from planhrc.model.orientations import OrientationSet
from planhrc.model.perception import Perception

if TYPE_CHECKING:
    from rich.console import Console

# rich and the object file's YAML are imported where they are used: ``perceive FRAME --json``
# starts without them


def register(sub: Any) -> None:
    """Add ``perceive``, ``perceive-render`` and ``perceive-bench``."""
    p = sub.add_parser("perceive", help="read an object's configuration from an image or camera")
    p.add_argument("image", nargs="?", type=Path, help="an image file")
    p.add_argument("--camera", type=int, metavar="N", help="video device N instead of a file")
    _object_args(p)
    p.add_argument("--homography", type=Path, help="JSON 3×3 table(m)→image(px) matrix")
    p.add_argument(
        "--image-frame", action="store_true", help="no calibration: angles in the image, y up"
    )
    p.add_argument("--tolerance", type=float, default=10.0, help="degrees from a value of O")
    p.add_argument("--frames", type=int, default=3, help="camera frames that must agree")
    p.add_argument("--dictionary", default="DICT_4X4_50", help="ArUco dictionary")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=cmd_perceive)
    r = sub.add_parser("perceive-render", help="render a simulated camera frame of an object")
    _object_args(r)
    r.add_argument("--angles", type=csv_values, required=True, help="θa of l1..ln in degrees")
    r.add_argument("--hand", type=csv_values, metavar="X,Y[,DEG[,SCALE]]", help="a hand (m)")
    r.add_argument("--noise", type=float, default=0.0)
    r.add_argument("--blur", type=float, default=0.0)
    r.add_argument("--light", type=float, default=0.0)
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--out", type=Path, required=True, help="image file to write (PNG)")
    r.set_defaults(run=cmd_render)
    b = sub.add_parser("perceive-bench", help="benchmark detection rate, angle error and time")
    b.add_argument("--frames", type=int, default=40, help="frames per condition")
    b.add_argument("--seed", type=int, default=0)
    b.add_argument("--sweeps", type=csv_values, help="noise,blur,light,hand,links,view")
    b.add_argument("--csv", type=Path, help="write the summary rows")
    b.add_argument("--chart", type=Path, help="write a matplotlib chart (PNG)")
    b.set_defaults(run=cmd_bench)


def _object_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--object", type=Path, help="object description (YAML/JSON)")
    p.add_argument("--links", type=int, help="n links of 15.5 × 3 cm, markers 0..n−1")
    p.add_argument("--orientations", type=int, help="|O| for --links")


def object_from_args(args: argparse.Namespace) -> ArticulatedObject:
    """The object named by ``--object`` or described by ``--links``/``--orientations``."""
    if args.object is not None:
        if args.links is not None or args.orientations is not None:
            raise InvalidValueError("give --object FILE or --links/--orientations, not both")
        from planhrc.perception.objectfile import load_object

        return load_object(args.object)
    if args.links is None or args.orientations is None:
        raise InvalidValueError("describe the object: --object FILE, or --links N --orientations Y")
    return ArticulatedObject.chain(args.links, OrientationSet.uniform(args.orientations))


def geometry_from_object_args(args: argparse.Namespace) -> Geometry | None:
    """The physical model of ``--object`` (None with ``ignore_collisions: true``), else the
    default one: links that must not cross or fold flat back (docs/spec.md §8.1, §8.2)."""
    if args.object is not None:
        from planhrc.perception.objectfile import load_object_geometry

        return load_object_geometry(args.object)[1]
    return Geometry()


def contact_json(p: Perception, obj: ArticulatedObject, geometry: Geometry | None) -> Any:
    """Whether a certain reading is free of contacts: None when not judged, else the verdict.
    Obstacles and the table count only when the reading says where j1 is."""
    if geometry is None or not p.certain or p.configuration is None:
        return None
    if p.base is None:
        geometry = Geometry(max_fold=geometry.max_fold, tolerance=geometry.tolerance)
    base = p.base or geometry.base
    c = Feasibility(obj, geometry).state_contact(p.configuration.absolute_degrees(), base)
    return {"feasible": c is None, "contact": None if c is None else c.as_dict()}


def cmd_perceive(args: argparse.Namespace, console: Console) -> int:
    """Read one configuration; exit 0 when certain, 1 when uncertain."""
    from planhrc.perception import kernels
    from planhrc.perception.camera import CameraPerceiver
    from planhrc.perception.convention import Homography, MarkerConvention
    from planhrc.perception.sources import FrameSource, ImageFiles, StillImage, VideoDevice

    if (args.image is None) == (args.camera is None):
        raise InvalidValueError("give an IMAGE file or --camera N (one of them)")
    if args.frames < 1:
        raise InvalidValueError(f"--frames must be at least 1, got {args.frames}")
    obj = object_from_args(args)
    hom = None
    if args.homography is not None:
        hom = _read_homography(args.homography, Homography)
    source: FrameSource
    if args.image is not None:
        # refuses a missing, non-regular, oversized or undecodable file; then read from memory
        first = ImageFiles([args.image]).grab()
        source, frames = StillImage(first), 1
        if args.image_frame:
            hom = Homography.image_frame(first.image.shape[0])
    else:
        source, frames = VideoDevice(args.camera), args.frames
        if args.image_frame:
            raise InvalidValueError("--image-frame needs an image file (its height)")
    perceiver = CameraPerceiver(
        obj,
        source,
        convention=MarkerConvention(dictionary=args.dictionary),
        homography=hom,
        tolerance_deg=args.tolerance,
        agreement=frames,
        compiled=kernels.pay(frames * obj.n),
    )
    try:
        result = perceiver.perceive(0.0)
    finally:
        if isinstance(source, VideoDevice):
            source.close()
    reading = perceiver.last
    seen = sorted(m.marker_id for m in reading.markers) if reading else []
    used = reading.homography if reading else None
    data = perception_json(result)
    data["markers_seen"] = seen
    data["homography"] = used.as_list() if used else None
    data["physical"] = contact_json(result, obj, geometry_from_object_args(args))
    if args.json:
        print(json.dumps(data))
    else:
        _print_human(result, data, console)
    return 0 if result.certain else 1


def _read_homography(path: Path, cls: Any) -> Any:
    from planhrc.files import read_input_text

    text = read_input_text(path, "homography", limit=1 << 16)
    try:
        return cls.of(json.loads(text))
    except (json.JSONDecodeError, TypeError, ValueError) as exc:
        raise InvalidValueError(f"{path}: not a JSON 3×3 matrix ({exc})") from None


def perception_json(p: Perception) -> dict[str, Any]:
    """A perception as JSON: both frames' configuration (or null) and the measured angles."""
    rel_measured: list[float | None] = []
    prev: float | None = 0.0
    for a in p.measured:
        rel_measured.append(None if a is None or prev is None else round((a - prev) % 360.0, 3))
        prev = a
    config = p.configuration if p.certain else None
    return {
        "schema_version": VERSIONS["perception"],  # planhrc/data/schemas/perception.schema.json
        "certain": p.certain,
        "absolute": _angles(config, Frame.ABSOLUTE),
        "relative": _angles(config, Frame.RELATIVE),
        "measured_absolute": [None if a is None else round(a, 3) for a in p.measured],
        "measured_relative": rel_measured,
        "issues": [{"link": i.link, "reason": i.reason} for i in p.issues],
    }


def _angles(config: Any, frame: Frame) -> list[float] | None:
    if config is None:
        return None
    if frame is Frame.ABSOLUTE and not config.object.orientations.is_group:
        return None
    return [float(a) for a in config.to(frame).angles]


def _print_human(p: Perception, data: dict[str, Any], console: Console) -> None:
    from rich.table import Table

    table = Table("link", "marker θa (deg)", "θr (deg)")
    for k, (a, r) in enumerate(
        zip(data["measured_absolute"], data["measured_relative"], strict=True), start=1
    ):
        table.add_row(f"l{k}", _deg(a), _deg(r))
    console.print(table)
    if p.certain and p.configuration is not None:
        c = p.configuration
        if c.object.orientations.is_group:
            console.print(f"absolute {c.to(Frame.ABSOLUTE).describe()}")
        console.print(f"relative {c.to(Frame.RELATIVE).describe()}")
        physical = data.get("physical")
        if physical is not None and physical["contact"] is not None:
            console.print(f"[red]in contact[/]: {physical['contact']['text']}")
        elif physical is not None:
            console.print("free of contacts")
    else:
        console.print("[yellow]uncertain[/]: " + "; ".join(i.describe() for i in p.issues))


def cmd_render(args: argparse.Namespace, console: Console) -> int:
    """Render the object at the given absolute angles, centred on the table, as a camera frame."""
    import cv2
    import numpy as np

    from planhrc.model.pose import ObjectPose
    from planhrc.perception.render import Camera, Hand, Imaging, Scene, render

    obj = object_from_args(args)
    if len(args.angles) != obj.n:
        raise InvalidValueError(f"--angles needs {obj.n} values (θa of l1..l{obj.n})")
    angles = tuple(_finite("--angles", a, 1e6) for a in args.angles)
    hand_values = [_finite("--hand", v, 1e3) for v in args.hand] if args.hand else None
    pose = ObjectPose(obj, (0.0, 0.0), angles)
    pts = np.array(pose.joints())
    mid = -(pts.min(0) + pts.max(0)) / 2
    pose = ObjectPose(obj, (float(mid[0]), float(mid[1])), angles)
    hand = None
    if hand_values is not None:
        if not 2 <= len(hand_values) <= 4:
            raise InvalidValueError("--hand is X,Y[,DEG[,SCALE]]")
        hand = Hand((hand_values[0], hand_values[1]), *hand_values[2:])
    imaging = Imaging(args.noise, args.blur, args.light)
    frame = render(
        Scene(pose, hand),
        Camera.overhead((0.0, 0.0), 1.7),
        imaging=imaging,
        rng=np.random.default_rng(args.seed),
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(args.out), frame.image):
        raise InvalidValueError(f"{args.out}: cannot write an image there (use .png)")
    console.print(f"wrote {args.out} (table-to-image homography {frame.homography.as_list()})")
    return 0


def cmd_bench(args: argparse.Namespace, console: Console) -> int:
    """Run the sweeps and print one row per condition."""
    from planhrc.perception.bench import default_conditions, plot_bench, run_bench

    conditions = [c for c in default_conditions() if args.sweeps is None or c.sweep in args.sweeps]
    if not conditions:
        raise InvalidValueError("--sweeps matched none of noise,blur,light,hand,links,view")
    rows = run_bench(conditions, args.frames, args.seed)
    cols = [
        ("sweep", "{}"),
        ("value", "{}"),
        ("links", "{}"),
        ("marker_px", "{:.0f}"),
        ("detection_rate", "{:.3f}"),
        ("within_1deg_rate", "{:.3f}"),
        ("mean_err_deg", "{:.2f}"),
        ("p95_err_deg", "{:.2f}"),
        ("max_err_deg", "{:.2f}"),
        ("hidden_reported", "{}"),
        ("hidden_frames", "{}"),
        ("silently_wrong", "{}"),
        ("median_ms", "{:.1f}"),
        ("p95_ms", "{:.1f}"),
        ("median_cpu_ms", "{:.1f}"),
        ("followed_rate", "{:.2f}"),
        ("followed_mean_err_deg", "{:.2f}"),
        ("followed_max_err_deg", "{:.2f}"),
        ("followed_median_cpu_ms", "{:.1f}"),
    ]
    from rich.table import Table

    table = Table(*(c for c, _ in cols))
    for r in rows:
        table.add_row(*(fmt.format(r[c]) for c, fmt in cols))
    console.print(table)
    if args.csv is not None:
        args.csv.parent.mkdir(parents=True, exist_ok=True)
        with args.csv.open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    if args.chart is not None:
        plot_bench(rows, args.chart)
    return 0


def _finite(option: str, text: str, bound: float) -> float:
    """A finite number within ±bound, or an error naming the option."""
    try:
        value = float(text)
    except ValueError:
        raise InvalidValueError(f"{option} {text!r}: not a number") from None
    if not math.isfinite(value) or abs(value) > bound:
        raise InvalidValueError(f"{option} {text}: give a finite number within ±{bound:g}")
    return value


def _deg(value: float | None) -> str:
    """Degrees in [0, 360) to two decimals (359.999 shows as 0.00, not 360.00)."""
    if value is None:
        return "—"
    return f"{round(value, 2) % 360.0:.2f}"
