"""MJCF models shipped with flexbed (data only; this module just locates the files)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["MODELS_DIR", "model_path"]

MODELS_DIR = Path(__file__).resolve().parent


def model_path(name: str, file: str = "scene.xml") -> Path:
    """Path of ``mjcf/<name>/<file>``; raises ``FileNotFoundError`` naming the known models."""
    path = MODELS_DIR / name / file
    if not path.is_file():
        known = sorted(p.name for p in MODELS_DIR.iterdir() if (p / "scene.xml").is_file())
        raise FileNotFoundError(f"no MJCF file {name}/{file}; known models: {', '.join(known)}")
    return path
