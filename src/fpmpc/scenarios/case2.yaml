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
  - position: [4.63, 0.35]    # O1: with O2, a slow pair ahead that drifts apart; the gap between
    velocity: [0.029, 0.055]  #     them (0.91 m when the robot is in it) is narrower than its width
    radius: 0.3
  - position: [4.38, -0.65]   # O2
    velocity: [0.029, 0.002]
    radius: 0.3
  - position: [7.63, 3.85]    # O3: crosses the path downwards
    velocity: [0.0, -0.26]
    radius: 0.3
  - position: [8.17, -1.77]   # O4: drifts down below the path
    velocity: [0.0, -0.06]
    radius: 0.3
duration: 60.0
controller:
  fallback: none  # the paper: a failed optimisation ends the run
