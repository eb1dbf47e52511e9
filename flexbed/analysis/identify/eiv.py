"""Errors in the input variable: detect a quantised or noisy input, estimate the latent input,
and the covariance that goes with it.

Least squares on the output assumes the input exact. A measured input ``u = x + e`` (encoder
quantisation, sensor noise) biases it (errors in variables), the more so where the law is steep
in its input: a stop element in pre-sliding turns one quantum Δ of torsion into ``k_stick·Δ`` of
force. This module

* **detects** the input error: a *quantum* Δ when every sample lies on a lattice ``u₀ + jΔ``
  (|fraction| ≤ ``LATTICE_TOL``), and the *noise level* σ_u, the RMS of e, from the m-th
  differences ``σ̂_m = std(Δᵐu)/√C(2m, m)`` (white e; a smooth, oversampled signal contributes
  nothing to them): the input counts as noisy when σ̂_2, σ̂_3, σ̂_4 agree within
  ``WHITE_TOL`` (a smooth signal's differences shrink with m, white noise's do not) or when it
  is quantised;
* **estimates the latent input** ``x̂`` by Savitzky–Golay smoothing (local quadratic) of u, its
  rate by the filter's derivative; the window is the largest of ``WINDOWS`` whose residual
  ``RMS(u − x̂)`` stays within σ_u (the discrepancy principle: remove the noise, not the signal);
* gives the **covariance for correlated residuals**: what is left of e after smoothing is
  correlated over about one window, so the fit's standard errors are the Newey–West sandwich
  ``(JᵀJ)⁻¹ Ω (JᵀJ)⁻¹ · n/(n − p)``, ``Ω = Σ_{|l|≤L} (1 − |l|/(L+1)) Σ_t g_t g_{t−l}ᵀ``,
  ``g_t = J_t r_t``, with ``L`` = the window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "BIAS_RATIO",
    "InputError",
    "detect_input_error",
    "hac_covariance",
    "latent_input",
    "remaining_effect",
]

#: The input error biases the fit when what is left of it after the latent-input estimate
#: still moves the output by more than this fraction of the fit's residual RMS.
BIAS_RATIO = 1.0

LATTICE_TOL = 1e-6
#: Steps below this fraction of the input range are rounding, not quanta.
ROUNDING = 1e-9
WHITE_TOL = 0.2
WINDOWS = (5, 9, 17, 33, 65, 129, 257)
POLYORDER = 2


@dataclass(frozen=True)
class InputError:
    """What the input's samples say about its error: ``quantum`` Δ (None: not on a lattice),
    ``noise`` σ_u (RMS error estimate, 0 if none detected)."""

    quantum: float | None
    noise: float

    @property
    def present(self) -> bool:
        return self.noise > 0.0

    def describe(self, unit: str = "") -> str:
        u = f" {unit}" if unit else ""
        if self.quantum is not None:
            return f"quantised to Δ = {self.quantum:.4g}{u} (RMS error {self.noise:.3g}{u})"
        return f"noisy (RMS error {self.noise:.3g}{u})"


def _difference_noise(u: np.ndarray, m: int) -> float:
    d = np.diff(u, m)
    return float(np.std(d)) / math.sqrt(math.comb(2 * m, m)) if d.size > 2 else 0.0


def _quantum(u: np.ndarray) -> float | None:
    steps = np.abs(np.diff(u))
    scale = float(np.ptp(u)) or 1.0
    steps = steps[steps > ROUNDING * scale]  # not the rounding of a difference of large angles
    if steps.size < 10:
        return None
    d = u - u[0]
    j = np.round(d / float(np.min(steps)))
    q = float(j @ d / (j @ j))  # the smallest step, refined over the whole record
    if np.max(np.abs(d - j * q)) > LATTICE_TOL * q:
        return None
    return q


def detect_input_error(u: np.ndarray) -> InputError:
    """Quantum and noise level of the measured input ``u`` (see the module doc)."""
    q = _quantum(u)
    sig = [_difference_noise(u, m) for m in (2, 3, 4)]
    white = min(sig) > 0 and max(sig) / min(sig) <= 1.0 + WHITE_TOL
    noise = sig[1] if (white or q is not None) else 0.0
    if q is not None:
        noise = max(noise, q / math.sqrt(12.0))  # at least one rounding's worth
    return InputError(q, noise)


def latent_input(
    t: np.ndarray, u: np.ndarray, err: InputError, window: int | None = None
) -> tuple[np.ndarray, np.ndarray, int]:
    """Smoothed input ``x̂``, its rate ``dx̂/dt`` and the window used (see the module doc;
    ``window``: use this one)."""
    from scipy.signal import savgol_filter

    n = len(u)
    dt = float(np.median(np.diff(t))) if n > 1 else 1.0
    best = None
    for w in WINDOWS if window is None else (window,):
        if w >= n or w < 3:
            break
        xs = savgol_filter(u, w, POLYORDER, mode="interp")
        if window is None and float(np.sqrt(np.mean((u - xs) ** 2))) > err.noise:
            break
        best = (w, xs)
    if best is None or best[0] == 1:
        return u.copy(), np.gradient(u, t), 1
    w, xs = best
    rate = savgol_filter(u, w, POLYORDER, deriv=1, delta=dt, mode="interp")
    return xs, rate, w


def remaining_effect(
    predict,
    t: np.ndarray,
    xs: np.ndarray,
    rate: np.ndarray,
    err: InputError,
    window: int,
    seed: int = 0,
) -> float:
    """RMS change of the prediction when the latent input is re-estimated from ``xs`` plus a
    fresh input error of the detected level (white, σ_u; seeded): what the input error still
    does to the output after :func:`latent_input`."""
    rng = np.random.default_rng(seed)
    again, rate2, _ = latent_input(t, xs + err.noise * rng.standard_normal(len(xs)), err, window)
    base, moved = predict(xs, rate), predict(again, rate2)
    return float(np.sqrt(np.mean((moved - base) ** 2)))


def hac_covariance(J: np.ndarray, r: np.ndarray, lags: int) -> np.ndarray:
    """Newey–West covariance of the least-squares estimate (module doc), scaled columns for
    conditioning."""
    n, p = J.shape
    norm = np.linalg.norm(J, axis=0)
    norm = np.where(norm > 0, norm, 1.0)
    Jn = J / norm
    bread = np.linalg.pinv(Jn.T @ Jn)
    g = Jn * r[:, None]
    omega = g.T @ g
    for lag in range(1, min(lags, n - 1) + 1):
        w = 1.0 - lag / (lags + 1.0)
        cross = g[lag:].T @ g[:-lag]
        omega += w * (cross + cross.T)
    cov_n = bread @ omega @ bread * n / max(n - p, 1)
    return cov_n / np.outer(norm, norm)
