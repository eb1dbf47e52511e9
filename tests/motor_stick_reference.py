"""Event-driven stick–slip reference of a motor with dry friction driving a flexible joint.

Written from the equations, not from flexbed's plant code (scipy ``solve_ivp`` with events)::

    J θ̈ = u(t) − B± θ̇ − τ + f,   H q̈ = τ − g,   τ = k (θ − q) + D (θ̇ − q̇)

Motor friction ``f``: *slip* (σ = ±1) ``f = −σ [f_c,σ + (f_s,σ − f_c,σ) e^{−(θ̇/v_s)²}]``;
*stick* θ̇ ≡ 0 while the drive ``d = u − τ`` lies in ``[−f_s,−, f_s,+]``. Events: in slip
θ̇ = 0 (then stick if d is within the break-away levels, else slip on in direction sign d);
in stick d = f_s,+ or d = −f_s,− (then slip in that direction).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp


@dataclass(frozen=True)
class MotorJoint:
    J: float
    H: float
    k: float
    D: float
    g: float
    B: float
    B_neg: float
    fc: float
    fs: float
    fc_neg: float
    fs_neg: float
    vs: float


@dataclass(frozen=True)
class Phase:
    t0: float
    t1: float
    mode: int  # 0 stick, ±1 slip
    sol: object


def simulate(P: MotorJoint, u: Callable[[float], float], duration: float) -> list[Phase]:
    """Phases of the motion from rest at θ = q = 0 (stuck), up to ``duration``."""

    def tau(s):
        return P.k * (s[0] - s[2]) + P.D * (s[1] - s[3])

    def slip_rhs(sigma):
        fc, fs, B = (P.fc, P.fs, P.B) if sigma > 0 else (P.fc_neg, P.fs_neg, P.B_neg)

        def rhs(t, s):
            friction = -sigma * (fc + (fs - fc) * math.exp(-((s[1] / P.vs) ** 2)))
            ta = tau(s)
            return [s[1], (u(t) - B * s[1] - ta + friction) / P.J, s[3], (ta - P.g) / P.H]

        return rhs

    def stick_rhs(t, s):
        return [0.0, 0.0, s[3], (tau(s) - P.g) / P.H]

    def drive(t, s):
        return u(t) - tau(s)

    phases: list[Phase] = []
    t, s, mode = 0.0, np.zeros(4), 0
    opts = {"method": "DOP853", "rtol": 1e-11, "atol": 1e-13, "dense_output": True,
            "max_step": 1e-3}  # fmt: skip
    while t < duration - 1e-12:
        if mode == 0:
            up = lambda t, s: drive(t, s) - P.fs  # noqa: E731
            down = lambda t, s: drive(t, s) + P.fs_neg  # noqa: E731
            up.terminal = down.terminal = True
            r = solve_ivp(stick_rhs, (t, duration), s, events=(up, down), **opts)
            phases.append(Phase(t, float(r.t[-1]), 0, r.sol))
            t, s = float(r.t[-1]), r.y[:, -1].copy()
            if r.status == 1:
                mode = 1 if len(r.t_events[0]) else -1
            continue
        zero = lambda t, s: s[1]  # noqa: E731
        zero.terminal = True
        zero.direction = -mode
        r = solve_ivp(slip_rhs(mode), (t, duration), s, events=zero, **opts)
        phases.append(Phase(t, float(r.t[-1]), mode, r.sol))
        t, s = float(r.t[-1]), r.y[:, -1].copy()
        if r.status == 1:
            s[1] = 0.0
            d = drive(t, s)
            mode = 0 if -P.fs_neg <= d <= P.fs else (1 if d > 0 else -1)
    return phases


def sample(phases: list[Phase], times: np.ndarray) -> np.ndarray:
    """State (θ, θ̇, q, q̇) at ``times``."""
    out = np.empty((len(times), 4))
    for i, t in enumerate(times):
        ph = next((p for p in phases if p.t0 <= t <= p.t1), phases[-1])
        out[i] = ph.sol(t)
    return out
