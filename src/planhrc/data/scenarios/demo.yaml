name: demo
description: >-
  The paper's 5-link wooden object (15.5 cm links, 3 cm wide, 45-degree resolution), every plan
  free of contacts: while the robot turns l3 the human turns l5 the wrong way, so the robot
  replans; later the human undoes part of the reached goal and the robot restores it.
seed: 5
object: {links: 5, orientations: 8, length: 0.155, width: 0.03}
frame: relative
initial: [0, 45, 315, 90, 0]
goal: [0, 0, 90, 270, 45]
planner: builtin
perception: {mode: auto, sigma_deg: 1.0}
human:
  script:
    - {during_step: 2, fraction: 0.5, rotate: {joint: 5, degrees: -45}}
    - {after_goal: 4.0, rotate: {joint: 3, degrees: -90}}
