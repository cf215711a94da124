# Reconstruction of the paper's Case 2 (Fig. 5 is not in the text; see docs/method.md, "The two cases").
name: case2
description: "Paper Case 2: two movers closing a gap, then a crosser and a blocker before the goal"
start:
  position: [0.0, 0.0]
  theta_r: 0.0
  theta_t: 0.0
goal:
  position: [12.0, 0.0]
  tolerance: 0.3
obstacles:
  - position: [4.0, 1.2]      # O1: drifts down towards the path
    velocity: [0.0, -0.1]
    radius: 0.3
  - position: [4.5, -0.5]     # O2: drifts up; O1 and O2 leave a gap narrower than the robot's width
    velocity: [0.0, 0.1]
    radius: 0.3
  - position: [8.0, 3.0]      # O3: crosses the path downwards
    velocity: [0.0, -0.25]
    radius: 0.3
  - position: [9.0, -1.5]     # O4: drifts away below the path; the O3-O4 gap widens
    velocity: [0.0, -0.1]
    radius: 0.3
duration: 60.0
controller:
  fallback: none  # the paper: a failed optimisation ends the run
