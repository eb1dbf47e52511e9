"""Theorem 3.1 and Lemma 3.1 of the SMC paper: segment selection with the Θ rule.

Θ rule (Theorem 3.1). For ``s < 0`` each usable line of the rising boundary
(:mod:`controllers.smc_bounds`) gets the smallest admissible ``Θ_j = max{κ, (lo_j − v_e^(j))/f_j}``;
it is a candidate if then ``v_j = v_e^(j) + Θ_j f_j ≤ hi_j``. The candidate with the smallest
``v`` wins (for the segment domain this is the paper's order i, b, r, else s). For ``s > 0``
mirror: the falling boundary, ``Θ_j = max{κ, (v_e^(j) − hi_j)/f_j}``, largest ``v``. Lemma 3.1
uses only s (rising) and i (falling), i.e. ``v ≥ v3^max`` and ``v ≤ v4^min``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import ClassVar

from hysteresis import Segment, require

from . import kernels as K
from .smc_bounds import Domain, HysteresisBounds
from .smc_sliding import SlidingController

__all__ = ["Lemma31SMC", "Theorem31SMC", "line_table"]


def line_table(
    bounds: HysteresisBounds,
    segments: tuple[Segment, ...],
    domains: Mapping[Segment, tuple[float, float]],
) -> tuple[tuple[float, ...], ...]:
    """The usable lines of ``segments`` in order, as kernel rows (``K.LINE_ROW``)."""
    rows = []
    for seg in segments:
        ln = bounds.line(seg)
        if ln.usable:
            lo, hi = domains[seg]
            rows.append(
                (float(seg), ln.form_code, ln.m, ln.c, ln.rho_m, ln.rho_c, float(lo), float(hi))
            )
    return tuple(rows)


@dataclass(frozen=True)
class Theorem31SMC(SlidingController):
    """Theorem 3.1: segment selection along the rising (i, b, r, s) / falling (s, t, l, i)
    boundary with the Θ rule (module doc) and the worst-case margins of
    :mod:`controllers.smc_bounds`."""

    bounds: HysteresisBounds = field(default_factory=HysteresisBounds)
    domain: Domain = "segment"

    _RISE = (Segment.OUTER_I, Segment.BOTTOM, Segment.RIGHT, Segment.OUTER_S)
    _FALL = (Segment.OUTER_S, Segment.TOP, Segment.LEFT, Segment.OUTER_I)
    kernel_kind: ClassVar[int] = K.SMC_THEOREM
    table_fields: ClassVar[tuple[str, ...]] = ("bounds", "domain")

    def __post_init__(self) -> None:
        super().__post_init__()
        require(
            self.domain in ("segment", "bound"),
            f"{type(self).__name__}: domain must be segment or bound, got {self.domain!r}",
        )
        for seg in (Segment.OUTER_S, Segment.OUTER_I):
            require(
                self.bounds.line(seg).usable,
                f"{type(self).__name__}: outer slope {seg.name} may vanish within its bounds",
            )
        b = self.bounds
        rise = line_table(b, self._RISE, b.domains(self.domain, "rise"))
        fall = line_table(b, self._FALL, b.domains(self.domain, "fall"))
        object.__setattr__(self, "rise_table", rise)
        object.__setattr__(self, "fall_table", fall)


@dataclass(frozen=True)
class Lemma31SMC(Theorem31SMC):
    """Lemma 3.1: outer half-lines only, ``v ≥ v3^max`` (s < 0) or ``v ≤ v4^min`` (s > 0)."""

    _RISE = (Segment.OUTER_S,)
    _FALL = (Segment.OUTER_I,)
