# Reconstruction of the paper's Case 1 (Fig. 5 is not in the text; see docs/method.md, "The two cases").
name: case1
description: "Paper Case 1: a head-on mover then a crossing mover; conventional FPMPC fails before the second"
start:
  position: [0.0, 0.0]
  theta_r: 0.0
  theta_t: 0.0
goal:
  position: [12.0, 0.0]
  tolerance: 0.3
obstacles:
  - position: [6.0, -0.3]     # O1: comes head-on, slightly below the straight path
    velocity: [-0.25, 0.0]
    radius: 0.3
  - position: [8.0, 5.0]      # O2: crosses the path downwards, reaching it as the robot does
    velocity: [0.0, -0.3]
    radius: 0.3
duration: 60.0
controller:
  fallback: none  # the paper: a failed optimisation ends the run
