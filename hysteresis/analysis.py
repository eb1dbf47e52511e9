"""Loop analysis of the VTS paper, Section IV: energy per cycle, lost motion, passivity.

For a path ``(u_k, y_k)`` in the input–output plane:

* **Loop energy** (eq. 17): ``ΔE = ∮ y du = ∫_{x1}^{x2} h_a − ∫_{x1}^{x2} h_b``, evaluated by the
  trapezoid rule. It is exact when the output is linear between samples, which :func:`trace`
  guarantees for piecewise-linear operators by inserting every breakpoint of each step
  (:meth:`~hysteresis.base.HysteresisOperator.step_knots`); other operators are subdivided.
  ``ΔE > 0`` for a **clockwise** loop (the forward branch lies above the backward one, as for a
  spring with friction, the VTS paper's requirement), ``ΔE < 0`` for a counter-clockwise one
  (play, Prandtl–Ishlinskii, the SMC paper's extended hysteresis). ``|ΔE|`` is the loop area.
* **Lost-motion band** (eq. 19): ``α = max h⁻¹(0) − min h⁻¹(0)``, the spread of the inputs at
  which the path crosses ``y = 0`` (linear interpolation between samples, exact on a traced
  piecewise-linear path). For ``τ = kx + c·sign(ẋ)`` it is ``2c/k``.
* **Passivity** (eqs. 21–25): with the storage function (22) ``V = γ τ²/2 − ∫_Γ h dx`` and the
  supply rate (23) ``w = τ x``, the map is passive along a trajectory where
  ``V̇ = γ τ τ̇ − τ ẋ ≤ τ x``, i.e. ``h(x)(γ ∂h/∂x − 1) ẋ ≤ h(x) x`` (25). The paper's own
  evaluation of the case (26) (eq. 28) instead takes the first summand as ``x²/(2γ)``, giving
  ``V̇ = x ẋ/γ − τ ẋ`` and condition (29) ``−c|ẋ| ≤ x (kx + c sign ẋ)``; ``storage="input"``
  selects that form.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import HysteresisOperator

__all__ = [
    "LoopAnalysis",
    "PassivityResult",
    "analyse_loop",
    "cycle_energy",
    "loop_orientation",
    "lost_motion_band",
    "passivity_test",
    "trace",
]


def trace(
    op: HysteresisOperator,
    u: np.ndarray,
    state: np.ndarray | None = None,
    subdivisions: int = 32,
) -> tuple[np.ndarray, np.ndarray]:
    """Input–output path of ``op`` driven through the samples ``u`` (monotone between samples).

    Breakpoints of each step are inserted when ``op.step_knots`` provides them (then the path
    is exact as a polyline); otherwise each step is split into ``subdivisions`` equal parts,
    walked in sequence (the same path for a rate-independent operator).
    Returns ``(u_path, y_path)``; the first point is the start of the memory.
    """
    u = np.asarray(u, dtype=float)
    s = op.initial_state(float(u[0])) if state is None else np.asarray(state, dtype=float)
    us, ys = [float(u[0])], [op.output(float(u[0]), s)]
    s = op.advance(float(u[0]), s)
    for target in u[1:]:
        target = float(target)
        knots = op.step_knots(target, s)
        if knots is None:  # walk the sub-points: same path, cost linear in the step length
            for k in np.linspace(us[-1], target, subdivisions + 1)[1:]:
                us.append(float(k))
                ys.append(op.output(float(k), s))
                s = op.advance(float(k), s)
            continue
        for k in sorted(knots, key=lambda k: -abs(k - target)):
            us.append(float(k))
            ys.append(op.output(float(k), s))
        us.append(target)
        ys.append(op.output(target, s))
        s = op.advance(target, s)
    return np.array(us), np.array(ys)


def cycle_energy(u: np.ndarray, y: np.ndarray) -> float:
    """``ΔE = ∮ y du`` (eq. 17) by the trapezoid rule; positive for a clockwise loop."""
    u, y = np.asarray(u, dtype=float), np.asarray(y, dtype=float)
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(u)))


def lost_motion_band(u: np.ndarray, y: np.ndarray) -> float:
    """``α = max h⁻¹(0) − min h⁻¹(0)`` (eq. 19) over the path; NaN if it never reaches ``y = 0``."""
    u, y = np.asarray(u, dtype=float), np.asarray(y, dtype=float)
    zeros = list(u[y == 0.0])
    y0, y1, u0, u1 = y[:-1], y[1:], u[:-1], u[1:]
    cross = y0 * y1 < 0.0
    zeros += list(u0[cross] - y0[cross] * (u1[cross] - u0[cross]) / (y1[cross] - y0[cross]))
    if not zeros:
        return float("nan")
    return float(max(zeros) - min(zeros))


def loop_orientation(u: np.ndarray, y: np.ndarray, rtol: float = 1e-9) -> str:
    """``"clockwise"`` if ``∮ y du > 0``, ``"counter-clockwise"`` if ``< 0``, else ``"none"``.

    ``rtol`` is relative to the bounding-box area of the path.
    """
    u, y = np.asarray(u, dtype=float), np.asarray(y, dtype=float)
    energy = cycle_energy(u, y)
    scale = float(np.ptp(u) * np.ptp(y))
    if abs(energy) <= rtol * scale:
        return "none"
    return "clockwise" if energy > 0 else "counter-clockwise"


@dataclass(frozen=True)
class LoopAnalysis:
    """Energy (eq. 17), area, orientation and lost-motion band (eq. 19) of a path."""

    energy: float
    area: float
    orientation: str
    lost_motion_band: float


def analyse_loop(u: np.ndarray, y: np.ndarray) -> LoopAnalysis:
    """All loop quantities of the path ``(u, y)`` (close it, e.g. with :func:`trace`, first)."""
    e = cycle_energy(u, y)
    return LoopAnalysis(e, abs(e), loop_orientation(u, y), lost_motion_band(u, y))


@dataclass(frozen=True)
class PassivityResult:
    """Per-sample margin ``τ x − V̇`` of the passivity inequality; passive where ``≥ −tol``."""

    margin: np.ndarray
    passive: np.ndarray

    @property
    def all_passive(self) -> bool:
        return bool(np.all(self.passive))

    @property
    def fraction_passive(self) -> float:
        return float(np.mean(self.passive))


def passivity_test(
    x: np.ndarray,
    tau: np.ndarray,
    t: np.ndarray,
    gamma: float,
    storage: str = "output",
    uniform_in_rate: bool = False,
    tol: float = 1e-9,
) -> PassivityResult:
    """Check eq. (25) along a sampled trajectory ``(t, x, τ)``; derivatives by ``np.gradient``.

    ``storage="output"``: ``V̇ = γ τ τ̇ − τ ẋ`` (eqs. 22, 24, 25). ``storage="input"``:
    ``V̇ = x ẋ/γ − τ ẋ`` (the form the paper uses for eqs. 28–31).

    ``V̇`` scales with the speed, ``τ x`` does not. With ``uniform_in_rate=True`` the inequality
    must hold for every time scaling of the (rate-independent) path, i.e. ``τ x ≥ 0`` and
    ``V̇ ≤ 0``; margin ``min(τ x, −V̇)``. That is how the paper reaches (30)–(31) from (29).
    ``tol`` is relative to ``max|τ x|``.
    """
    x, tau, t = (np.asarray(a, dtype=float) for a in (x, tau, t))
    xdot = np.gradient(x, t)
    if storage == "output":
        vdot = gamma * tau * np.gradient(tau, t) - tau * xdot
    elif storage == "input":
        vdot = x * xdot / gamma - tau * xdot
    else:
        raise ValueError(f"passivity_test: storage must be 'output' or 'input', got {storage!r}")
    margin = np.minimum(tau * x, -vdot) if uniform_in_rate else tau * x - vdot
    scale = max(1.0, float(np.max(np.abs(tau * x))))
    return PassivityResult(margin, margin >= -tol * scale)
