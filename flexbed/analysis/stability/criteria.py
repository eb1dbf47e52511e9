"""Absolute-stability criteria (Popov / circle), VTS paper Section V.

F is G (loop of the cubic γ) or s·G (loop of the hysteresis δ), built from the linear part
``A, b, c`` of :mod:`flexbed.analysis.stability.model`; the results also carry the
eigenvalues and the controllability/observability of (A, b, c).

Popov (38): find σ > 0 with Re[(1 + jωσ) F(jω)] + 1/k2 > 0 for all ω ≥ 0, i.e. on the Popov
plot X = Re F, Y = ω Im F every point lies right of the line X − σY + 1/k2 = 0 (slope 1/σ
through −1/k2). For each ω this is linear in σ, so the admissible σ form the interval

    σ_lo = sup_{Y<0} (X + 1/k2)/Y  <  σ  <  σ_hi = inf_{Y>0} (X + 1/k2)/Y,

evaluated on a log grid ω ∈ [span⁻¹·min|λ|, span·max|λ|] (``points_per_decade`` points per
decade), each grid extremum refined by bounded scalar minimisation in log ω (x-tolerance 1e-12),
plus the exact ω → 0 and ω → ∞ limits from the Taylor coefficients F(s) = Σ Fₙ sⁿ
(Fₙ = −c_Fᵀ A^{−(n+1)} b) and the Markov parameters F(s) = d + Σ Mₙ / s^{n+1} (Mₙ = c_Fᵀ Aⁿ b).
The circle criterion for the sector [0, k2] is the σ = 0 case: k2 < −1 / min_ω Re F(jω).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import control
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq, minimize_scalar

from flexbed.analysis.stability.model import (
    Array,
    LoopName,
    StabilityParams,
    build_A,
    build_b,
    build_c,
    frequency_response,
    loop_output_vector,
    state_space,
    transfer_function,
)

__all__ = [
    "LoopData",
    "LoopResult",
    "StabilityResult",
    "analyze",
    "jsonable",
    "loop_data",
    "popov_loop",
    "rhp_sweep",
]


@dataclass(frozen=True, eq=False)
class LoopData:
    """A loop F(s) = c_Fᵀ(sI − A)⁻¹b + d_F with its grid data and asymptotic coefficients."""

    A: Array
    b: Array
    cF: Array
    dF: float
    w: Array
    X: Array
    Y: Array
    taylor: tuple[float, float, float]  # F0, F1, F2
    markov: tuple[float, float, float]  # M0, M1, M2

    def XY(self, w: float) -> tuple[float, float]:
        F = frequency_response(self.A, self.b, self.cF, self.dF, np.array([w]))[0]
        return float(F.real), float(w * F.imag)


def _make_loop(A: Array, b: Array, cF: Array, dF: float, w: Array) -> LoopData:
    F = frequency_response(A, b, cF, dF, w)
    Ainv = np.linalg.inv(A)
    t0 = -cF @ Ainv @ b + dF
    t1 = -cF @ Ainv @ Ainv @ b
    t2 = -cF @ Ainv @ Ainv @ Ainv @ b
    m0, m1, m2 = cF @ b, cF @ A @ b, cF @ A @ A @ b
    scale_t = max(abs(t0), abs(t1), abs(t2), 1e-300)
    scale_m = max(abs(m0), abs(m1), abs(m2), 1e-300)

    def clean(v: float, scale: float) -> float:  # structural zeros (e.g. cᵀb = 0)
        return 0.0 if abs(v) < 1e-12 * scale else float(v)

    return LoopData(
        A=A,
        b=b,
        cF=cF,
        dF=dF,
        w=w,
        X=F.real.copy(),
        Y=(w * F.imag).copy(),
        taylor=(clean(t0, scale_t), clean(t1, scale_t), clean(t2, scale_t)),
        markov=(clean(m0, scale_m), clean(m1, scale_m), clean(m2, scale_m)),
    )


def _limit_constraints(lp: LoopData, eps: float) -> list[tuple[float, float]]:
    """(ratio N/Y, sign Y) of the ω → 0 and ω → ∞ limits, N = X + eps; ±inf ratios encode
    'no constraint' (N > 0, Y → 0) or 'infeasible' (N < 0, Y → 0)."""
    out: list[tuple[float, float]] = []
    F0, F1, F2 = lp.taylor
    # ω → 0: X ≈ F0 − F2 ω², Y ≈ F1 ω².
    n0 = F0 + eps
    if F1 != 0.0:
        if n0 != 0.0:
            out.append((math.copysign(math.inf, n0 * F1), math.copysign(1.0, F1)))
        else:
            out.append((-F2 / F1, math.copysign(1.0, F1)))
    # ω → ∞: X ≈ d − M1/ω², Y ≈ −M0 + M2/ω².
    M0, M1, M2 = lp.markov
    ninf = lp.dF + eps
    if M0 != 0.0:
        out.append((ninf / -M0, math.copysign(1.0, -M0)))
    elif M2 != 0.0:
        if ninf != 0.0:
            out.append((math.copysign(math.inf, ninf * M2), math.copysign(1.0, M2)))
        else:
            out.append((-M1 / M2, math.copysign(1.0, M2)))
    return out


def _refine(
    lp: LoopData, fn: Any, idx: NDArray, sign: float, side: float = 0.0, n_keep: int = 6
) -> tuple[float, float]:
    """(extremum, ω) of fn(ω, X, Y) (maximum if sign > 0) over grid indices idx, each of the
    n_keep strongest candidates refined by bounded minimisation in log ω between neighbours;
    side = ±1 restricts the refinement to points with that sign of Y."""
    if idx.size == 0:
        return -sign * math.inf, math.nan
    vals = fn(lp.w[idx], lp.X[idx], lp.Y[idx])
    order = idx[np.argsort(-sign * vals)]
    best = float(np.max(sign * vals)) * sign
    best_w = float(lp.w[order[0]])
    lw = np.log(lp.w)
    tried: list[int] = []
    for i in order:
        if len(tried) >= n_keep:
            break
        if any(abs(int(i) - j) <= 2 for j in tried):
            continue
        tried.append(int(i))
        lo, hi = lw[max(i - 1, 0)], lw[min(i + 1, lw.size - 1)]

        def obj(u: float) -> float:
            w = math.exp(u)
            X, Y = lp.XY(w)
            if side and Y * side <= 0:
                return math.inf
            v = float(fn(np.array([w]), np.array([X]), np.array([Y]))[0])
            return -sign * v if math.isfinite(v) else math.inf

        res = minimize_scalar(obj, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
        if math.isfinite(res.fun) and -res.fun > sign * best:
            best, best_w = -res.fun * sign, math.exp(res.x)
    return best, best_w


def _local_extrema(values: Array, mask: NDArray, sign: float) -> NDArray:
    """Grid indices in mask where sign·values is a local maximum (run ends included)."""
    s = np.full(values.size, -np.inf)
    s[mask] = sign * values[mask]
    left = np.r_[-np.inf, s[:-1]]
    right = np.r_[s[1:], -np.inf]
    return np.flatnonzero(mask & (s >= left) & (s >= right))


def _sigma_bounds(lp: LoopData, eps: float) -> tuple[float, float]:
    """(σ_lo, σ_hi) for 1/k2 = eps: admissible σ are max(σ_lo, 0) < σ < σ_hi."""
    N = lp.X + eps
    neg, pos, zero = lp.Y < 0, lp.Y > 0, lp.Y == 0
    if np.any(zero & (N <= 0)):
        return math.inf, -math.inf
    r = np.zeros_like(N)
    r[~zero] = N[~zero] / lp.Y[~zero]

    def ratio(w: Array, X: Array, Y: Array) -> Array:
        return (X + eps) / Y

    lo, _ = _refine(lp, ratio, _local_extrema(r, neg, 1.0), 1.0, side=-1.0)
    hi, _ = _refine(lp, ratio, _local_extrema(r, pos, -1.0), -1.0, side=1.0)
    for rl, sgn in _limit_constraints(lp, eps):
        if sgn < 0:
            lo = max(lo, rl)
        else:
            hi = min(hi, rl)
    return lo, hi


def _feasible(lp: LoopData, eps: float) -> bool:
    lo, hi = _sigma_bounds(lp, eps)
    return max(lo, 0.0) < hi


def _min_re(lp: LoopData) -> tuple[float, float]:
    """(min over ω ∈ [0, ∞] of Re F(jω), argmin ω), refined; includes the limits F0 and d_F."""
    every = np.ones(lp.w.size, dtype=bool)
    best, w_at = _refine(lp, lambda w, X, Y: X, _local_extrema(lp.X, every, -1.0), -1.0)
    for limit, w_lim in ((lp.taylor[0], 0.0), (lp.dF, math.inf)):
        if limit < best:
            best, w_at = limit, w_lim
    return float(best), float(w_at)


def _normalised_min_re(lp: LoopData) -> float:
    """min_ω Re F(jω)·(1 + u²)²/u², u = ω/ω0 (ω0 = grid centre): same sign as min Re F on
    ω ∈ (0, ∞) but finite and non-zero at the ends where Re sG → 0, so it is a continuous
    root-finding target for the H where the right-half-plane property is lost."""
    w0 = math.sqrt(lp.w[0] * lp.w[-1])

    def fn(w: Array, X: Array, Y: Array) -> Array:
        u2 = (w / w0) ** 2
        return X * (1 + u2) ** 2 / u2

    every = np.ones(lp.w.size, dtype=bool)
    vals = fn(lp.w, lp.X, lp.Y)
    return _refine(lp, fn, _local_extrema(vals, every, -1.0), -1.0)[0]


@dataclass(frozen=True)
class LoopResult:
    """Popov / circle results for one loop F ∈ {G, sG} with nonlinearity in sector [0, k2].

    sigma_range: open interval (σ_lo, σ_hi) of σ > 0 satisfying (38) for ``k2`` (None if empty);
    sigma_range_k2_inf: the same for 1/k2 = 0 (pointwise X − σY > 0 on 0 < ω < ∞);
    k2_max: sup of k2 for which some σ > 0 exists (inf if every finite k2 works);
    sigma_at_k2_max: the σ where the σ-range closes (None if k2_max = inf);
    circle_k2: circle-criterion bound −1/min Re F (inf if min Re F ≥ 0);
    min_re, w_min_re: min over ω ∈ [0, ∞] of Re F(jω) and where; rhp: min_re ≥ 0 (Popov plot in
    the closed right half-plane); limits: Popov-plot end points (X, Y) at ω → 0 and ω → ∞.
    """

    loop: LoopName
    k2: float
    sigma_range: tuple[float, float] | None
    sigma_range_k2_inf: tuple[float, float] | None
    k2_max: float
    sigma_at_k2_max: float | None
    circle_k2: float
    min_re: float
    w_min_re: float
    rhp: bool
    limits: dict[str, tuple[float, float]]

    @property
    def sigma_plot(self) -> float | None:
        """A representative admissible σ (geometric midpoint of the range), for plots."""
        if self.sigma_range is None:
            return None
        lo, hi = self.sigma_range
        lo = max(lo, 0.0)
        if math.isinf(hi):
            return 2.0 * lo if lo > 0 else 1.0
        return math.sqrt(lo * hi) if lo > 0 else 0.5 * hi

    def to_json(self) -> dict[str, Any]:
        return jsonable(asdict(self) | {"sigma_plot": self.sigma_plot})


def _admissible(lo: float, hi: float) -> tuple[float, float] | None:
    """The open σ-interval (max(σ_lo, 0), σ_hi), or None if empty."""
    lo = lo if lo > 0 else 0.0
    return (lo, hi) if lo < hi else None


def popov_loop(lp: LoopData, loop: LoopName, k2: float) -> LoopResult:
    """σ-range for k2, k2_max (bisection on 1/k2, rtol 1e-10), circle bound, min Re F."""
    eps = 0.0 if math.isinf(k2) else 1.0 / k2
    sigma_range = _admissible(*_sigma_bounds(lp, eps))
    sigma_range_inf = _admissible(*_sigma_bounds(lp, 0.0))

    sigma_star: float | None
    if sigma_range_inf is not None:
        k2_max, sigma_star = math.inf, None
    else:
        e_hi = max(abs(float(np.min(lp.X))), 1e-300)
        while not _feasible(lp, e_hi):
            e_hi *= 2.0
            if e_hi > 1e300:
                raise ArithmeticError("no k2 > 0 admits a Popov σ")
        e_lo = 0.0
        while e_hi - e_lo > 1e-10 * e_hi:
            mid = 0.5 * (e_lo + e_hi)
            if _feasible(lp, mid):
                e_hi = mid
            else:
                e_lo = mid
        k2_max = 1.0 / e_hi
        s_lo, s_hi = _sigma_bounds(lp, e_hi)
        if s_lo <= 0.0:  # the range closes at σ → 0⁺: Popov gives the circle bound
            sigma_star = 0.0
        elif math.isfinite(s_hi):
            sigma_star = 0.5 * (s_lo + s_hi)
        else:
            sigma_star = s_lo

    min_re, w_min = _min_re(lp)
    circle = math.inf if min_re >= 0 else -1.0 / min_re
    F0 = lp.taylor[0]
    M0 = lp.markov[0]
    limits = {"w_to_0": (F0, 0.0), "w_to_inf": (lp.dF, -M0)}
    return LoopResult(
        loop=loop,
        k2=k2,
        sigma_range=sigma_range,
        sigma_range_k2_inf=sigma_range_inf,
        k2_max=k2_max,
        sigma_at_k2_max=sigma_star,
        circle_k2=circle,
        min_re=min_re,
        w_min_re=w_min,
        rhp=min_re >= 0.0,
        limits=limits,
    )


@dataclass(frozen=True, eq=False)
class StabilityResult:
    """Everything the report states for one parameter set (arrays are read-only copies)."""

    params: StabilityParams
    A: Array = field(repr=False)
    b: Array = field(repr=False)
    c: Array = field(repr=False)
    eigenvalues: NDArray = field(repr=False)
    hurwitz: bool
    ctrb_rank: int
    ctrb_cond: float
    ctrb_singular_values: tuple[float, ...]
    pbh_ctrb_min: float
    obsv_rank: int
    obsv_cond: float
    pbh_obsv_min: float
    gamma: LoopResult
    delta: LoopResult
    grid: dict[str, float]
    G_tf: control.TransferFunction = field(repr=False)
    sG_tf: control.TransferFunction = field(repr=False)

    @property
    def G_ss(self) -> control.StateSpace:
        return state_space(self.params, "G")

    def to_json(self) -> dict[str, Any]:
        p = self.params
        return jsonable(
            {
                "params": asdict(p),
                "A": self.A.tolist(),
                "b": self.b.tolist(),
                "c": self.c.tolist(),
                "eigenvalues": [[z.real, z.imag] for z in self.eigenvalues],
                "hurwitz": self.hurwitz,
                "max_real_eigenvalue": float(np.max(self.eigenvalues.real)),
                "controllability": {
                    "rank": self.ctrb_rank,
                    "cond": self.ctrb_cond,
                    "singular_values": list(self.ctrb_singular_values),
                    "pbh_min_singular_value": self.pbh_ctrb_min,
                },
                "observability": {
                    "rank": self.obsv_rank,
                    "cond": self.obsv_cond,
                    "pbh_min_singular_value": self.pbh_obsv_min,
                },
                "G_tf": _tf_json(self.G_tf),
                "sG_tf": _tf_json(self.sG_tf),
                "gamma_loop_G": self.gamma.to_json(),
                "delta_loop_sG": self.delta.to_json(),
                "gamma_sector_torsion_bound": {
                    "at_k2": math.sqrt(self.gamma.k2 / p.p) if p.p > 0 else math.inf,
                    "at_k2_max": math.sqrt(self.gamma.k2_max / p.p) if p.p > 0 else math.inf,
                },
                "grid": self.grid,
            }
        )


def _tf_json(tf: control.TransferFunction) -> dict[str, list[float]]:
    return {"num": list(map(float, tf.num[0][0])), "den": list(map(float, tf.den[0][0]))}


def jsonable(obj: Any) -> Any:
    """Floats → JSON (inf → "inf"), tuples → lists, numpy scalars → Python."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float):
        if math.isinf(obj):
            return "inf" if obj > 0 else "-inf"
        if math.isnan(obj):
            return None
    return obj


