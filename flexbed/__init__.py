"""flexbed: a MuJoCo testbed for flexible robot joints with hysteresis."""

__version__ = "0.1.0"
