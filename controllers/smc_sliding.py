"""The sliding-mode frame every SMC controller shares (SMC paper, Sections 3–4).

Sliding surface ``s = x2 + λ x1`` (eq. 7), so with the nominal model
(:class:`~controllers.smc_model.OneLinkModel`)::

    ṡ = w(x) + r(x) u + Δ(x),   w = λ x2 − â1 x2 + â2 φ − â3 sin x1,   r = 1,   |Δ| ≤ ρ(x)

Each controller has two one-sided laws, ``v⁺`` for ``s > 0`` and ``v⁻`` for ``s < 0``. Boundary
layer of width ε: they are blended, ``v = ½(1 − σ) v⁺ + ½(1 + σ) v⁻`` with ``σ = sat(s/ε)``
(``σ = sign s`` for ε = 0), which is the discontinuous law for ``|s| ≥ ε`` and continuous
across the layer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from hysteresis import InvalidParameterError, require
from hysteresis.layout import pack

from . import kernels as K
from .base import Controller, ControlStep
from .smc_model import EPSILON, ETA, KAPPA, LAMBDA, OneLinkModel

__all__ = ["INTERNALS", "Choice", "SlidingController"]

_EMPTY = np.zeros(0)

INTERNALS = (
    "s",
    "w",
    "rho",
    "sigma",
    "v",
    "v_rise",
    "v_fall",
    "seg_rise",
    "seg_fall",
    "aim",
    "theta",
    "v_e",
    "f",
)

#: One side's choice: (v, segment code, Θ, v_e, f).
Choice = tuple[float, int, float, float, float]


_NO_LINES: tuple[tuple[float, ...], ...] = ()


@dataclass(frozen=True)
class SlidingController(Controller):
    """Common frame: surface ``s = x2 + λ x1``, the two one-sided laws, the boundary layer.

    Reads ``angle`` (x1) and ``velocity`` (x2), writes ``actuator`` (the command v).
    ``eta`` is the reaching margin added to ρ; ``kappa ≥ 1`` the smallest Θ. The maths is in
    :func:`controllers.kernels.smc_step`; subclasses choose the one-sided law (``kernel_kind``)
    and, for Theorem 3.1, the line tables it searches.
    """

    model: OneLinkModel = field(default_factory=OneLinkModel)
    lam: float = LAMBDA
    epsilon: float = EPSILON
    eta: float = ETA
    kappa: float = KAPPA

    sensors = ("angle", "velocity")
    actuators = ("actuator",)
    internal_names = INTERNALS
    kernel_kind: ClassVar[int] = -1
    #: Fields that reach the kernel through the line tables instead of the parameter vector.
    table_fields: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        name = type(self).__name__
        require(
            math.isfinite(self.lam) and self.lam > 0, f"{name}: need lambda > 0, got {self.lam}"
        )
        require(
            math.isfinite(self.epsilon) and self.epsilon >= 0,
            f"{name}: need epsilon >= 0 (0 = no boundary layer), got {self.epsilon}",
        )
        require(math.isfinite(self.eta) and self.eta > 0, f"{name}: need eta > 0, got {self.eta}")
        require(
            math.isfinite(self.kappa) and self.kappa >= 1,
            f"{name}: need kappa >= 1, got {self.kappa}",
        )
        object.__setattr__(self, "params_vector", pack(self, skip=self.table_fields))
        object.__setattr__(self, "rise_table", _NO_LINES)
        object.__setattr__(self, "fall_table", _NO_LINES)

    def surface(self, x1: float, x2: float) -> tuple[float, float, float, float]:
        """``s``, ``w``, ``r`` and ``ρ̄ = ρ + η`` at the state."""
        return K.sliding_surface(self.params_vector, x1, x2)

    def _side(self, rise: bool, w: float, r: float, rho: float) -> Choice:
        tab = self.rise_table if rise else self.fall_table
        kind, par = self.kernel_kind, self.params_vector
        v, seg, theta, ve, f = K.smc_side(kind, par, tab, rise, w, r, rho)
        if math.isnan(v):  # pragma: no cover - the outer half-lines are always admissible
            raise InvalidParameterError("no admissible segment: the outer slopes must exceed rho_m")
        return (v, int(seg), theta, ve, f)

    def rise(self, w: float, r: float, rho: float) -> Choice:
        """Command for ``s < 0`` (needs ``r u + w ≥ ρ̄``)."""
        return self._side(True, w, r, rho)

    def fall(self, w: float, r: float, rho: float) -> Choice:
        """Command for ``s > 0`` (needs ``r u + w ≤ −ρ̄``)."""
        return self._side(False, w, r, rho)

    def initial_state(self, y0: np.ndarray) -> np.ndarray:
        return _EMPTY

    def step(self, t: float, y: np.ndarray, state: np.ndarray) -> ControlStep:
        w_out = np.empty(K.N_SMC_INTERNALS)
        v = K.smc_step(
            self.kernel_kind, self.params_vector, self.rise_table, self.fall_table,
            float(y[0]), float(y[1]), w_out,
        )  # fmt: skip
        return ControlStep(np.array([v]), state, w_out)
