"""Independent scipy integrations of the flexible-joint equations (VTS paper eqs. 1–3).

Written from the equations, not from flexbed's code:

    H q̈ = τ − g,   J θ̈ = u(t) − τ − B θ̇,   τ = k x + p x³ + F + D ẋ,   x = θ − q

``F`` is a Coulomb slider of limit ``c`` behind a pre-sliding spring ``k_s`` (a Jenkins
element), integrated as a hybrid system: in the *stuck* mode ``Ḟ = k_s ẋ``; when |F| reaches c
the mode becomes *sliding* with F = ±c until ẋ changes sign. Mode switches are located by
solve_ivp's event detection, so the reference has no step-size dependence beyond ``rtol``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp


@dataclass(frozen=True)
class JointEquations:
    J: float
    H: float
    k: float
    p: float = 0.0
    D: float = 0.0
    B: float = 0.0
    g: float = 0.0
    c: float = 0.0
    k_s: float = 1.0


def integrate(
    eq: JointEquations,
    u: Callable[[float], float],
    t_eval: np.ndarray,
    theta0: float = 0.0,
    rtol: float = 1e-11,
    atol: float = 1e-12,
) -> dict[str, np.ndarray]:
    """States θ, θ̇, q, q̇, x, F at ``t_eval`` from rest at θ = q = theta0, F = 0."""

    def rhs(t, y, mode):
        th, thd, q, qd, F = y
        x, xd = th - q, thd - qd
        Fc = F if mode == 0 else mode * eq.c
        tau = eq.k * x + eq.p * x**3 + Fc + eq.D * xd
        dF = eq.k_s * xd if (mode == 0 and eq.c > 0) else 0.0
        return [thd, (u(t) - tau - eq.B * thd) / eq.J, qd, (tau - eq.g) / eq.H, dF]

    t0, t_end = float(t_eval[0]), float(t_eval[-1])
    remaining = np.asarray(t_eval, dtype=float)
    y = np.array([theta0, 0.0, theta0, 0.0, 0.0])
    mode = 0
    ts, ys = [], []
    while len(remaining):
        events = []
        if eq.c > 0 and mode == 0:
            up = lambda t, y, mode: y[4] - eq.c  # noqa: E731
            lo = lambda t, y, mode: y[4] + eq.c  # noqa: E731
            up.terminal = lo.terminal = True
            up.direction, lo.direction = 1, -1
            events = [up, lo]
        elif mode != 0:
            rev = lambda t, y, mode: y[1] - y[3]  # noqa: E731
            rev.terminal = True
            rev.direction = -mode
            events = [rev]
        sol = solve_ivp(
            rhs,
            (t0, t_end),
            y,
            method="DOP853",
            t_eval=remaining,
            args=(mode,),
            rtol=rtol,
            atol=atol,
            events=events or None,
            max_step=1e-3,
        )
        ts.append(sol.t)
        ys.append(np.reshape(sol.y, (5, -1)))
        if sol.status != 1:
            break
        hit = next(i for i, te in enumerate(sol.t_events) if len(te))
        t0 = float(sol.t_events[hit][0])
        y = sol.y_events[hit][0].copy()
        if mode == 0:
            mode = 1 if hit == 0 else -1
            y[4] = mode * eq.c
        else:
            mode = 0
        remaining = remaining[remaining > t0]
    t = np.concatenate(ts)
    Y = np.concatenate(ys, axis=1)
    th, thd, q, qd, F = Y
    return {"t": t, "theta": th, "theta_dot": thd, "q": q, "q_dot": qd, "x": th - q, "F": F}
