"""Exact event-driven stick–slip reference of the VTS closed loop (rigid stick, k_stick = ∞).

Written from the equations, not from flexbed's plant code:

    J θ̈ = u − τ,   H q̈ = τ − g,   τ = k x + p x³ + F + D ẋ,   x = θ − q   (B = 0)

with an ideal Coulomb element: *slip* F = σ c, σ = sign ẋ; *stick* ẋ ≡ 0 (θ and q move
together, (J + H) ω̇ = u − g) while the torque it must carry,
``F_req = g + H (u − g)/(J + H) − k x − p x³``, stays within [−c, c]. The controller is the
scenario's own discrete controller at period T (sample-and-hold): within a period u is constant,
so in stick F_req is constant and a stick can only break at a control update. Slip phases are
integrated with RK4 at a step of T/substeps (the smooth slip dynamics have ω·h ≈ 10⁻³, so the
integration error is ~10⁻¹²); the instant ẋ reaches 0 is located by bisection to 10⁻¹⁵ of the
step; there the element sticks if |F_req| ≤ c, otherwise it slips on with σ = sign F_req.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StickSlipResult:
    time: np.ndarray  # control update times
    q: np.ndarray  # link angle at the updates
    x: np.ndarray  # torsion at the updates
    peak_abs_x: float  # over updates and every stick/reversal event
    sticks: int  # number of slip→stick events


def simulate(P, controller, duration: float, substeps: int = 4) -> StickSlipResult:
    """The closed loop of VTS parameters ``P`` with ``controller`` (reads θ, θ̇, u held)."""
    if P.B != 0.0:
        raise ValueError("the reference assumes B = 0")
    J, H, k, p, c, D, g = P.J, P.H, P.k, P.p, P.c, P.D, P.g
    T = P.dt * P.control_every
    n = round(duration / T)

    def f_req(x: float, u: float) -> float:
        return g + H * (u - g) / (J + H) - k * x - p * x**3

    def deriv(s: np.ndarray, u: float, sigma: float) -> np.ndarray:
        x, xd = s[0] - s[2], s[1] - s[3]
        tau = k * x + p * x**3 + sigma * c + D * xd
        return np.array([s[1], (u - tau) / J, s[3], (tau - g) / H])

    def rk4(s: np.ndarray, u: float, sigma: float, h: float) -> np.ndarray:
        k1 = deriv(s, u, sigma)
        k2 = deriv(s + 0.5 * h * k1, u, sigma)
        k3 = deriv(s + 0.5 * h * k2, u, sigma)
        k4 = deriv(s + h * k3, u, sigma)
        return s + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)

    s = np.array([P.theta0, 0.0, P.theta0, 0.0])
    mode = 0.0  # 0: stick; ±1: slip direction
    u_prev = 0.0
    y0 = np.array([s[0], s[1], u_prev, s[2]])[: len(controller.sensors)]
    cstate = controller.initial_state(y0)
    times, qs, xs = np.empty(n + 1), np.empty(n + 1), np.empty(n + 1)
    peak, sticks = 0.0, 0
    for i in range(n + 1):
        times[i], qs[i], xs[i] = i * T, s[2], s[0] - s[2]
        peak = max(peak, abs(xs[i]))
        if i == n:
            break
        y = np.array([s[0], s[1], u_prev, s[2]])[: len(controller.sensors)]
        u_arr, cstate, _ = controller.step(i * T, y, cstate)
        u = float(u_arr[0])
        if mode == 0.0:
            fr = f_req(s[0] - s[2], u)
            if abs(fr) > c:
                mode = float(np.sign(fr))
        left = T
        while left > 1e-15 * T:
            if mode == 0.0:  # rigid motion over the rest of the period (F_req constant)
                a = (u - g) / (J + H)
                w = s[1]
                x = s[0] - s[2]
                s[0] += w * left + 0.5 * a * left**2
                s[1] = s[3] = w + a * left
                s[2] = s[0] - x
                left = 0.0
                continue
            h = min(T / substeps, left)
            nxt = rk4(s, u, mode, h)
            if mode * (nxt[1] - nxt[3]) > 0.0:
                s, left = nxt, left - h
                continue
            lo, hi = 0.0, h  # ẋ reaches 0 within (lo, hi]
            while hi - lo > 1e-15 * T:
                mid = 0.5 * (lo + hi)
                if mode * (rk4(s, u, mode, mid)[1] - rk4(s, u, mode, mid)[3]) > 0.0:
                    lo = mid
                else:
                    hi = mid
            s = rk4(s, u, mode, hi)
            left -= hi
            x = s[0] - s[2]
            peak = max(peak, abs(x))
            fr = f_req(x, u)
            if abs(fr) <= c:
                mode, sticks = 0.0, sticks + 1
                s[1] = s[3] = (J * s[1] + H * s[3]) / (J + H)  # ẋ = 0 (momentum kept)
            else:
                mode = float(np.sign(fr))
        u_prev = u
    return StickSlipResult(times, qs, xs, peak, sticks)