def _grid(A: Array, params: StabilityParams) -> Array:
    lam = np.abs(np.linalg.eigvals(A))
    lam = lam[lam > 0]
    w_lo = float(np.min(lam)) / params.span
    w_hi = float(np.max(lam)) * params.span
    decades = math.log10(w_hi / w_lo)
    return np.logspace(math.log10(w_lo), math.log10(w_hi), int(decades * params.points_per_decade))


def _pbh_min(A: Array, v: Array, rows: bool) -> float:
    """min over eigenvalues λ of σ_min([λI − A, b]) (or of [λI − A; cᵀ]): PBH test, an upper
    bound on the distance of (A, b) to the nearest uncontrollable pair."""
    n = A.shape[0]
    out = math.inf
    for lam in np.linalg.eigvals(A):
        M = lam * np.eye(n) - A
        M = np.vstack([M, v[None, :]]) if rows else np.hstack([M, v[:, None]])
        out = min(out, float(np.linalg.svd(M, compute_uv=False)[-1]))
    return out


def loop_data(params: StabilityParams) -> tuple[LoopData, LoopData, Array]:
    """The G and sG loops of ``params`` on their ω grid, and the grid."""
    A, b, c = build_A(params), build_b(params), build_c()
    w = _grid(A, params)
    return (
        _make_loop(A, b, *loop_output_vector(A, b, c, "G"), w),
        _make_loop(A, b, *loop_output_vector(A, b, c, "sG"), w),
        w,
    )


