"""Metric helpers shared by the scenarios."""

from __future__ import annotations

import numpy as np

__all__ = ["time_to_band"]


def time_to_band(t: np.ndarray, err: np.ndarray, band: float) -> float | None:
    """First time after which ``|err| < band`` for good; ``None`` if the last sample is outside.

    ``t[0]`` when the error never leaves the band.
    """
    outside = np.flatnonzero(np.abs(err) >= band)
    if len(outside) == 0:
        return float(t[0])
    last = outside[-1]
    return None if last == len(t) - 1 else float(t[last + 1])
