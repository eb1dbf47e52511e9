"""Simulation: plant, callbacks, models, the closed loop and its backends, sensing."""
