"""A storyboard: one panel per configuration along a plan, in the style of Figures 12–14."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from planhrc.model.configuration import Configuration
from planhrc.model.geometry import Contact, Feasibility, Geometry
from planhrc.model.kinematics import forward_kinematics
from planhrc.model.pose import ObjectPose
from planhrc.model.rotation import MovingSide, Rotation
from planhrc.planning.feasible import check_plan


def draw_storyboard(
    states: Sequence[Configuration],
    steps: Sequence[Rotation | None],
    path: Path,
    title: str = "",
    captions: Sequence[str] | None = None,
    max_columns: int = 6,
    geometry: Geometry | None = None,
    images: Sequence[Any] | None = None,
) -> Path:
    """Write a PNG/SVG (by suffix) with each state drawn and the step that produced it; with a
    geometry, obstacles and the table are drawn and links in contact (at rest, or during the
    motion that led to the state) are marked in red. ``images``: per state, a picture of it
    (an RGB array: the physics camera's still) shown instead of the drawing, or None."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    count = len(states)
    cols = min(max_columns, count)
    rows = math.ceil(count / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(2.6 * cols, 2.6 * rows + 0.4), squeeze=False)
    obj = states[0].object
    base = geometry.base if geometry is not None else (0.0, 0.0)
    contacts = _contacts(states, steps, geometry)
    all_pts = [c for st in states for pose in forward_kinematics(st, base) for c in pose.corners]
    xs_all, ys_all = [p[0] for p in all_pts], [p[1] for p in all_pts]
    margin = max(link.width for link in obj.links) * 1.5
    x0, x1 = min(xs_all) - margin, max(xs_all) + margin
    y0, y1 = min(ys_all) - margin, max(ys_all) + margin
    for i, ax in enumerate(axes.flat):
        ax.set_axis_off()
        if i >= count:
            continue
        image = images[i] if images is not None and i < len(images) else None
        if image is not None:
            ax.imshow(image)
            colour = "#c0392b" if contacts[i] is not None else "black"
            ax.set_title(_label(states, steps, captions, contacts, i), fontsize=7, color=colour)
            continue
        poses = forward_kinematics(states[i], base)
        step = steps[i] if i < len(steps) else None
        contact = contacts[i]
        hit = set(contact.links) if contact is not None else set()
        if geometry is not None:
            for region in (*geometry.obstacles, *([geometry.table] if geometry.table else [])):
                is_table = region is geometry.table
                ax.add_patch(
                    Polygon(
                        region.points,
                        closed=True,
                        facecolor="none" if is_table else "#9aa5b1",
                        edgecolor="#34495e",
                        linewidth=0.8,
                        linestyle="--" if is_table else "-",
                    )
                )
        for k, pose in enumerate(poses, start=1):
            moving = step is not None and (
                (step.moving is MovingSide.DOWNSTREAM and k >= step.joint)
                or (step.moving is MovingSide.UPSTREAM and k < step.joint)
            )
            colour = "#e9a23b" if moving else "#c8a878"
            ax.add_patch(
                Polygon(
                    pose.corners,
                    closed=True,
                    facecolor="#e74c3c" if k in hit else colour,
                    edgecolor="#c0392b" if k in hit else "#5b3a12",
                    linewidth=1.6 if k in hit else 0.8,
                )
            )
            ax.text(
                (pose.start[0] + pose.end[0]) / 2,
                (pose.start[1] + pose.end[1]) / 2,
                f"{k}",
                fontsize=6,
                ha="center",
                va="center",
            )
        xs = [p.start[0] for p in poses]
        ys = [p.start[1] for p in poses]
        ax.plot(xs, ys, "o", color="#2b4c7e", markersize=2.5)
        if obj.anchored:
            ax.plot([0], [0], "s", color="black", markersize=5)
        if step is not None:
            j = poses[step.joint - 1].start
            ax.plot([j[0]], [j[1]], "o", color="#c0392b", markersize=6, fillstyle="none")
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal")
        label = _label(states, steps, captions, contacts, i)
        ax.set_title(label, fontsize=7, color="#c0392b" if contact is not None else "black")
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _label(
    states: Sequence[Configuration],
    steps: Sequence[Rotation | None],
    captions: Sequence[str] | None,
    contacts: Sequence[Contact | None],
    i: int,
) -> str:
    """A panel's title: its caption (or its step), and the contact that marks it."""
    step = steps[i] if i < len(steps) else None
    label = (
        captions[i]
        if captions is not None and i < len(captions)
        else ("initial" if i == 0 else f"{i}: " + (step.describe() if step else ""))
    )
    contact = contacts[i]
    return label if contact is None else label + f"\ncontact: {contact.describe()}"


def _contacts(
    states: Sequence[Configuration], steps: Sequence[Rotation | None], geometry: Geometry | None
) -> list[Contact | None]:
    """Per state: its own contact, else a contact during the motion that led to it."""
    if geometry is None:
        return [None] * len(states)
    feas = Feasibility(states[0].object, geometry)
    out: list[Contact | None] = []
    for i, st in enumerate(states):
        pose = ObjectPose.of(st, geometry.base)
        found = feas.pose_contact(pose)
        step = steps[i] if i < len(steps) else None
        if found is None and i > 0 and step is not None:
            check = check_plan(feas, states[i - 1], (step,))
            found = check.contact if check is not None else None
        out.append(found)
    return out
