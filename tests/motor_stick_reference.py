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


@dataclass(frozen=True)
class MotorCoulombJoint(MotorJoint):
    """:class:`MotorJoint` whose joint torque is ``k x + p x³ + F + D ẋ`` with a rigid
    Coulomb element F of limit ``c`` (stick: ẋ ≡ 0 while the torque it must carry is within
    ±c; slip: F = σ c)."""

    p: float = 0.0
    c: float = 0.0


@dataclass(frozen=True)
class Phase2:
    t0: float
    t1: float
    motor: int  # 0 stick, ±1 slip
    joint: int
    sol: object


def simulate_two(P: MotorCoulombJoint, u: Callable[[float], float], duration: float):
    """Phases of motor and joint stick–slip from rest (both stuck) up to ``duration``.

    Modes (m, j): slipping elements follow their friction laws; a stuck motor has θ̇ ≡ 0; a
    stuck joint makes rotor and link one body, (J + H) θ̈ = u − B θ̇ + f_m − g, and carries
    ``F_req = g + H θ̈ − k x − p x³``; both stuck, everything is still (F_req = g − k x − p x³,
    the motor holds u − g). Every event (a velocity reaching zero, a held torque reaching its
    limit) re-derives a consistent mode pair from the state.
    """

    def spring(s):
        x = s[0] - s[2]
        return P.k * x + P.p * x**3

    def motor_friction(w, m):
        fc, fs, B = (P.fc, P.fs, P.B) if m > 0 else (P.fc_neg, P.fs_neg, P.B_neg)
        return -m * (fc + (fs - fc) * math.exp(-((w / P.vs) ** 2))) - B * w

    def joint_torque(s, j):
        return spring(s) + j * P.c + P.D * (s[1] - s[3])

    def f_req(t, s, m):
        if m == 0:
            return P.g - spring(s)
        acc = (u(t) + motor_friction(s[1], m) - P.g) / (P.J + P.H)
        return P.g + P.H * acc - spring(s)

    def motor_drive(t, s, j):
        return u(t) - (P.g if j == 0 else joint_torque(s, j))

    def rhs(m, j):
        def f(t, s):
            if m == 0 and j == 0:
                return [0.0, 0.0, 0.0, 0.0]
            if j == 0:
                acc = (u(t) + motor_friction(s[1], m) - P.g) / (P.J + P.H)
                return [s[1], acc, s[3], acc]
            tau = joint_torque(s, j)
            link = [s[3], (tau - P.g) / P.H]
            if m == 0:
                return [0.0, 0.0, *link]
            return [s[1], (u(t) + motor_friction(s[1], m) - tau) / P.J, *link]

        return f

    def consistent(t, s, m, j):
        for _ in range(4):
            if j == 0:
                F = f_req(t, s, m)
                if abs(F) > P.c:
                    j = 1 if F > 0 else -1
                    continue
            if m == 0:
                d = motor_drive(t, s, j)
                if not -P.fs_neg <= d <= P.fs:
                    m = 1 if d > 0 else -1
                    continue
            break
        return m, j

    def events(m, j):
        evs = []
        if m != 0:
            e = lambda t, s: s[1]  # noqa: E731
            e.direction = -m
            evs.append(("motor_stop", e))
        else:
            evs.append(("motor_break", lambda t, s: motor_drive(t, s, j) - P.fs))
            evs.append(("motor_break", lambda t, s: motor_drive(t, s, j) + P.fs_neg))
        if j != 0:
            e = lambda t, s: s[1] - s[3]  # noqa: E731
            e.direction = -j
            evs.append(("joint_stop", e))
        else:
            evs.append(("joint_break", lambda t, s: f_req(t, s, m) - P.c))
            evs.append(("joint_break", lambda t, s: f_req(t, s, m) + P.c))
        for _, e in evs:
            e.terminal = True
        return evs

    phases: list[Phase2] = []
    t, s, (m, j) = 0.0, np.zeros(4), (0, 0)
    m, j = consistent(t, s, m, j)
    opts = {"method": "DOP853", "rtol": 1e-11, "atol": 1e-13, "dense_output": True,
            "max_step": 1e-3}  # fmt: skip
    while t < duration - 1e-12:
        evs = events(m, j)
        r = solve_ivp(rhs(m, j), (t, duration), s, events=[e for _, e in evs], **opts)
        phases.append(Phase2(t, float(r.t[-1]), m, j, r.sol))
        t, s = float(r.t[-1]), r.y[:, -1].copy()
        if r.status != 1:
            break
        fired = next(name for (name, _), te in zip(evs, r.t_events, strict=True) if len(te))
        if fired == "motor_stop":
            m, s[1] = 0, 0.0
            if j == 0:
                s[3] = 0.0
        elif fired == "joint_stop":
            j = 0
            s[3] = s[1]
        elif fired == "motor_break":
            m = 1 if motor_drive(t, s, j) > 0 else -1
        else:
            j = 1 if f_req(t, s, m) > 0 else -1
        m, j = consistent(t, s, m, j)
    return phases
