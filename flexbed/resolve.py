"""From a scenario name and ``--set`` overrides to its validated parameters.

The overrides carry two run options besides the scenario's parameters: ``backend=…`` (the loop
to run, :mod:`flexbed.sim.backends`) and :data:`OVERRIDE_KEY` (a controller plug-in's import
path, :mod:`flexbed.plugins`). This module splits them off and applies the rest; it sits below
both :mod:`flexbed.plugins` and :mod:`flexbed.runner`, so neither imports the other to do it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

from flexbed import scenarios
from flexbed.errors import OverrideError
from flexbed.overrides import apply_overrides
from flexbed.sim.backends import BACKENDS, DEFAULT_BACKEND

__all__ = ["OVERRIDE_KEY", "duration_note_for", "resolve", "split_backend", "split_plugin"]

#: The reserved override key that carries a plug-in's import path through a run's overrides.
OVERRIDE_KEY = "controller_plugin"


def split_backend(overrides: Mapping[str, str] | None) -> tuple[str, dict[str, str]]:
    """``backend=auto|python|hybrid|compiled`` is a run option, not a scenario parameter
    (:mod:`flexbed.sim.backends`)."""
    rest = dict(overrides or {})
    backend = rest.pop("backend", DEFAULT_BACKEND)
    if backend not in BACKENDS:
        raise OverrideError(f"bad value backend={backend!r}; choose one of {', '.join(BACKENDS)}")
    return backend, rest


def split_plugin(overrides: Mapping[str, str] | None) -> tuple[str | None, dict[str, str]]:
    """The plug-in import path carried in ``overrides`` (or None) and the other overrides."""
    rest = dict(overrides or {})
    return rest.pop(OVERRIDE_KEY, None) or None, rest


def resolve(
    scenario: str, overrides: Mapping[str, str] | None = None, duration: float | None = None
):
    """The registered scenario ``scenario`` and its validated parameters after ``overrides``
    (and ``--duration``)."""
    found = scenarios.get(scenario)
    _, rest = split_backend(overrides)
    _, rest = split_plugin(rest)
    params = apply_overrides(found.defaults, rest)
    if duration is not None:
        params = dataclasses.replace(params, duration=duration)
    return found, params


def duration_note_for(
    scenario: str, overrides: Mapping[str, str] | None, duration: float | None
) -> str | None:
    """The note of a ``--duration`` that is not a whole number of the scenario's steps (None
    if it is, or if no duration is given); for the commands that run a scenario many times."""
    from flexbed.limits import check_work, duration_note

    if duration is None:
        return None
    _, params = resolve(scenario, overrides, duration)
    dt = getattr(params, "dt", None)
    if not dt:
        return None
    return duration_note(duration, check_work(duration, dt, max_steps=None), dt)
