name: paper-fig17
description: >-
  Figure 17: the robot's first rotation stops part-way; it waits for the human, who completes the
  rotation and also turns the last link; the robot resumes the plan from the matching state.
seed: 17
object: {links: 3, orientations: 4}
frame: relative
initial: [0, 270, 270]
goal: [0, 90, 90]
planner: builtin
perception: {mode: auto, sigma_deg: 1.0}
robot:
  faults:
    - {kind: stops_partway, motion: 1, fraction: 0.7}
human:
  script:
    - {on_request: 2.0, complete_partial: true}
    - {on_request: 2.0, rotate: {joint: 3, degrees: 90}}
