"""The scenario registry: every scenario flexbed can run, by name."""

from __future__ import annotations

import sys

from flexbed.errors import UnknownScenarioError
from flexbed.scenarios import arm, excitation, joint, robot, smc, vts
from flexbed.scenarios.base import Metrics, Scenario, Setup

__all__ = ["REGISTRY", "Metrics", "Scenario", "Setup", "get", "names"]

REGISTRY: dict[str, Scenario] = {
    s.name: s
    for s in (*joint.SCENARIOS, *smc.SCENARIOS, *vts.SCENARIOS, *arm.SCENARIOS, *robot.SCENARIOS)
} | {s.name: s for s in excitation.SCENARIOS}


def names() -> list[str]:
    return sorted(REGISTRY)


def get(name: str) -> Scenario:
    try:
        return REGISTRY[name]
    except KeyError:
        raise UnknownScenarioError(
            f"unknown scenario '{name}'; run 'flexbed list' to see them: {', '.join(names())}"
        ) from None


class _Registry(type(sys.modules[__name__])):
    """This module, callable: ``flexbed.scenarios()`` is :func:`names`."""

    def __call__(self) -> list[str]:
        return names()


sys.modules[__name__].__class__ = _Registry
