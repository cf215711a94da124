# Reconstruction of the paper's Case 2 (Fig. 5 is not in the text; see docs/method.md, "The two cases").
name: case2
description: "Paper Case 2: through the gap between two slow movers, then behind a crosser before the goal"
start:
  position: [0.0, 0.0]
  theta_r: 0.0
  theta_t: 0.0
goal:
  position: [12.0, 0.0]
  tolerance: 0.3
obstacles:
  - position: [3.83, 0.54]    # O1: with O2, a slow pair drifting ahead; the gap between them
    velocity: [0.066, 0.013]  #     (0.86 m when the robot is in it) is narrower than the robot's width
    radius: 0.3
  - position: [3.66, -0.91]   # O2
    velocity: [0.066, 0.013]
    radius: 0.3
  - position: [8.05, 3.96]    # O3: crosses the path downwards
    velocity: [0.0, -0.25]
    radius: 0.3
  - position: [8.63, -1.93]   # O4: drifts down below the path
    velocity: [0.0, -0.06]
    radius: 0.3
duration: 60.0
controller:
  fallback: none  # the paper: a failed optimisation ends the run
