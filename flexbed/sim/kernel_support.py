"""Whether a part has a compiled kernel: the error for one that has none, and the opt-out.

Below both :mod:`flexbed.sim.backends` (which picks a loop) and :mod:`flexbed.sim.compiled`
(which builds one), so that neither imports the other to name the error.
"""

from __future__ import annotations

from typing import Any

from flexbed.errors import FlexbedError

__all__ = ["UnsupportedBackendError", "declared_without_kernel"]


class UnsupportedBackendError(FlexbedError):
    """A plant or controller part that has no compiled kernel (names the part)."""


def declared_without_kernel(part: Any, role: str) -> None:
    """Raise :class:`UnsupportedBackendError` if ``part`` declares ``has_kernel = False``."""
    if getattr(part, "has_kernel", True) is False:
        raise UnsupportedBackendError(
            f"{role} {type(part).__name__} declares no compiled kernel; use backend=python"
        )
