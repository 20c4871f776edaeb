"""Scenarios shared by the physics tests (tests/test_physics_world.py, the ROS physics run)."""

#: The one-step physics scenario: Baxter turns j2 by 45 degrees, holding l1.
ONE_TURN = """\
name: one-turn
seed: 1
object: {links: 3, orientations: 8, length: 0.155, width: 0.03}
frame: relative
initial: [0, 45, 0]
goal: [0, 0, 0]
planner: builtin
perception: {mode: simulated, sigma_deg: 0.5}
"""
