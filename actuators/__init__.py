"""Actuator parameter files shipped with flexbed (data only; this module just locates them).

Each ``*.toml`` describes one real actuator (format: docs/actuators.md); ``--set
actuator=NAME`` takes a file name from here (``tree_orange_80``) or a path.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["ACTUATORS_DIR", "actuator_names", "actuator_path"]

ACTUATORS_DIR = Path(__file__).resolve().parent


def actuator_names() -> list[str]:
    """The shipped files, without ``.toml``."""
    return sorted(p.stem for p in ACTUATORS_DIR.glob("*.toml"))


def actuator_path(name: str) -> Path:
    """The file ``name`` (a shipped name, with or without ``.toml``, or a path).

    Raises ``FileNotFoundError`` naming the shipped files.
    """
    for path in (Path(name), ACTUATORS_DIR / name, ACTUATORS_DIR / f"{name}.toml"):
        if path.is_file():
            return path
    raise FileNotFoundError(
        f"no actuator file {name!r}; shipped: {', '.join(actuator_names())} (or give a path)"
    )
