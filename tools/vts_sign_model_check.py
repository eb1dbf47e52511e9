"""Evidence for docs/vts-claims.md: the hysteresis cases with a non-sticking Coulomb term.

Replaces the sticking stop element of eq. (39) by c·tanh(ẋ/ε) (ε = 0.01 rad/s), a sign()
that cannot hold torque at rest, and reports the link angle q at 2, 5 and 20 s.

Near ẋ = 0 that term is a damper of c/ε = 10⁵ N m s/rad: the torsion mode then has an
eigenvalue ≈ −c/ε·(1/J + 1/H) = −1.5·10⁵ s⁻¹, far beyond explicit RK4's stability limit
(|λ·dt| ≤ 2.79) at dt = 10⁻⁴. So the closed loop is integrated here as one stiff ODE with
scipy's Radau and LSODA and the analytic Jacobian (rtol 1e-9, checked at 1e-11), in continuous
time: the VTS observer is its continuous form ṙ = L (τ − r) (the discrete one at T = 10⁻⁴
differs by O(L·T) = 10⁻³ relative in r), and cross-checked against flexbed's own discrete loop
(RK4, control period 10⁻⁴) at physics steps dt = 2·10⁻⁶ and 10⁻⁶ (|λ·dt| = 0.3 and 0.15),
up to 2 s, in the gravity case with VTS (about a CPU-minute).

Usage: python tools/vts_sign_model_check.py [--quick]   (--quick: skip the flexbed cross-check)
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from flexbed.scenarios import get
from flexbed.scenarios.joint import make_plant
from flexbed.scenarios.vts import make_controller
from flexbed.sim.plant import CompliantJoint, Plant
from flexbed.sim.simulation import ClosedLoop
from hysteresis import JointTorqueLaw, Polynomial
from hysteresis.elementary import cubic_inverse

EPS = 0.01
TIMES = (2.0, 5.0, 20.0)
RTOL = 1e-9


@dataclass(frozen=True)
class TanhLaw(JointTorqueLaw):
    """τ = k x + p x³ + c tanh(ẋ/ε) + D ẋ (the non-sticking sign model)."""

    c: float = 1000.0
    eps: float = EPS

    def torque(self, x, xdot, state):
        return (
            self.torsion_map.output(x, state)
            + self.damping * xdot
            + self.c * math.tanh(xdot / self.eps)
        )


def closed_loop(P, feedback: str):
    """ẏ and its Jacobian for y = (θ, θ̇, q, q̇, r):
    J θ̈ = u − τ − B θ̇, H q̈ = τ − g, ṙ = L (τ − r), u = u_ff + Kp (−θ + x_fb) − Kd θ̇."""
    u_ff = P.g if P.gravity_ff else 0.0

    def parts(y):
        th, thd, q, qd, r = y
        x, xd = th - q, thd - qd
        tau = P.k * x + P.p * x**3 + P.c * math.tanh(xd / EPS) + P.D * xd
        if feedback == "vts":
            x_fb = cubic_inverse(P.k, P.p, r)
            dfb = np.array([0.0, 0.0, 0.0, 0.0, 1.0 / (P.k + 3 * P.p * x_fb**2)])
        elif feedback == "encoder":
            x_fb, dfb = x, np.array([1.0, 0.0, -1.0, 0.0, 0.0])
        else:
            x_fb, dfb = 0.0, np.zeros(5)
        u = u_ff + P.kp * (-th + x_fb) - P.kd * thd
        return x, xd, tau, u, dfb

    def rhs(t, y):
        _, _, tau, u, _ = parts(y)
        return [y[1], (u - tau - P.B * y[1]) / P.J, y[3], (tau - P.g) / P.H, P.L * (tau - y[4])]

    def jac(t, y):
        x, xd, _, _, dfb = parts(y)
        tx = P.k + 3 * P.p * x**2
        txd = P.c / EPS * (1.0 - math.tanh(xd / EPS) ** 2) + P.D
        dtau = np.array([tx, txd, -tx, -txd, 0.0])
        du = P.kp * dfb + np.array([-P.kp, -P.kd, 0.0, 0.0, 0.0])
        out = np.zeros((5, 5))
        out[0, 1] = out[2, 3] = 1.0
        out[1] = (du - dtau - np.array([0.0, P.B, 0.0, 0.0, 0.0])) / P.J
        out[3] = dtau / P.H
        out[4] = P.L * (dtau - np.array([0.0, 0.0, 0.0, 0.0, 1.0]))
        return out

    return rhs, jac


def stiff_q(P, feedback: str, method: str, rtol: float) -> list[float]:
    rhs, jac = closed_loop(P, feedback)
    sol = solve_ivp(
        rhs, (0.0, TIMES[-1]), [P.theta0, 0.0, P.theta0, 0.0, 0.0], method=method, jac=jac,
        rtol=rtol, atol=rtol * 1e-2, t_eval=TIMES,
    )  # fmt: skip
    if not sol.success:
        raise RuntimeError(f"{method}: {sol.message}")
    return [float(v) for v in sol.y[2]]


def flexbed_q(P, feedback: str, dt: float, until: float) -> float:
    """flexbed's discrete loop (control period 10⁻⁴) with the tanh law at physics step dt."""
    every = round(1e-4 / dt)
    P = dataclasses.replace(P, torsion_feedback=feedback, dt=dt, control_every=every)
    base = make_plant(P)
    plant = Plant(base.model, [CompliantJoint("torsion", TanhLaw(Polynomial(P.k, P.p), P.D))])
    plant.reset(qpos=np.array([P.theta0, 0.0]))
    loop = ClosedLoop(plant, make_controller(P), every)
    with plant.callback_installed():
        loop.start()
        loop.run(round(until / dt))
    return float(plant.data.sensordata[3])  # link_angle


def main() -> None:
    quick = "--quick" in sys.argv
    print("q [rad] at t = 2, 5, 20 s with Coulomb term c·tanh(ẋ/0.01)")
    for name in ("vts.hyst_nograv", "vts.hyst_grav"):
        for fb in ("none", "vts", "encoder"):
            P = dataclasses.replace(get(name).defaults, torsion_feedback=fb)
            t0 = time.perf_counter()
            radau = stiff_q(P, fb, "Radau", RTOL)
            lsoda = stiff_q(P, fb, "LSODA", RTOL)
            tight = stiff_q(P, fb, "Radau", RTOL / 100)
            spread = max(abs(a - b) for a, b in zip(radau + radau, lsoda + tight, strict=True))
            line = (
                f"{name:16s} {fb:8s} Radau " + " ".join(f"{v:+.5e}" for v in radau)
                + f"  max |Radau-LSODA|, |rtol x1/100| = {spread:.1e}"
            )  # fmt: skip
            if not quick and fb == "vts" and name == "vts.hyst_grav":
                fine = [flexbed_q(P, fb, dt, TIMES[0]) for dt in (2e-6, 1e-6)]
                line += f"\n  flexbed RK4 q(2 s): dt=2e-6 {fine[0]:+.5e}, dt=1e-6 {fine[1]:+.5e}"
            print(line + f"  ({time.perf_counter() - t0:.1f} s)", flush=True)


if __name__ == "__main__":
    main()
