"""The MuJoCo arm against an independent scipy integration of the 2-link flexible-joint model.

The reference is written from a Lagrangian, not from flexbed or MuJoCo: link angles q (q_1
absolute, q_2 relative), motor angles θ (θ_2 relative to link 1), v = (q̇_1, q̇_2, θ̇_1, θ̇_2),

    T = ½ vᵀ M(q_2) v,   V = g₀ [a_1 sin q_1 + a_2 sin(q_1 + q_2)],
    M v̇ = Q − (∂M/∂q_2) q̇_2 v + ½ e_{q2} vᵀ (∂M/∂q_2) v − ∂V/∂q,
    Q = (τ_1, τ_2, u_1 − τ_1, u_2 − τ_2),   τ_j = k_j x_j + p_j x_j³ + D_j ẋ_j,   x = θ − q,

with the link-side block of M the textbook two-link matrix (a + 2b cos q_2, d + b cos q_2; ·, d)
built from the point/rod masses and inertias transcribed from ``mjcf/arm2/arm2.xml``, the
reflected rotor inertias J_j on the motor diagonal, and the motor-2 rotor body (inertia I_r2,
spinning at q̇_1 + θ̇_2) coupling q_1 and θ_2.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from controllers import Controller, ControlStep
from flexbed.sim.arm_dynamics import (
    Arm2Params,
    build_arm2,
    build_rigid_arm2,
    gravity_torque,
    inertia_bounds,
    link_mass_matrix,
)
from flexbed.sim.plant import CompliantJoint, Plant
from flexbed.sim.simulation import ClosedLoop
from hysteresis import JointTorqueLaw

# Transcribed from mjcf/arm2/arm2.xml (payload 1 kg sphere r = 0.05 m).
G0 = 9.81
L1, LC1, M1, I1 = 0.5, 0.25, 4.0, 0.083333
MS, IS = 1.2, 0.0015  # motor-2 stator on link 1
MR, IR2 = 0.3, 1e-6  # motor-2 rotor body, spins at q̇1 + θ̇2
IR1 = 1e-6  # motor-1 flange
L2, LC2, M2, I2 = 0.4, 0.2, 2.0, 0.026667
MP = 1.0
IP = 0.4 * MP * 0.05**2
J1, J2 = 100**2 * 1e-4, 100**2 * 4e-5
K = (1e4, 5e3)
P = (1e7, 5e6)
D = (5.0, 2.0)

A = I1 + M1 * LC1**2 + IS + (MS + MR) * L1**2 + I2 + M2 * (L1**2 + LC2**2)
A += IP + MP * (L1**2 + L2**2) + IR2
B = M2 * L1 * LC2 + MP * L1 * L2
DD = I2 + M2 * LC2**2 + IP + MP * L2**2
A1 = M1 * LC1 + (MS + MR + M2 + MP) * L1
A2 = M2 * LC2 + MP * L2


def mass_matrix(q2: float) -> tuple[np.ndarray, np.ndarray]:
    c, s = math.cos(q2), math.sin(q2)
    M = np.zeros((4, 4))
    M[0, 0] = A + 2 * B * c
    M[0, 1] = M[1, 0] = DD + B * c
    M[1, 1] = DD
    M[0, 3] = M[3, 0] = IR2
    M[2, 2] = J1 + IR1
    M[3, 3] = J2 + IR2
    dM = np.zeros((4, 4))
    dM[0, 0] = -2 * B * s
    dM[0, 1] = dM[1, 0] = -B * s
    return M, dM


def gravity(q: np.ndarray) -> np.ndarray:
    c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
    return np.array([G0 * (A1 * c1 + A2 * c12), G0 * A2 * c12])


def torque(t: float) -> np.ndarray:
    return np.array(
        [40.0 + 30.0 * math.sin(2 * math.pi * 1.5 * t), 8.0 + 6.0 * math.sin(2 * math.pi * 2.3 * t)]
    )


def rhs(t: float, y: np.ndarray, lag: float) -> np.ndarray:
    q, th, v = y[0:2], y[2:4], y[4:8]
    qd, thd = v[0:2], v[2:4]
    x, xd = th - q, thd - qd
    tau = np.array([K[j] * x[j] + P[j] * x[j] ** 3 + D[j] * xd[j] for j in range(2)])
    u = torque(t - lag)
    M, dM = mass_matrix(q[1])
    Q = np.concatenate([tau, u - tau])
    Q[:2] -= gravity(q)
    Q -= dM @ v * v[1]
    Q[1] += 0.5 * v @ dM @ v
    return np.concatenate([qd, thd, np.linalg.solve(M, Q)])


class TwoSines(Controller):
    """Open-loop u_j(t) on both motors (reads nothing)."""

    sensors = ()
    actuators = ("motor_1", "motor_2")
    internal_names = ()

    def initial_state(self, y0: np.ndarray) -> np.ndarray:
        return np.zeros(0)

    def step(self, t: float, y: np.ndarray, state: np.ndarray) -> ControlStep:
        return ControlStep(torque(t), state, np.zeros(0))


def test_rigid_copy_matches_the_analytic_two_link_model():
    """M(q) and g(q) of the rigid copy equal the transcribed Lagrangian (rtol 1e-6)."""
    rigid = build_rigid_arm2(Arm2Params())
    for q in ([0.0, 0.0], [0.7, -1.1], [-2.0, 2.9]):
        H = link_mass_matrix(rigid, q)
        M, _ = mass_matrix(q[1])
        # up to the motor bodies' own spin inertias (1e-6), which the rigid copy lumps in
        np.testing.assert_allclose(H, M[:2, :2], atol=3e-6)
        np.testing.assert_allclose(gravity_torque(rigid, q), gravity(np.array(q)), rtol=1e-9)
    b = inertia_bounds(Arm2Params(), n_grid=72)
    assert abs(b.diag_max[0] - (A + 2 * B)) < 1e-5 and abs(b.diag_min[0] - (A - 2 * B)) < 1e-5
    assert abs(b.diag_min[1] - DD) < 2e-6 and abs(b.diag_max[1] - DD) < 2e-6


def test_rk4_arm_matches_scipy_lagrangian():
    """Cubic laws, gravity, two-tone motor torques, 1 s from rest (x = 0) at q = (−0.3, 0.8).

    MuJoCo holds u(t_k) over each step; the reference is driven by u(t − dt/2) (zero-order
    hold ≈ half-step delay). Measured: |Δθ|, |Δq| ≤ 1.4e-7 rad (θ swings 2.2 / 1.7 rad),
    |Δx| ≤ 2.0e-9 rad (peaks 8.1e-3 / 4.0e-3 rad). Tolerances 1e-6 rad on θ and q, 2e-8 on x.
    """
    params = Arm2Params()
    plant = Plant(
        build_arm2(params),
        [
            CompliantJoint(f"torsion_{j + 1}", JointTorqueLaw.cubic(K[j], P[j], D[j]))
            for j in (0, 1)
        ],
    )
    q0 = np.array([-0.3, 0.8])
    plant.reset(qpos=np.array([q0[0], 0.0, q0[1], 0.0]))
    loop = ClosedLoop(plant, TwoSines())
    rec = loop.new_recorder()
    with plant.callback_installed():
        loop.start()
        loop.run(round(1.0 / params.dt), rec)
    tr = rec.trajectory()
    s = "plant/sensors"
    sim = {
        name: np.column_stack([tr.channel(s, f"{name}_{j}") for j in (1, 2)])
        for name in ("motor_angle", "link_angle", "torsion")
    }
    y0 = np.concatenate([q0, q0, np.zeros(4)])
    ref = solve_ivp(
        rhs,
        (0.0, float(tr.time[-1])),
        y0,
        method="DOP853",
        t_eval=tr.time,
        args=(params.dt / 2,),
        rtol=1e-11,
        atol=1e-12,
        max_step=1e-3,
    )
    q_ref, th_ref = ref.y[0:2].T, ref.y[2:4].T
    assert np.abs(sim["motor_angle"] - th_ref).max() < 1e-6
    assert np.abs(sim["link_angle"] - q_ref).max() < 1e-6
    assert np.abs(sim["torsion"] - (th_ref - q_ref)).max() < 2e-8
    assert np.abs(th_ref - th_ref[0]).max() > 1.0  # the arm really moves
    assert np.abs(sim["torsion"]).max() > 3e-3  # and really loads its joints