def analyze(params: StabilityParams) -> StabilityResult:
    """Eigenvalues, controllability/observability, G(s), Popov/circle tests of both loops."""
    A, b, c = build_A(params), build_b(params), build_c()
    eig = np.linalg.eigvals(A)
    eig = eig[np.lexsort((eig.imag, eig.real))]
    C = control.ctrb(A, b.reshape(-1, 1))
    Ob = control.obsv(A, c.reshape(1, -1))
    sv_c = np.linalg.svd(C, compute_uv=False)
    sv_o = np.linalg.svd(Ob, compute_uv=False)
    lg, ls, w = loop_data(params)
    for arr in (A, b, c, eig):
        arr.flags.writeable = False
    return StabilityResult(
        params=params,
        A=A,
        b=b,
        c=c,
        eigenvalues=eig,
        hurwitz=bool(np.all(eig.real < 0)),
        ctrb_rank=int(np.linalg.matrix_rank(C)),
        ctrb_cond=float(sv_c[0] / sv_c[-1]),
        ctrb_singular_values=tuple(float(s) for s in sv_c),
        pbh_ctrb_min=_pbh_min(A, b, rows=False),
        obsv_rank=int(np.linalg.matrix_rank(Ob)),
        obsv_cond=float(sv_o[0] / sv_o[-1]),
        pbh_obsv_min=_pbh_min(A, c, rows=True),
        gamma=popov_loop(lg, "G", params.k2_gamma),
        delta=popov_loop(ls, "sG", params.k2_delta),
        grid={
            "w_min": float(w[0]),
            "w_max": float(w[-1]),
            "points": int(w.size),
            "points_per_decade": params.points_per_decade,
            "refinement_xatol_log_w": 1e-12,
            "k2_max_bisection_rtol": 1e-10,
        },
        G_tf=transfer_function(params, "G"),
        sG_tf=transfer_function(params, "sG"),
    )


