"""How a run unfolds: the closed loop, true obstacle motion, sensing, metrics."""
