"""A campaign's arguments and its samples: :class:`CampaignSpec`, the corners and seeded random
draws (:func:`plan_samples`), the scenario's success criterion."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from flexbed import scenarios
from flexbed.deprecation import deprecated_alias
from flexbed.errors import FlexbedError
from flexbed.scenarios import Metrics, Scenario

FORMAT = 1
Backend = Literal["local", "ray"]
Row = dict[str, Any]


class CampaignError(FlexbedError, ValueError):
    """Bad campaign arguments, or an output directory holding a different campaign."""


@dataclass(frozen=True)
class CampaignSpec:
    """Everything that determines a campaign's results (workers and backend do not)."""

    scenario: str
    samples: int
    seed: int = 0
    corners: bool = True
    overrides: tuple[tuple[str, str], ...] = ()
    duration: float | None = None

    def __post_init__(self) -> None:
        if self.samples < 1:
            raise CampaignError(f"need --samples >= 1, got {self.samples}")
        if self.duration is not None and not (math.isfinite(self.duration) and self.duration > 0):
            raise CampaignError(f"need --duration > 0, got {self.duration}")
        object.__setattr__(self, "overrides", tuple(sorted(dict(self.overrides).items())))

    def to_json(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["overrides"] = dict(self.overrides)
        return out

    def target(self) -> Scenario:
        """The scenario this campaign runs (it needs an uncertainty set)."""
        return _scenario_with_uncertainty(self.scenario)

    def plan(self) -> list[Sample]:
        """The samples, in id order (see :func:`plan_samples`; a sweep plans its grid)."""
        return plan_samples(self)


@dataclass(frozen=True)
class Sample:
    """One run of a campaign: ``id`` (corners first), ``kind``, ``name``, seed and overrides."""

    id: int
    kind: Literal["corner", "random"]
    name: str
    seed: int
    overrides: Mapping[str, str]


@dataclass(frozen=True)
class CampaignResult:
    out: Path
    rows: list[Row]
    summary: dict[str, Any]
    complete: bool

    out_dir = deprecated_alias("out", "out_dir")


def _scenario_with_uncertainty(name: str) -> Scenario:
    scenario = scenarios.get(name)
    if scenario.uncertainty is None:
        with_set = [n for n in scenarios.names() if scenarios.get(n).uncertainty is not None]
        raise CampaignError(
            f"scenario '{name}' has no uncertainty set to sample; "
            f"scenarios with one: {', '.join(with_set) or 'none'}"
        )
    return scenario


def sample_seeds(seed: int, n: int) -> list[int]:
    """One int seed per random draw, spawned from ``SeedSequence(seed)``."""
    return [int(child.generate_state(1)[0]) for child in np.random.SeedSequence(seed).spawn(n)]


def plan_samples(spec: CampaignSpec) -> list[Sample]:
    """The campaign's samples in id order: the corners (if on), then the random draws."""
    unc = _scenario_with_uncertainty(spec.scenario).uncertainty
    assert unc is not None
    out: list[Sample] = []
    if spec.corners:
        for name, overrides in unc.corners.items():
            out.append(Sample(len(out), "corner", name, spec.seed, dict(overrides)))
    for i, s in enumerate(sample_seeds(spec.seed, spec.samples)):
        out.append(Sample(len(out), "random", f"random-{i}", s, dict(unc.sample(s))))
    return out


def success_criterion(scenario: Scenario) -> Callable[[Metrics], bool] | None:
    """The scenario's own success test, if it defines one (``success`` on it or its set)."""
    crit = getattr(scenario, "success", None) or getattr(scenario.uncertainty, "success", None)
    return crit if callable(crit) else None


def _finite_or_null(v: Any) -> bool:
    return v is None or (isinstance(v, (int, float)) and math.isfinite(v))
