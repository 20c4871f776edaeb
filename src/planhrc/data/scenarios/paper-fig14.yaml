name: paper-fig14
description: >-
  The paper's 3-4 problem (Figures 14-15): three links, 90-degree resolution, carried out by the
  dual-arm robot with no human intervention.
seed: 14
object: {links: 3, orientations: 4}
frame: relative
initial: [0, 90, 270]
goal: [0, 0, 90]
formulation: relative
planner: builtin
perception: {mode: auto, sigma_deg: 1.0}
