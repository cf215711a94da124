"""What the world is: angles and arcs, exact geometry, the robot, obstacles and walls."""
