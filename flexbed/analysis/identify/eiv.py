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
  is quantised (a lattice of at least ``MIN_LEVELS`` levels). Off a lattice, noise needs the
  differences spread over the record (``DENSE``): the jumps of a switching or stepped command
  are not noise;
* **estimates the latent input** ``x̂`` by Savitzky–Golay smoothing (local quadratic) of u, its
  rate by the filter's derivative; the window is the largest of ``WINDOWS`` whose residual
  ``RMS(u − x̂)`` stays within σ_u (the discrepancy principle: remove the noise, not the signal);
* **propagates** the input error to the estimate: smoothing leaves the error's low
  frequencies (those the signal has), which act on θ̂ as if unsmoothed, so the covariance is
  ``cov = s_y² (JᵀJ)⁻¹ + cov_u``: ``cov_u`` from seeded draws of a white input error of level
  σ_u passed through the same latent-input estimate and the law, ``δθ_m = J⁺ Δŷ_m``
  (:func:`propagate`), and ``s_y² = max(‖r‖²/(n − p) − mean ‖Δŷ_m‖²/n, 0)`` the output noise
  left once the input's share is taken out of the residual. The same draws' mean shift
  estimates the bias a law nonlinear in its input (a stop element's clip) suffers from the
  input error.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["BIAS_SIGMAS", "DRAWS", "InputError", "Propagation", "detect_input_error",
           "latent_input", "propagate"]  # fmt: skip

#: Draws of the Monte-Carlo propagation of the input error.
DRAWS = 32
#: A parameter is biased by the input error when its propagated mean shift exceeds this many
#: standard errors (and three of its own Monte-Carlo standard errors).
BIAS_SIGMAS = 1.0

LATTICE_TOL = 1e-6
#: A lattice of fewer levels over the input range is a stepped signal, not a quantisation.
MIN_LEVELS = 100
#: Noise spreads its differences over the record: robust/standard scale of Δ³u at least this.
DENSE = 0.5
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


def _dense(u: np.ndarray) -> bool:
    """The third differences are spread over the record like noise's (robust scale ≥
    ``DENSE`` × standard deviation), not a few jumps of a switching or stepped signal."""
    d = np.diff(u, 3)
    sd = float(np.std(d))
    mad = 1.4826 * float(np.median(np.abs(d - np.median(d))))
    return sd > 0 and mad >= DENSE * sd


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
    if len(u) < 20:
        return InputError(None, 0.0)
    q = _quantum(u)
    if q is not None and np.ptp(u) / q < MIN_LEVELS:
        q = None  # a stepped signal with few levels, not a quantised measurement
    if q is None and not _dense(u):
        return InputError(None, 0.0)  # jumps of a switching or stepped signal, not noise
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


@dataclass(frozen=True)
class Propagation:
    """The input error pushed through the linearised estimator (see :func:`propagate`)."""

    cov: np.ndarray  # covariance of θ̂ due to the input error
    bias: np.ndarray  # mean shift of θ̂ (the law's nonlinearity in its input)
    bias_se: np.ndarray  # its Monte-Carlo standard error
    effect: float  # RMS change of the output


def propagate(
    predict: Callable[[np.ndarray, np.ndarray | None], np.ndarray],
    J: np.ndarray,
    t: np.ndarray,
    xs: np.ndarray,
    rate: np.ndarray | None,
    err: InputError,
    window: int,
    rate_latent: bool,
    draws: int = DRAWS,
    seed: int = 0,
) -> Propagation:
    """Monte-Carlo propagation of the latent input's error (module doc): for ``draws`` seeded
    white input errors ``σ_u n_m`` the latent input is re-estimated (same window), the output
    re-simulated, ``Δŷ_m = ŷ(x̂_m) − ŷ(x̂)``, and ``δθ_m = J⁺ Δŷ_m``; ``cov = mean δθ δθᵀ``,
    ``bias = mean δθ``."""
    rng = np.random.default_rng(20261221 + seed)
    base = predict(xs, rate)
    pinv = np.linalg.pinv(J)
    shifts, sq = [], 0.0
    for _ in range(draws):
        noisy = xs + err.noise * rng.standard_normal(len(xs))
        again, rate2, _ = latent_input(t, noisy, err, window)
        dy = predict(again, rate2 if rate_latent else rate) - base
        sq += float(np.mean(dy**2))
        shifts.append(pinv @ dy)
    d = np.array(shifts)
    return Propagation(
        d.T @ d / draws, d.mean(axis=0), d.std(axis=0, ddof=1) / math.sqrt(draws),
        math.sqrt(sq / draws),
    )  # fmt: skip
