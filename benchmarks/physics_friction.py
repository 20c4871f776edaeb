"""How far the links downstream of a turned joint drift, as the joints' friction goes from 0 to
the default: the paper's model has them follow rigidly; a real object follows only as far as its
joints' friction beats the table's.

    python benchmarks/physics_friction.py [--frictions 0,0.05,0.1,0.15,0.2,0.25]

The motion: the paper's 5-link wooden object (15.5 x 3 x 2 cm links, 8 orientations) straight
but for j2 at 45 deg; Baxter holds l1 and turns l2 by -45 deg about j2 (l3..l5 are dragged along).
For each friction it prints the turn done, every downstream joint's change (degrees: 0 is rigid)
and what perception would make of it: a drift beyond 10 deg (the camera's tolerance) is read as
another configuration or as uncertain, so the monitor replans or waits instead of going on.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import textwrap
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

SCENARIO = textwrap.dedent(
    """\
    name: friction
    object: {links: 5, orientations: 8, length: 0.155, width: 0.03}
    frame: relative
    initial: [0, 45, 0, 0, 0]
    goal: [0, 0, 0, 0, 0]
    perception: {mode: simulated}
    """
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frictions", default="0,0.05,0.1,0.15,0.2,0.25")
    args = ap.parse_args()
    from planhrc.app.episode import placed_in_cell
    from planhrc.execution.robot import command_for
    from planhrc.model.orientations import wrap180
    from planhrc.model.pose import ObjectPose
    from planhrc.model.rotation import Direction, MovingSide, Rotation
    from planhrc.sim.physics.cellbuild import make_engine, make_world
    from planhrc.sim.scenario import parse_scenario

    base = placed_in_cell(parse_scenario(SCENARIO, "friction"))
    print("joint friction (N·m) | j2 turned (deg) | j3, j4, j5 change (deg) | outcome | monitor")
    for text in args.frictions.split(","):
        jf = float(text)
        sc = dataclasses.replace(base, physics=dataclasses.replace(base.physics, joint_friction=jf))
        pose = ObjectPose.of(sc.task.initial, sc.start_base)
        world, robot = make_world(make_engine(pose, sc.physics), sc.task.goal, 0.1)
        before = world.pose.relative_angles()
        rotation = Rotation(2, Direction.ANTICLOCKWISE, MovingSide.DOWNSTREAM)
        out = robot.execute(command_for(sc.task.initial, rotation, 1, 0, world.pose))
        after = world.pose.relative_angles()
        change = [wrap180(a - b) for a, b in zip(after, before, strict=True)]
        drift = change[2:]
        worst = max(abs(d) for d in drift)
        verdict = "goes on" if worst <= 10.0 else "replans or waits (drift beyond 10 deg)"
        print(
            f"{jf:.2f} | {change[1]:+.1f} | "
            + ", ".join(f"{d:+.1f}" for d in drift)
            + f" | {out.status.value} | {verdict}"
        )


if __name__ == "__main__":
    main()
