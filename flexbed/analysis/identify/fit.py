"""Fitting: linear least squares where the law is linear in its free parameters, bounded
nonlinear least squares with multi-start where it is not; statistics at the optimum.

Linear laws (``linear``, ``cubic``, ``prandtl_ishlinskii``): the prediction is
``ŷ = b + A θ``; the columns ``A_i = ŷ(θ₀ + e_i) − ŷ(θ₀)`` and ``b`` are taken from the law's
own simulation (and linearity is checked at a third point), then ``min ‖A θ − (y − b)‖`` under
the bounds is solved by ``scipy.optimize.lsq_linear`` (BVLS; ``θ ≥ 0`` is non-negative least
squares).

Nonlinear laws: ``scipy.optimize.least_squares`` (trust-region reflective, bounds) on
``r(θ) = ŷ(θ) − y`` from the data-driven initial guess and seeded perturbations of it; the best
optimum is kept. Rate-independent laws are fitted on a subsequence that keeps every input
reversal (exact: the operators are exact for any monotone step, see :mod:`hysteresis.base`).

Statistics (both): ``J = ∂ŷ/∂θ`` by central differences on every fitting sample,
``s² = ‖r‖²/(n − p)`` (n fitting samples — all of them, not the subsequence —, p free
parameters; held and ``--fix`` ones do not count), ``cov = s² (JᵀJ)⁻¹``, standard errors
``√diag cov`` and correlations. With a measured input error (:mod:`.eiv`) ``cov`` adds the
input error propagated through the estimate (:func:`.eiv.propagate`) and ``s²`` loses the
input's share.

**Time limit.** The multi-start search stops at ``deadline`` (``time.monotonic()``): the best
optimum of the starts completed so far is kept and the fit is marked ``time_limited`` (its
method says how many starts ran, and whether the polish on every sample was skipped); if not
even the first start completed, :class:`TimeLimitError` says so in one line with the best point
seen, ready as ``--init`` values.
A parameter that changes no output sample however it is stepped, or a set whose columns are
nearly dependent
(smallest singular value of the unit-column ``J`` below ``RANK_TOL``), is not identifiable from
the excitation: :class:`NotIdentifiableError` says which and why.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from flexbed.analysis.identify.data import IdentifyInputError, Series, turning_points
from flexbed.analysis.identify.eiv import InputError, propagate
from flexbed.analysis.identify.laws import Law, Param
from hysteresis import InvalidParameterError

__all__ = ["Fit", "NotIdentifiableError", "Problem", "TimeLimitError", "fit"]

#: Unit-column Jacobian: singular values below this mark dependent parameters.
RANK_TOL = 1e-7
MAX_FIT_SAMPLES = 4000
#: A residual this small relative to the output is an exact fit: no further starts are tried.
EXACT = 1e-9
STARTS = 4


class NotIdentifiableError(IdentifyInputError):
    """The excitation does not determine some parameters; the message names them."""


class TimeLimitError(IdentifyInputError):
    """The time limit was reached before the first start of a nonlinear fit completed."""


class _Deadline(Exception):
    """Raised inside the residual when the time limit is reached."""


@dataclass(frozen=True)
class Problem:
    """A law with its structure, the parameters held fixed and the free ones with initial
    values."""

    law: Law
    structure: dict[str, object]
    fixed: dict[str, float]
    free: tuple[Param, ...]
    init: dict[str, float]
    #: The measured input's error (:mod:`.eiv`), if one was detected, the latent-input
    #: window and whether the rate is the latent input's derivative.
    input_error: InputError | None = None
    window: int = 0
    rate_latent: bool = False

    def values(self, theta: np.ndarray) -> dict[str, float]:
        return {**self.fixed, **{p.name: float(x) for p, x in zip(self.free, theta, strict=True)}}

    def predict(self, theta: np.ndarray, s: Series) -> np.ndarray:
        return self.law.predict(self.values(theta), s, self.structure)

    @property
    def theta0(self) -> np.ndarray:
        return np.array([self.init[p.name] for p in self.free], dtype=float)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return (
            np.array([p.lower for p in self.free], dtype=float),
            np.array([p.upper for p in self.free], dtype=float),
        )


@dataclass(frozen=True)
class Fit:
    """Optimum, statistics and how it was found."""

    theta: np.ndarray
    stderr: np.ndarray
    correlation: np.ndarray
    rms: float
    method: str
    starts: int
    cost: float
    time_limited: bool = False


def _scale(theta: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """A magnitude per parameter for steps and scaling (never zero)."""
    mag = np.abs(theta)
    fallback = np.where(np.isfinite(hi - lo), 0.1 * (hi - lo), 1.0)
    positive = mag[mag > 0]
    typical = float(np.median(positive)) if positive.size else 1.0
    return np.where(mag > 0, mag, np.minimum(fallback, typical))


def reduced(s: Series, limit: int | None = None) -> Series:
    """``s`` itself, or a subsequence of at most about ``limit`` samples that keeps every input
    reversal and the ends, filled evenly in time (``limit``: :data:`MAX_FIT_SAMPLES`)."""
    limit = MAX_FIT_SAMPLES if limit is None else limit
    if len(s) <= limit:
        return s
    keep = turning_points(s.u)
    rest = max(limit - len(keep), 2)
    fill = np.linspace(0, len(s) - 1, rest).round().astype(int)
    return s.part(np.unique(np.concatenate([keep, fill])))


def _linear_fit(pb: Problem, s: Series) -> tuple[np.ndarray, str]:
    from scipy.optimize import lsq_linear

    p = len(pb.free)
    base_theta = np.ones(p)
    y0 = pb.predict(base_theta, s)
    cols = np.column_stack([pb.predict(base_theta + np.eye(p)[i], s) - y0 for i in range(p)])
    b = y0 - cols @ base_theta
    check = np.linspace(0.5, 2.5, p)
    err = np.max(np.abs(pb.predict(check, s) - (b + cols @ check)), initial=0.0)
    if err > 1e-9 * (np.max(np.abs(y0)) + 1.0) * p:
        raise RuntimeError(f"law {pb.law.name} is not linear in its free parameters ({err:.3g})")
    norm = np.linalg.norm(cols, axis=0)
    norm = np.where(norm > 0, norm, 1.0)
    lo, hi = pb.bounds
    res = lsq_linear(
        cols / norm, s.y - b, bounds=(lo * norm, hi * norm), method="bvls", tol=1e-14,
        lsq_solver="exact",
    )  # fmt: skip
    kind = "non-negative" if np.all(lo == 0) and np.all(np.isinf(hi)) else "bounded"
    how = (
        f"linear least squares ({kind}, scipy.optimize.lsq_linear BVLS) on columns taken from "
        "the law's own simulation"
    )
    return res.x / norm, how


def _perturbed(
    theta: np.ndarray, lo: np.ndarray, hi: np.ndarray, k: int, seed: int = 0
) -> list[np.ndarray]:
    """``k`` seeded perturbations of ``theta`` (×e^{N(0, 0.5)}, or ± 0.3 scale if signed)."""
    rng = np.random.default_rng(20261215 + seed)
    scale = _scale(theta, lo, hi)
    out = []
    for _ in range(k):
        factor = np.exp(rng.normal(0.0, 0.5, len(theta)))
        cand = np.where(lo >= 0, theta * factor, theta + rng.normal(0.0, 0.3, len(theta)) * scale)
        cand = np.where(cand == 0, scale * factor * 0.1, cand)
        out.append(np.clip(cand, lo, hi))
    return out


def _progress(starts: list[np.ndarray], law: str):
    """The multistart loop with a progress bar on a terminal (after a second; quiet when
    stderr is not a TTY)."""
    import sys

    from tqdm import tqdm

    return tqdm(starts, desc=f"fitting {law}", unit="start", delay=1.0, leave=False,
                disable=not sys.stderr.isatty())  # fmt: skip


def _nonlinear_fit(
    pb: Problem, s: Series, starts: int, deadline: float | None = None
) -> tuple[np.ndarray, str, int, float, bool]:
    from scipy.optimize import least_squares

    lo, hi = pb.bounds
    penalty = 1e3 * (float(np.ptp(s.y)) + float(np.max(np.abs(s.y))) + 1.0)
    seen: list = [math.inf, None]  # best cost and point evaluated so far

    def residual(theta: np.ndarray) -> np.ndarray:
        if deadline is not None and time.monotonic() > deadline:
            raise _Deadline
        try:
            r = pb.predict(theta, s) - s.y
        except InvalidParameterError:  # outside the law's validity: a wall, not an answer
            return np.full(len(s), penalty)
        r = np.where(np.isfinite(r), r, penalty)
        cost = 0.5 * float(r @ r)
        if cost < seen[0]:
            seen[0], seen[1] = cost, np.array(theta, dtype=float)
        return r

    theta0 = np.clip(pb.theta0, lo, hi)
    firsts = [theta0]
    ref = pb.law.reference
    if ref is not None and all(p.name in ref for p in pb.free) and starts > 1:
        firsts.append(np.clip([ref[p.name] for p in pb.free], lo, hi))
    rest = max(starts - len(firsts), 0)
    pools = [_perturbed(base, lo, hi, rest, seed=i) for i, base in enumerate(firsts)]
    # the guesses first, then their neighbourhoods in turn
    candidates = firsts + [pools[j % len(pools)][j // len(pools)] for j in range(rest)]
    best, tried, limited = None, 0, False
    for start in _progress(candidates, pb.law.name):
        try:
            if np.any(residual(start) == penalty):  # outside the law's validity
                continue
            res = least_squares(
                residual, start, bounds=(lo, hi), x_scale=_scale(start, lo, hi), method="trf",
                ftol=1e-13, xtol=1e-13, gtol=1e-13, max_nfev=100 * (len(start) + 1),
            )  # fmt: skip
        except _Deadline:
            limited = True
            break
        tried += 1
        if best is None or res.cost < best.cost:
            best = res
        if 2.0 * best.cost <= (EXACT * np.linalg.norm(s.y)) ** 2:
            break  # the data are reproduced to rounding: other starts cannot do better
    if best is None and limited:
        point = pb.init if seen[1] is None else pb.values(seen[1])
        free = {p.name for p in pb.free}
        init = " ".join(f"--init {k}={v:.8g}" for k, v in point.items() if k in free)
        raise TimeLimitError(
            f"time limit reached before the first start of the {pb.law.name} fit completed "
            f"(best point so far: {init}); raise --time-limit or start from these values"
        )
    if best is None:
        raise IdentifyInputError(
            f"no valid starting point for law {pb.law.name}: the initial guess "
            f"{pb.init} violates the law's conditions; give --init values"
        )
    kinds = ["the data-driven guess"] + (["the library's defaults"] if len(firsts) > 1 else [])
    kinds += ["seeded perturbations"] if rest else []
    how = (
        f"bounded nonlinear least squares (scipy.optimize.least_squares, trust-region "
        f"reflective), {tried} of {len(candidates)} starts run ({', '.join(kinds)}), best kept"
    )
    if limited:
        how += f"; TIME-LIMITED: stopped at the time limit after {tried} completed starts"
    return best.x, how, tried, float(best.cost), limited


def _column(pb: Problem, theta: np.ndarray, s: Series, i: int, y0: np.ndarray) -> np.ndarray:
    """``∂ŷ/∂θ_i``: central difference with step ``1e-6 × scale``, one-sided at a bound or where
    the law is invalid. A step that changes nothing is grown ×100 up to 1 % of the parameter's
    magnitude (its value, initial guess or, near zero, the median free parameter) before the
    column is declared zero: a parameter resting at ~0 is still probed, one with no effect is not
    pushed into another regime."""
    lo, hi = pb.bounds
    scale = _scale(theta, lo, hi)
    cap = 0.01 * max(abs(float(theta[i])), abs(float(pb.theta0[i])), float(np.median(scale)))
    h = 1e-6 * float(scale[i])
    col = np.zeros(len(s))
    while True:
        pts: dict[float, np.ndarray] = {}
        for sign in (1.0, -1.0):
            cand = theta.copy()
            cand[i] += sign * h
            if lo[i] <= cand[i] <= hi[i]:
                try:
                    pts[sign] = pb.predict(cand, s)
                except InvalidParameterError:
                    pass
        if not pts:
            raise IdentifyInputError(
                f"{pb.free[i].name}={theta[i]:.6g} lies on the edge of the law's validity; "
                "cannot estimate its uncertainty"
            )
        if len(pts) == 2:
            col = (pts[1.0] - pts[-1.0]) / (2.0 * h)
        else:
            sign, y = next(iter(pts.items()))
            col = sign * (y - y0) / h
        if np.any(col != 0.0) or h >= cap:
            return col
        h = min(100.0 * h, cap)


def jacobian(pb: Problem, theta: np.ndarray, s: Series) -> np.ndarray:
    """``∂ŷ/∂θ`` on ``s`` (see :func:`_column`)."""
    y0 = pb.predict(theta, s)
    cols = [_column(pb, theta, s, i, y0) for i in range(len(theta))]
    return np.column_stack(cols) if cols else np.zeros((len(s), 0))


def input_resolution(pb: Problem, theta: np.ndarray) -> str | None:
    """The one-line reason why the input's quantisation or noise leaves free parameters
    unidentifiable at ``theta`` (the law's ``resolution`` rule), or None."""
    err = pb.input_error
    if err is None or not err.present or pb.law.resolution is None:
        return None
    quantised = err.quantum is not None
    level = err.quantum if quantised else 2.0 * err.noise
    found = pb.law.resolution(pb.values(theta), float(level), quantised)
    if found is None:
        return None
    why, concerned = found
    names = {p.name for p in pb.free}
    free = [name for name in concerned if name in names]
    if not free:
        return None
    return (
        f"not identifiable from this input: {', '.join(free)} — the input is "
        f"{err.describe(pb.law.units[0])}, and {why}; measure it finer than that band, or hold "
        f"{free[0]} with --fix {free[0]}=VALUE"
    )


def check_identifiable(pb: Problem, theta: np.ndarray, J: np.ndarray, s: Series) -> None:
    """Raise :class:`NotIdentifiableError` for parameters the data do not determine (the input's
    resolution first: it is the cause whatever the excitation)."""
    cause = input_resolution(pb, theta)
    if cause is not None:
        raise NotIdentifiableError(cause)
    r = s.y - pb.predict(theta, s)
    sd = float(np.std(s.y)) or 1.0
    quality = float(np.sqrt(np.mean(r**2))) / sd
    hint = (
        f"; note the fit is poor (normalised residual {quality:.2g}): the optimiser may have "
        "stopped in a wrong optimum, try --init values near the expected parameters"
        if quality > 0.05
        else ""
    )
    dead = [i for i in range(len(theta)) if not np.any(J[:, i])]
    if dead:
        raise NotIdentifiableError(
            "not identifiable from this excitation: "
            + "; ".join(_why(pb.free[i], theta[i], "has no effect on the output") for i in dead)
            + f"; hold {'it' if len(dead) == 1 else 'them'} with --fix NAME=VALUE or excite more"
            + hint
        )
    if J.shape[1] < 2:
        return
    Jn = J / np.linalg.norm(J, axis=0)
    _, sv, vt = np.linalg.svd(Jn, full_matrices=False)
    if sv[-1] < RANK_TOL * sv[0]:
        v = vt[-1]
        group = [pb.free[i] for i in np.argsort(-np.abs(v)) if abs(v[i]) > 0.2]
        names = ", ".join(p.name for p in group)
        needs = "; ".join(f"{p.name} needs {p.needs}" for p in group if p.needs)
        raise NotIdentifiableError(
            f"not identifiable from this excitation: {names} act on the output only together "
            f"(smallest singular value {sv[-1] / sv[0]:.1e} of the scaled Jacobian)"
            + (f"; {needs}" if needs else "")
            + "; hold one with --fix NAME=VALUE or excite more"
            + hint
        )


def _why(p: Param, value: float, what: str) -> str:
    text = f"{p.name}={value:.6g} ({p.meaning}) {what}"
    return text + (f": it needs {p.needs}" if p.needs else "")


def dof(n: int, p: int) -> int:
    """Degrees of freedom of the residual variance: ``n − p`` (at least 1)."""
    return max(n - p, 1)


def statistics(
    pb: Problem, theta: np.ndarray, s: Series
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Jacobian on ``s``, standard errors, correlation matrix and the RMS residual (with an
    input error, the propagated covariance of :mod:`.eiv`, and the bias check)."""
    r = s.y - pb.predict(theta, s)
    n, p = len(s), len(theta)
    J = jacobian(pb, theta, s)
    check_identifiable(pb, theta, J, s)
    s2 = float(r @ r) / dof(n, p)
    norm = np.linalg.norm(J, axis=0)
    Jn = J / np.where(norm > 0, norm, 1.0)
    cov_n = np.linalg.pinv(Jn.T @ Jn)
    shape = cov_n
    if pb.input_error is not None and pb.input_error.present:
        prop = _propagated(pb, theta, s, J)
        s2 = max(s2 - prop.effect**2, 0.0)
        cov = s2 * cov_n / np.outer(norm, norm) + prop.cov
        _check_bias(pb, theta, cov, prop)
        shape = cov * np.outer(norm, norm)
    else:
        cov = s2 * cov_n / np.outer(norm, norm)
    stderr = np.sqrt(np.maximum(np.diag(cov), 0.0))
    d = np.sqrt(np.maximum(np.diag(shape), 1e-300))
    corr = shape / np.outer(d, d)
    return stderr, corr, J, float(np.sqrt(np.mean(r**2)))


def _propagated(pb: Problem, theta: np.ndarray, s: Series, J: np.ndarray):
    values = pb.values(theta)

    def predict(x: np.ndarray, rate: np.ndarray | None) -> np.ndarray:
        return pb.law.predict(values, replace(s, u=x, udot=rate), pb.structure)

    err = pb.input_error
    assert err is not None
    return propagate(predict, J, s.t, s.u, s.udot, err, pb.window, pb.rate_latent)


def _check_bias(pb: Problem, theta: np.ndarray, cov: np.ndarray, prop) -> None:
    """Raise :class:`NotIdentifiableError` for parameters the input error biases by more than
    :data:`.eiv.BIAS_SIGMAS` standard errors (significant over the draws)."""
    from flexbed.analysis.identify.eiv import BIAS_SIGMAS, DRAWS

    se = np.sqrt(np.maximum(np.diag(cov), 1e-300))
    z = prop.bias / se
    bad = [i for i in range(len(theta))
           if abs(z[i]) > BIAS_SIGMAS and abs(prop.bias[i]) > 3.0 * prop.bias_se[i]]  # fmt: skip
    if not bad:
        return
    err = pb.input_error
    assert err is not None
    shifts = ", ".join(f"{pb.free[i].name} by {z[i]:+.1f}σ" for i in bad)
    raise NotIdentifiableError(
        f"biased by the input error: the input is {err.describe(pb.law.units[0])}; {DRAWS} fresh "
        f"input errors of that level shift {shifts} on average (the output moves "
        f"{prop.effect:.3g} RMS), so least squares on the output is biased; measure the input finer"
        + (f" or hold {pb.free[bad[0]].name} with --fix" if len(pb.free) > 1 else "")
    )


def fit(pb: Problem, s: Series, starts: int = STARTS, deadline: float | None = None) -> Fit:
    """Fit ``pb`` to ``s`` (see the module doc); ``deadline``: the time limit as a
    ``time.monotonic()`` instant."""
    limited = False
    if not pb.free:
        theta, how, tried, cost = np.zeros(0), "no free parameters: simulation only", 0, math.nan
    elif pb.law.method == "linear":
        theta, how = _linear_fit(pb, s)
        tried, cost = 1, math.nan
    else:
        short = reduced(s)
        theta, how, tried, cost, limited = _nonlinear_fit(pb, short, starts, deadline)
        if len(short) < len(s) and limited:
            how += f"; fitted on {len(short)} samples keeping every reversal, NOT polished"
        elif len(short) < len(s):  # polish on every sample: the estimate the statistics describe
            try:
                polish = _nonlinear_fit(replace(pb, init=pb.values(theta)), s, 1, deadline)
                theta, cost, limited = polish[0], polish[3], polish[4]
                done = f"polished on all {len(s)}"
            except TimeLimitError:
                limited, done = True, "TIME-LIMITED: NOT polished on every sample"
            how += f"; starts on {len(short)} samples keeping every reversal, {done}"
    if pb.free:
        stderr, corr, _, rms = statistics(pb, theta, s)
    else:
        r = s.y - pb.predict(theta, s)
        stderr, corr, rms = np.zeros(0), np.zeros((0, 0)), float(np.sqrt(np.mean(r**2)))
    if pb.input_error is not None and pb.free:
        how += "; standard errors with the input error propagated (errors in variables)"
    return Fit(theta, stderr, corr, rms, how, tried, cost, limited)
