"""Continuous-time reference of the VTS paper's runs: the papers' continuous controller and
observer, the plant, and an exact (rigid) stick model, integrated by ``scipy.integrate.solve_ivp``
with events.

Written from the equations of the VTS paper (Section II, V-C; /work/shared/reference/papers.md),
not from flexbed's code (only the parameter values are read from the scenario):

    J θ̈ = u − τ,   H q̈ = τ − g,   x = θ − q,   τ = k x + p x³ + F + D ẋ     (1)–(3), (39)
    ṙ = L (τ − r)                                                          (10), r(0) = 0
    u = u_ff + Kp (θ_r − θ) − Kd θ̇ + Kp x̃,   x̃ = h₀⁻¹(r), h₀(x) = k x + p x³   (4), (11), (12)

with θ_r = 0, B = 0 (f = 0) and the Coulomb term F of (39) an ideal stick–slip element:

* *slip*: F = σ c, σ = sign ẋ (integrated in the full state ``[θ, θ̇, q, q̇, r]``); the event
  ``σ ẋ = 0`` ends it (every ``ẋ = 0`` is located, so peak |x| is exact);
* *stick*: ẋ ≡ 0, θ and q move together, ``(J + H) ω̇ = u − g``; the element carries
  ``F_req = g + H (u − g)/(J + H) − k x − p x³`` (the torque that keeps ẋ̈ = 0); the events
  ``F_req = ±c`` end it, and the joint slips towards ``sign F_req``.

At ``ẋ = 0`` the joint sticks if ``|F_req| ≤ c``, else slips on with ``σ = sign F_req``. Without
hysteresis (c = 0, the cubic law) there is one smooth phase. The controller here is the
continuous one (no sampling), so the difference from a flexbed run is its control period plus
the stop element's compliance plus the integrator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["ContinuousResult", "simulate_continuous"]

RTOL, ATOL = 1e-11, 1e-13


@dataclass(frozen=True)
class ContinuousResult:
    time: np.ndarray  # requested sample times
    q: np.ndarray  # link angle there
    x: np.ndarray  # torsion there
    peak_abs_x: float  # max |x| over the whole trajectory (ẋ = 0 events included)
    sticks: int  # slip → stick events
    phases: int  # integration phases


def _h0_inverse(r: float, k: float, p: float) -> float:
    """The real root of ``p x³ + k x = r`` (k > 0, p ≥ 0), Cardano then a Newton polish."""
    if p == 0.0:
        return r / k
    a, b = r / (2.0 * p), k / (3.0 * p)
    s = math.sqrt(a * a + b**3)
    x = math.copysign(abs(a + s) ** (1 / 3), a + s) + math.copysign(abs(a - s) ** (1 / 3), a - s)
    for _ in range(2):
        x -= (p * x**3 + k * x - r) / (3.0 * p * x * x + k)
    return x


def simulate_continuous(
    P,
    duration: float,
    sample_times=None,
    feedback: str | None = None,
    rtol: float = RTOL,
    atol: float = ATOL,
) -> ContinuousResult:
    """The continuous closed loop of VTS parameters ``P`` (a ``VTSParams``) over ``duration``,
    sampled at ``sample_times`` (default: every 0.1 of the duration)."""
    J, H, k, p, D, g, L = P.J, P.H, P.k, P.p, P.D, P.g, P.L
    if P.B != 0.0:
        raise ValueError("the reference assumes B = 0")
    if getattr(P, "inverse", "memoryless") != "memoryless":
        raise ValueError("the reference implements the memoryless inverse only")
    c = P.c if P.law == "hysteretic" else 0.0
    kp, kd = P.kp, P.kd
    u_ff = g if P.gravity_ff else 0.0
    source = feedback or P.torsion_feedback
    times = np.linspace(0.0, duration, 11) if sample_times is None else np.asarray(sample_times)

    def control(th: float, w: float, q: float, r: float) -> float:
        xt = {"none": 0.0, "vts": _h0_inverse(r, k, p), "encoder": th - q}[source]
        return u_ff - kp * th - kd * w + kp * xt

    def slip_rhs(t, s, sigma):
        th, w, q, v, r = s
        x, xd = th - q, w - v
        tau = k * x + p * x**3 + sigma * c + D * xd
        u = control(th, w, q, r)
        return [w, (u - tau) / J, v, (tau - g) / H, L * (tau - r)]

    def stick_torque(th, w, x, r):
        u = control(th, w, th - x, r)
        return u, g + H * (u - g) / (J + H)

    def stick_rhs(t, s, x):
        th, w, r = s
        u, tau = stick_torque(th, w, x, r)
        return [w, (u - g) / (J + H), L * (tau - r)]

    def f_req(th, w, x, r):
        return stick_torque(th, w, x, r)[1] - k * x - p * x**3

    state = np.array([P.theta0, 0.0, P.theta0, 0.0, 0.0])
    t0 = 0.0
    fr0 = f_req(state[0], 0.0, 0.0, 0.0)
    mode = 0.0 if (c > 0 and abs(fr0) <= c) else float(np.sign(fr0) or 1.0)
    out_q, out_x = np.full(len(times), np.nan), np.full(len(times), np.nan)
    peak, sticks, phases = 0.0, 0, 0
    while t0 < duration - 1e-15:
        phases += 1
        if phases > 100000:
            raise RuntimeError("too many stick/slip phases (Zeno?)")
        if mode == 0.0:
            x_stuck = state[0] - state[2]
            y0 = [state[0], state[1], state[4]]

            def hi(t, s, x=x_stuck):
                return f_req(s[0], s[1], x, s[2]) - c

            def lo(t, s, x=x_stuck):
                return f_req(s[0], s[1], x, s[2]) + c

            hi.terminal = lo.terminal = True
            hi.direction, lo.direction = 1.0, -1.0
            sol = solve_ivp(
                stick_rhs, (t0, duration), y0, method="DOP853", rtol=rtol, atol=atol,
                events=(hi, lo), dense_output=True, args=(x_stuck,),
            )  # fmt: skip
            seg = (times >= t0) & (times <= sol.t[-1])
            th = sol.sol(times[seg])[0] if seg.any() else np.zeros(0)
            out_q[seg], out_x[seg] = th - x_stuck, x_stuck
            peak = max(peak, abs(x_stuck))
            th, w, r = sol.y[:, -1]
            state = np.array([th, w, th - x_stuck, w, r])
            t0 = float(sol.t[-1])
            if sol.status == 1:
                mode = 1.0 if sol.t_events[0].size else -1.0
            continue

        def reverse(t, s, sigma=mode):
            return sigma * (s[1] - s[3])

        def extremum(t, s, sigma=mode):  # ẋ = 0 in either direction: the extrema of x
            return s[1] - s[3]

        reverse.terminal, reverse.direction = True, -1.0
        events = (reverse, extremum) if c > 0 else (extremum,)
        sol = solve_ivp(
            slip_rhs, (t0, duration), state, method="DOP853", rtol=rtol, atol=atol,
            events=events, dense_output=True, args=(mode,),
        )  # fmt: skip
        for ev in sol.y_events:
            if len(ev):
                peak = max(peak, float(np.max(np.abs(ev[:, 0] - ev[:, 2]))))
        seg = (times >= t0) & (times <= sol.t[-1])
        if seg.any():
            ys = sol.sol(times[seg])
            out_q[seg], out_x[seg] = ys[2], ys[0] - ys[2]
        peak = max(peak, abs(sol.y[0, -1] - sol.y[2, -1]), abs(sol.y[0, 0] - sol.y[2, 0]))
        state = sol.y[:, -1].copy()
        t0 = float(sol.t[-1])
        if sol.status != 1:
            continue
        x = state[0] - state[2]
        peak = max(peak, abs(x))
        w = (J * state[1] + H * state[3]) / (J + H)
        fr = f_req(state[0], w, x, state[4])
        if abs(fr) <= c:
            mode, sticks = 0.0, sticks + 1
            state[1] = state[3] = w
        else:
            mode = float(np.sign(fr))
    return ContinuousResult(times, out_q, out_x, peak, sticks, phases)
