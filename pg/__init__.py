"""Walking pattern generator: the Herdt linear MPC driven by a heading field."""
