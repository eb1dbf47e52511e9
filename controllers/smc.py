"""Sliding-mode control through an uncertain extended hysteresis (SMC paper, Sections 3–5).

Plant (paper eq. 1–2 specialised to the one-link example, eq. 11)::

    ẋ1 = x2,   ẋ2 = −a1 x2 + a2 φ(x) − a3 sin x1 + u,   u = f(v)   (extended hysteresis)

The controller writes the command ``v``; the actuator delivers ``u``. Sliding surface
``s = x2 + λ x1`` (eq. 7), so with nominal ``â_i``::

    ṡ = w(x) + r(x) u + Δ(x),   w = λ x2 − â1 x2 + â2 φ − â3 sin x1,   r = 1,
    |Δ| ≤ ρ(x) = δ_a (â1 |x2| + â2 |φ| + â3 |sin x1|)        (|Δa_i| ≤ δ_a â_i)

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

Θ rule (Theorem 3.1). For ``s < 0`` each usable line of the rising boundary gets the smallest
admissible ``Θ_j = max{κ, (lo_j − v_e^(j))/f_j}``; it is a candidate if then
``v_j = v_e^(j) + Θ_j f_j ≤ hi_j``. The candidate with the smallest ``v`` wins (for the
segment domain this is the paper's order i, b, r, else s). For ``s > 0`` mirror: the falling
boundary, ``Θ_j = max{κ, (v_e^(j) − hi_j)/f_j}``, largest ``v``. Lemma 3.1 uses only s (rising)
and i (falling), i.e. ``v ≥ v3^max`` and ``v ≤ v4^min``.

Boundary layer of width ε: the two one-sided laws are blended,
``v = ½(1 − σ) v⁺ + ½(1 + σ) v⁻`` with ``σ = sat(s/ε)`` (``σ = sign s`` for ε = 0), which is
the discontinuous law for ``|s| ≥ ε`` and continuous across the layer.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace
from typing import ClassVar, Literal

import numpy as np

from hysteresis import ExtendedHysteresis, InvalidParameterError, Segment, require
from hysteresis.layout import choices, pack

from . import kernels as K
from .base import Controller, ControlStep

__all__ = [
    "BacklashSMC",
    "ClassicSMC",
    "DeadZoneSMC",
    "HysteresisBounds",
    "Lemma31SMC",
    "LineBound",
    "OneLinkModel",
    "PhiKind",
    "PhiTerm",
    "SlidingController",
    "Theorem31SMC",
    "phi",
]

PhiKind = Literal["x1cos", "x2sqcos", "none"]
Domain = Literal["segment", "bound"]
Outer = Literal["tied", "free"]

_EMPTY = np.zeros(0)
_INF = math.inf
NO_SEGMENT = -1

M_PARAMS = ("m_t", "m_b", "m_r", "m_l")
C_PARAMS = ("c_t", "c_b", "c_r", "c_l")


#: The SMC paper's Section 5 design, the defaults of the controllers, the uncertainty box and
#: the scenarios (flexbed.scenarios.smc): surface slope λ, boundary layer ε, reaching margin η,
#: smallest Θ κ, and the relative bounds δ_a (plant a_i), δ_m (slopes), δ_c (intercepts).
LAMBDA, EPSILON, ETA, KAPPA = 7.0, 0.05, 0.2, 1.0
DELTA_A, DELTA_M, DELTA_C = 0.25, 0.15, 0.35


def phi_code(kind: PhiKind) -> float:
    """Kernel code of a φ kind (its index among :data:`PhiKind`'s choices)."""
    return float(choices(OneLinkModel, "phi").index(kind))


def phi(kind: PhiKind, x1: float, x2: float) -> float:
    """The paper's illegible middle term: ``x1 cos x1``, ``x2² cos x1`` or 0."""
    return K.phi_term(phi_code(kind), x1, x2)


@dataclass(frozen=True)
class PhiTerm:
    """``φ(x1, x2)`` of one kind as a callable (the plant's generalized force ``a2 φ``)."""

    kind: PhiKind

    def __post_init__(self) -> None:
        object.__setattr__(self, "code", phi_code(self.kind))

    def __call__(self, x1: float, x2: float) -> float:
        return K.phi_term(self.code, x1, x2)


@dataclass(frozen=True)
class OneLinkModel:
    """Nominal one-link model of eq. (11) as the controller knows it, and its uncertainty.

    ``a1 = 1/T``, ``a2 = m a``, ``a3 = m g a`` (T = 1 s, m = 1 kg, a = 3.5 m); every ``a_i``
    may deviate by ``delta_a·a_i``.
    """

    a1: float = 1.0
    a2: float = 3.5
    a3: float = 9.81 * 3.5
    phi: PhiKind = "x1cos"
    delta_a: float = DELTA_A

    def __post_init__(self) -> None:
        for name in ("a1", "a2", "a3", "delta_a"):
            value = getattr(self, name)
            require(
                math.isfinite(value) and value >= 0,
                f"OneLinkModel: need {name} >= 0, got {value}",
            )
        require(
            self.phi in ("x1cos", "x2sqcos", "none"),
            f"OneLinkModel: phi must be x1cos, x2sqcos or none, got {self.phi!r}",
        )
        object.__setattr__(self, "params_vector", pack(self))

    def drift(self, x1: float, x2: float) -> tuple[float, float]:
        """Nominal ``ẋ2`` without input, and the bound ``ρ`` on its deviation."""
        return K.one_link_drift(self.params_vector, 0, x1, x2)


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
        nu_s = np.array([p.corners["P3"][0] - p.corners["P3"][1] / p.slope_s for p in vs])
        nu_i = np.array([p.corners["P4"][0] - p.corners["P4"][1] / p.slope_i for p in vs])
        nom_nu_s = h.corners["P3"][0] - h.corners["P3"][1] / h.slope_s
        nom_nu_i = h.corners["P4"][0] - h.corners["P4"][1] / h.slope_i
        slopes = {k: np.array([_slope(p, k) for p in vs]) for k in (*M_PARAMS, "m_s", "m_i")}
        dm, dc = self.delta_m, self.delta_c
        lines = {
            Segment.TOP: LineBound(Segment.TOP, "u", h.m_t, h.c_t, dm * h.m_t, dc * abs(h.c_t)),
            Segment.BOTTOM: LineBound(
                Segment.BOTTOM, "u", h.m_b, h.c_b, dm * h.m_b, dc * abs(h.c_b)
            ),
            Segment.RIGHT: LineBound(Segment.RIGHT, "v", h.m_r, h.c_r, dm * h.m_r, dc * abs(h.c_r)),
            Segment.LEFT: LineBound(Segment.LEFT, "v", h.m_l, h.c_l, dm * h.m_l, dc * abs(h.c_l)),
            Segment.OUTER_S: LineBound(
                Segment.OUTER_S,
                "v",
                h.slope_s,
                nom_nu_s,
                float(np.max(np.abs(slopes["m_s"] - h.slope_s))),
                float(np.max(np.abs(nu_s - nom_nu_s))),
            ),
            Segment.OUTER_I: LineBound(
                Segment.OUTER_I,
                "v",
                h.slope_i,
                nom_nu_i,
                float(np.max(np.abs(slopes["m_i"] - h.slope_i))),
                float(np.max(np.abs(nu_i - nom_nu_i))),
            ),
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


# ----------------------------------------------------------------------------- controllers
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
    boundary with the Θ rule and worst-case margins (module doc)."""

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


@dataclass(frozen=True)
class ClassicSMC(SlidingController):
    """Baseline that ignores the hysteresis, assuming a linear actuator ``u = gain·v``:
    ``v = (−w − κ ρ̄ sat(s/ε)) / (r gain)``."""

    gain: float = 1.0
    kernel_kind: ClassVar[int] = K.SMC_CLASSIC

    def __post_init__(self) -> None:
        super().__post_init__()
        require(math.isfinite(self.gain) and self.gain > 0, "ClassicSMC: need gain > 0")


#: The nominal actuator whose lines the backlash and dead-zone laws default to.
_NOMINAL = ExtendedHysteresis()


@dataclass(frozen=True)
class BacklashSMC(SlidingController):
    """Backlash law (Remark 2.1, the paper's reduction to its ref. [3]).

    Backlash ``u = m (v − c_r)`` while rising, ``u = m (v − c_l)`` while falling, with
    ``|Δm| ≤ rho_m``, ``|Δc_k| ≤ rho_ck``::

        s < 0:  v = c_r − w/(r m) + κ f_r,   s > 0:  v = c_l − w/(r m) − κ f_l,
        f_k = rho_ck + (ρ̄ + ρ_m |w|/m) / (r (m − rho_m)).
    """

    slope: float = _NOMINAL.m_r
    c_r: float = _NOMINAL.c_r
    c_l: float = _NOMINAL.c_l
    rho_m: float = 0.75
    rho_cr: float = 0.35
    rho_cl: float = 0.35
    kernel_kind: ClassVar[int] = K.SMC_BACKLASH

    def __post_init__(self) -> None:
        super().__post_init__()
        require(
            self.slope - self.rho_m > 0 and min(self.rho_m, self.rho_cr, self.rho_cl) >= 0,
            f"BacklashSMC: need slope > rho_m >= 0 and rho_c >= 0, got slope={self.slope}, "
            f"rho_m={self.rho_m}",
        )


@dataclass(frozen=True)
class DeadZoneSMC(SlidingController):
    """Dead-zone law (Remark 2.1): ``u = m_r (v − c_r)`` for ``v ≥ c_r``, 0 between,
    ``m_l (v − c_l)`` for ``v ≤ c_l``, with bounds ``rho_m*``, ``rho_c*``.

    For ``s < 0`` the right branch ``v = max{c_r − w/(r m_r) + κ f_r, c_r + rho_cr}`` (outside
    every dead band), unless the left branch ``c_l − w/(r m_l) + κ f_l`` already lies left of
    ``c_l − rho_cl`` (a negative ``u`` suffices); ``f_k`` as in the v-form margin. Mirror for
    ``s > 0``.
    """

    m_r: float = _NOMINAL.m_r
    m_l: float = _NOMINAL.m_l
    c_r: float = _NOMINAL.c_r
    c_l: float = _NOMINAL.c_l
    rho_mr: float = 0.75
    rho_ml: float = 1.2
    rho_cr: float = 0.35
    rho_cl: float = 0.35
    kernel_kind: ClassVar[int] = K.SMC_DEADZONE

    def __post_init__(self) -> None:
        super().__post_init__()
        require(
            self.m_r > self.rho_mr >= 0 and self.m_l > self.rho_ml >= 0,
            "DeadZoneSMC: need m_k > rho_mk >= 0",
        )
