"""flexbed: a MuJoCo testbed for flexible robot joints with hysteresis.

The Python API (:mod:`flexbed.api`): ``flexbed.run(...)``, ``flexbed.scenarios()``,
``flexbed.params(name)``; imported on first use, so that ``import flexbed`` stays light.
"""

__version__ = "0.1.0"

__all__ = ["Result", "__version__", "params", "run", "scenarios"]


def __getattr__(name: str):
    if name in ("run", "params", "Result"):
        from flexbed import api

        return getattr(api, name)
    if name == "scenarios":  # the registry module, callable as flexbed.scenarios()
        import importlib

        return importlib.import_module(".scenarios", __name__)
    raise AttributeError(f"module 'flexbed' has no attribute '{name}'")
