"""The physics world: the paper's cell (Section 5.3) in MuJoCo, a Baxter that grasps, holds and
turns the links with its grippers, its head camera, and the human's hands (docs/physics.md).

Everything here needs the ``physics`` extra (``mujoco``, ``mink``, robosuite's Baxter assets);
nothing outside this package imports MuJoCo, and the rest of planhrc sees the cell only through
the world and robot contracts (``planhrc.sim.world.World``, ``planhrc.execution.robot.Robot``).
"""
