"""Worst-case lines of an uncertain extended hysteresis (SMC paper, Assumption 2.1, Section 3).

Equivalent-control inputs (nominal line ``j`` delivering ``u = −w/r``)::

    u-form  (t, b):        u = m_j v + c_j        v_e^(j) = −(c_j + w/r)/m_j
    v-form  (r, l, s, i):  u = m_k (v − c_k)      v_e^(k) = c_k − w/(r m_k)

The outer half-lines are written in v-form with ``c_s = v3 − u3/m_s`` (their v-intercept): with
the default reading ``m_s = m_r``, ``m_i = m_l`` they are the continuations of the right/left
lines and carry exactly their uncertainty.

Robustness margins (derivation in ``docs/smc-claims.md``). For ``s < 0`` the sliding condition
with reaching margin η is ``r u + w ≥ ρ + η =: ρ̄`` for every line ``u = m'(v − c')`` or
``u = m' v + c'`` with ``|m' − m| ≤ ρ_m``, ``|c' − c| ≤ ρ_c``. With ``v = v_e + Θ f``, ``Θ ≥ 1``::

    u-form:  f_j = (ρ̄ + r ρ_cj + r ρ_mj |v_e^(j)|) / (r (m_j − ρ_mj))
    v-form:  f_k = ρ_ck + (ρ̄ + r ρ_mk |v_e^(k) − c_k|) / (r (m_k − ρ_mk))

and ``v = v_e − Θ f`` for ``s > 0`` by symmetry. A line with ``m_j ≤ ρ_mj`` (e.g. the flat
top/bottom of backlash and dead zone) is never used.

Where the line holds. The margin bounds ``u`` only if the operating point at ``v`` is on (or
bounded by) that line for every parameter set in the box. Rising inputs need a *lower* bound of
the characteristic, falling inputs an *upper* one; the rising boundary (i, b, r, s) is the lower
envelope of every admissible state, the falling boundary (s, t, l, i) the upper envelope.
``domain="segment"`` (the literal reading of eq. 11) requires ``v`` inside the segment's range
for every parameter set: ``[lo^max, hi^min]`` of its end corners. ``domain="bound"`` requires
only that the line bound the characteristic on the needed side there (e.g. the right line is a
lower bound on ``[v4, ∞)`` when ``m_s ≥ m_r``), which keeps the right/left lines usable when
their worst-case segment ranges are empty.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from hysteresis import ExtendedHysteresis, InvalidParameterError, Segment, require

from . import kernels as K
from .smc_model import DELTA_C, DELTA_M

__all__ = ["C_PARAMS", "M_PARAMS", "Domain", "HysteresisBounds", "LineBound", "Outer"]

Domain = Literal["segment", "bound"]
Outer = Literal["tied", "free"]

_INF = math.inf

M_PARAMS = ("m_t", "m_b", "m_r", "m_l")
C_PARAMS = ("c_t", "c_b", "c_r", "c_l")


@dataclass(frozen=True)
class LineBound:
    """A line of the characteristic with uncertain slope and intercept.

    ``form="u"``: ``u = m v + c``; ``form="v"``: ``u = m (v − c)``. ``|Δm| ≤ rho_m``,
    ``|Δc| ≤ rho_c``.
    """

    segment: Segment
    form: Literal["u", "v"]
    m: float
    c: float
    rho_m: float
    rho_c: float

    @property
    def usable(self) -> bool:
        """A line whose slope may vanish cannot carry a robust margin."""
        return self.m - self.rho_m > 0.0

    @property
    def form_code(self) -> float:
        return K.FORM_U if self.form == "u" else K.FORM_V

    def v_e(self, u: float) -> float:
        """Nominal input delivering ``u`` (the equivalent control for ``u = −w/r``)."""
        return K.line_v_e(self.form_code, self.m, self.c, u)

    def margin(self, v_e: float, rho: float, r: float = 1.0) -> float:
        """``f`` such that ``v_e ± Θ f`` (Θ ≥ 1) gives ``±(r u + w) ≥ rho`` for every line
        within the bounds."""
        return K.line_margin(self.form_code, self.m, self.c, self.rho_m, self.rho_c, v_e, rho, r)


@dataclass(frozen=True)
class HysteresisBounds:
    """Nominal extended hysteresis and its uncertainty box (Assumption 2.1).

    Every slope and intercept may be scaled by a factor in ``[1 − δ, 1 + δ]`` (``delta_m`` for
    the slopes, ``delta_c`` for the intercepts ``c_t, c_b, c_r, c_l``). ``outer="tied"`` keeps
    ``m_s = m_r``, ``m_i = m_l`` (the default reading); ``"free"`` perturbs ``m_s``, ``m_i``
    independently. Worst-case corner abscissae ``v_k^min``, ``v_k^max`` and the outer lines'
    intercept bounds are taken over the box's vertices (each is a linear-fractional function of
    every single parameter, hence monotone in it, so the extremes are at vertices).

    ``structure="backlash"`` keeps the backlash structure under perturbation: one slope
    ``m_r = m_l = m_s = m_i`` and the intercepts ``c_r, c_l`` are uncertain; the flat lines
    ``u = ±c_t`` (placed outside the operating range) are not.
    """

    nominal: ExtendedHysteresis = field(default_factory=ExtendedHysteresis)
    delta_m: float = DELTA_M
    delta_c: float = DELTA_C
    outer: Outer = "tied"
    structure: Literal["extended", "backlash"] = "extended"

    def __post_init__(self) -> None:
        name = "HysteresisBounds"
        for key in ("delta_m", "delta_c"):
            value = getattr(self, key)
            require(
                math.isfinite(value) and 0 <= value < 1,
                f"{name}: need 0 <= {key} < 1, got {key}={value}",
            )
        require(self.outer in ("tied", "free"), f"{name}: outer must be tied or free")
        h = self.nominal
        require(
            self.structure in ("extended", "backlash"),
            f"{name}: structure must be extended or backlash, got {self.structure!r}",
        )
        if self.structure == "backlash":
            require(
                h.m_t == h.m_b == 0
                and h.m_l == h.m_r == h.slope_s == h.slope_i
                and h.c_b == -h.c_t,
                f"{name}: structure='backlash' needs a backlash nominal (m_t = m_b = 0, one "
                "slope, c_b = −c_t)",
            )
        if self.outer == "tied":
            require(
                h.slope_s == h.m_r and h.slope_i == h.m_l,
                f"{name}: outer='tied' needs m_s = m_r and m_i = m_l, got m_s={h.slope_s}, "
                f"m_i={h.slope_i}",
            )
        vs = []
        try:
            for p in self.vertices():
                vs.append(p)
        except InvalidParameterError as exc:
            raise InvalidParameterError(
                f"{name}: the uncertainty box (delta_m={self.delta_m}, delta_c={self.delta_c}) "
                f"contains parameter sets that are not a hysteresis quadrilateral: {exc}"
            ) from None
        corners = np.array([[p.corners[f"P{k}"][0] for k in (1, 2, 3, 4)] for p in vs])
        slopes = {k: np.array([_slope(p, k) for p in vs]) for k in (*M_PARAMS, "m_s", "m_i")}

        def outer_line(seg: Segment, corner: str, key: str) -> LineBound:
            """The outer half-line from ``corner`` in v-form, with its worst case over the box."""
            m, nu = _slope(h, key), _v_intercept(h, corner, key)
            nus = np.array([_v_intercept(p, corner, key) for p in vs])
            rho_m = float(np.max(np.abs(slopes[key] - m)))
            return LineBound(seg, "v", m, nu, rho_m, float(np.max(np.abs(nus - nu))))

        dm, dc = self.delta_m, self.delta_c
        lines = {
            Segment.TOP: LineBound(Segment.TOP, "u", h.m_t, h.c_t, dm * h.m_t, dc * abs(h.c_t)),
            Segment.BOTTOM: LineBound(
                Segment.BOTTOM, "u", h.m_b, h.c_b, dm * h.m_b, dc * abs(h.c_b)
            ),
            Segment.RIGHT: LineBound(Segment.RIGHT, "v", h.m_r, h.c_r, dm * h.m_r, dc * abs(h.c_r)),
            Segment.LEFT: LineBound(Segment.LEFT, "v", h.m_l, h.c_l, dm * h.m_l, dc * abs(h.c_l)),
            Segment.OUTER_S: outer_line(Segment.OUTER_S, "P3", "m_s"),
            Segment.OUTER_I: outer_line(Segment.OUTER_I, "P4", "m_i"),
        }
        lo = corners.min(axis=0)
        hi = corners.max(axis=0)
        object.__setattr__(self, "_lines", lines)
        object.__setattr__(self, "_vmin", tuple(float(x) for x in lo))
        object.__setattr__(self, "_vmax", tuple(float(x) for x in hi))
        object.__setattr__(
            self,
            "_slope_order",
            {
                "s>=r": bool(np.all(slopes["m_s"] >= slopes["m_r"])),
                "s>=b": bool(np.all(slopes["m_s"] >= slopes["m_b"])),
                "i>=l": bool(np.all(slopes["m_i"] >= slopes["m_l"])),
                "i>=t": bool(np.all(slopes["m_i"] >= slopes["m_t"])),
            },
        )
        object.__setattr__(
            self, "_domains", {d: self._make_domains(d) for d in ("segment", "bound")}
        )

    # -- the box -------------------------------------------------------------------------------
    @property
    def perturbed_names(self) -> tuple[str, ...]:
        """Parameters the box perturbs (``m_s``, ``m_i`` only when ``outer="free"``)."""
        if self.structure == "backlash":
            return ("m_r", "c_r", "c_l")
        extra = ("m_s", "m_i") if self.outer == "free" else ()
        return (*M_PARAMS, *extra, *C_PARAMS)

    def delta(self, name: str) -> float:
        return self.delta_c if name.startswith("c_") else self.delta_m

    def perturb(self, factors: Mapping[str, float]) -> ExtendedHysteresis:
        """The hysteresis with each named parameter multiplied by its factor (others nominal);
        factors must lie in ``[1 − δ, 1 + δ]``."""
        h = self.nominal
        changes: dict[str, float | None] = {}
        for key, fac in factors.items():
            require(key in self.perturbed_names, f"perturb: {key} is not perturbed by the box")
            d = self.delta(key)
            require(
                1 - d - 1e-12 <= fac <= 1 + d + 1e-12,
                f"perturb: factor {key}={fac} outside [1 − {d}, 1 + {d}]",
            )
            changes[key] = _slope(h, key) * fac
        if self.structure == "backlash":
            return ExtendedHysteresis.backlash(
                changes.get("m_r", h.m_r), changes.get("c_r", h.c_r), changes.get("c_l", h.c_l),
                u_max=h.c_t,
            )  # fmt: skip
        if self.outer == "tied":
            changes["m_s"] = None
            changes["m_i"] = None
        return replace(h, **changes)

    def vertices(self) -> Iterator[ExtendedHysteresis]:
        """Every vertex of the uncertainty box (parameters with a zero value stay zero)."""
        names = [n for n in self.perturbed_names if getattr(self.nominal, n) != 0]
        for signs in itertools.product((-1.0, 1.0), repeat=len(names)):
            yield self.perturb(
                {n: 1 + s * self.delta(n) for n, s in zip(names, signs, strict=True)}
            )

    # -- worst-case geometry --------------------------------------------------------------------
    def v_min(self, k: int) -> float:
        """Smallest abscissa of corner ``P_k`` over the box."""
        return self._vmin[k - 1]

    def v_max(self, k: int) -> float:
        """Largest abscissa of corner ``P_k`` over the box."""
        return self._vmax[k - 1]

    def line(self, segment: Segment) -> LineBound:
        return self._lines[Segment(segment)]

    def _make_domains(self, mode: Domain) -> dict[str, dict[Segment, tuple[float, float]]]:
        v1n, v1x = self.v_min(1), self.v_max(1)
        v2n, v2x = self.v_min(2), self.v_max(2)
        v3n, v3x = self.v_min(3), self.v_max(3)
        v4n, v4x = self.v_min(4), self.v_max(4)
        order = self._slope_order
        if mode == "segment":
            rise = {
                Segment.OUTER_I: (-_INF, v4n),
                Segment.BOTTOM: (v4x, v2n),
                Segment.RIGHT: (v2x, v3n),
                Segment.OUTER_S: (v3x, _INF),
            }
            fall = {
                Segment.OUTER_S: (v3x, _INF),
                Segment.TOP: (v1x, v3n),
                Segment.LEFT: (v4x, v1n),
                Segment.OUTER_I: (-_INF, v4n),
            }
        else:
            rise = {
                Segment.OUTER_I: (-_INF, v4n),
                Segment.BOTTOM: (v4x, _INF if order["s>=b"] else v3n),
                Segment.RIGHT: (v4x, _INF if order["s>=r"] else v3n),
                Segment.OUTER_S: (v3x, _INF),
            }
            fall = {
                Segment.OUTER_S: (v3x, _INF),
                Segment.TOP: (-_INF if order["i>=t"] else v4x, v3n),
                Segment.LEFT: (-_INF if order["i>=l"] else v4x, v3n),
                Segment.OUTER_I: (-_INF, v4n),
            }
        return {"rise": rise, "fall": fall}

    def domains(self, mode: Domain, side: Literal["rise", "fall"]) -> dict[Segment, tuple]:
        """``{segment: (lo, hi)}``: where each line of the rising/falling boundary may be used."""
        return self._domains[mode][side]

    def describe(self) -> dict[str, float]:
        """Worst-case corner abscissae and line uncertainties (for reports)."""
        out: dict[str, float] = {}
        for k in (1, 2, 3, 4):
            out[f"v{k}_min"], out[f"v{k}_max"] = self.v_min(k), self.v_max(k)
        for seg, ln in self._lines.items():
            out[f"rho_m_{seg.name.lower()}"] = ln.rho_m
            out[f"rho_c_{seg.name.lower()}"] = ln.rho_c
        return out


def _slope(h: ExtendedHysteresis, key: str) -> float:
    """Parameter ``key`` of ``h``, with the outer slopes in effect for ``m_s``, ``m_i``."""
    if key == "m_s":
        return h.slope_s
    if key == "m_i":
        return h.slope_i
    return float(getattr(h, key))


def _v_intercept(h: ExtendedHysteresis, corner: str, key: str) -> float:
    """``c = v − u/m`` of the line of slope ``key`` through ``corner`` (``u = m (v − c)``)."""
    v, u = h.corners[corner]
    return v - u / _slope(h, key)