def rhp_sweep(params: StabilityParams) -> dict[str, Any]:
    """The claim "the Popov plot of G(s)·s lies always in the right half-plane", over H.

    For n_sweep values H ∈ [H_min, H_max]: max Re λ(A), min_ω Re[jω G(jω)] and where, the δ-loop
    k2_max and σ-range for k2_delta; plus the H where min Re crosses zero (brentq, xtol 1e-10).
    """
    Hs = np.linspace(params.H_min, params.H_max, params.n_sweep)
    rows = []
    for H in Hs:
        pH = replace(params, H=float(H))
        _, ls, _ = loop_data(pH)
        res = popov_loop(ls, "sG", params.k2_delta)
        rows.append(
            {
                "H": float(H),
                "max_real_eigenvalue": float(np.max(np.linalg.eigvals(build_A(pH)).real)),
                "min_re_sG": res.min_re,
                "w_min_re": res.w_min_re,
                "rhp": res.rhp,
                "delta_k2_max": res.k2_max,
                "delta_sigma_range": res.sigma_range,
            }
        )

    def margin(H: float) -> float:
        return _normalised_min_re(loop_data(replace(params, H=H))[1])

    crossings = []
    for a, b_ in itertools.pairwise(rows):
        if a["rhp"] != b_["rhp"]:
            crossings.append(float(brentq(margin, a["H"], b_["H"], xtol=1e-10)))
    return jsonable(
        {
            "claim": "Popov plot of G(s)·s lies always in the right half-plane",
            "holds_for_all_H": all(r["rhp"] for r in rows),
            "hurwitz_for_all_H": all(r["max_real_eigenvalue"] < 0 for r in rows),
            "H_critical": crossings,
            "rows": rows,
        }
    )
