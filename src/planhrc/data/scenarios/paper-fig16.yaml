name: paper-fig16
description: >-
  Figure 16: while the robot turns l2 the human turns l3, which makes the state compatible with
  the goal; later the human perturbs the reached goal (l2 again) and the robot restores it.
seed: 16
object: {links: 3, orientations: 4}
frame: relative
initial: [0, 90, 90]
goal: [0, 0, 0]
planner: builtin
perception: {mode: auto, sigma_deg: 1.0}
human:
  script:
    - {during_step: 1, fraction: 0.6, rotate: {joint: 3, degrees: -90}}
    - {after_goal: 4.0, rotate: {joint: 2, degrees: 90}}
