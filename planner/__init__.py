"""Planning: optimal FOV-constrained DDR paths, heading fields and the global planner."""
