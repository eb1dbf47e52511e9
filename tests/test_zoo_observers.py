"""The zoo's torque observers against independent references.

Gains: the Kalman filter's steady-state gain against ``scipy.linalg.solve_discrete_are``, the
Luenberger and ESO error poles where they were placed (characteristic polynomial, eigenvalues).
Convergence: each observer, fed the exact motor-side signals of a plant computed in closed form
(motor J θ̈ = u − τ with τ, u constant: θ̇ linear, θ quadratic in t), reaches the true torque
with the designed error decay; on the two-mass model (integrated by ``solve_ivp``), the
model-based observers' error follows ((I − L C) Φ)^n e_0.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from controllers.dob import DisturbanceObserver
from controllers.eso import extended_state_observer
from controllers.torsion_pd import TorsionFeedbackPD
from controllers.two_mass import H_NOMINAL, TwoMassModel, riccati_doubling
from controllers.two_mass_observers import (
    C_MOTOR,
    LUENBERGER_SPREAD,
    kalman_intensity,
    kalman_observer,
    luenberger_observer,
    noise_covariances,
)
from controllers.vts import TorsionInverse, VTSObserver
from flexbed.vts_table import TABLE_I

T = 1e-4
MODEL = TwoMassModel(TABLE_I.J, H_NOMINAL, TABLE_I.k, TABLE_I.D, TABLE_I.B, T)
LINEAR = TorsionInverse(TABLE_I.k)


def test_the_rule_reproduces_table_I_gains():
    """ω_c = √(k/H_nominal) = 100 rad/s: Kp = J ω_c², Kd = 2 J ω_c are the paper's gains."""
    assert MODEL.omega_lr == pytest.approx(100.0, rel=1e-15)
    assert MODEL.pd_gains() == pytest.approx((TABLE_I.Kp, TABLE_I.Kd), rel=1e-15)


def test_discretisation_matches_scipy_cont2discrete():
    import scipy.signal

    A, b = MODEL.continuous(with_load=True)
    ref = scipy.signal.cont2discrete((A, b[:, None], np.eye(5), np.zeros((5, 1))), T, "zoh")
    phi, gamma = MODEL.discrete(with_load=True)
    np.testing.assert_allclose(phi, ref[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(gamma, ref[1].ravel(), rtol=1e-10, atol=1e-18)


def test_riccati_doubling_matches_scipy():
    phi, _ = MODEL.discrete(with_load=True)
    Q, R = noise_covariances(MODEL, 1e12)
    X = riccati_doubling(phi.T, C_MOTOR.T, Q, R)
    ref = scipy.linalg.solve_discrete_are(phi.T, C_MOTOR.T, Q, R)
    np.testing.assert_allclose(X, ref, rtol=1e-7, atol=1e-12 * np.max(np.abs(ref)))


def test_kalman_gain_is_the_steady_state_gain_of_solve_discrete_are():
    obs = kalman_observer(MODEL)
    phi, _ = MODEL.discrete(with_load=True)
    Q, R = noise_covariances(MODEL, kalman_intensity(MODEL))
    P = scipy.linalg.solve_discrete_are(phi.T, C_MOTOR.T, Q, R)  # a-priori covariance
    L = P @ C_MOTOR.T @ np.linalg.inv(C_MOTOR @ P @ C_MOTOR.T + R)
    np.testing.assert_allclose(np.array(obs.gain), L, rtol=1e-6, atol=1e-9 * np.max(np.abs(L)))
    # the rule: the slowest error pole at e^{−ω_o T}
    assert np.max(np.abs(obs.error_poles())) == pytest.approx(
        math.exp(-MODEL.omega_o * T), abs=1e-9
    )


def test_luenberger_error_poles_are_where_placed():
    poles = np.sort(np.abs(luenberger_observer(MODEL).error_poles()))
    placed = np.sort(np.exp(-np.array(LUENBERGER_SPREAD) * MODEL.omega_o * T))
    np.testing.assert_allclose(poles, placed, rtol=1e-8)


def test_eso_error_poles_are_a_triple_pole_at_beta():
    beta = math.exp(-MODEL.omega_o * T)
    obs = extended_state_observer(MODEL)
    closed = (np.eye(3) - np.array(obs.gain) @ np.array(obs.C)) @ np.array(obs.phi)
    np.testing.assert_allclose(np.poly(closed), np.poly([beta] * 3), rtol=0, atol=1e-12)


def _motor_signals(tau: float, u: float, n: int, theta0=0.3, v0=-2.0):
    """Exact θ_n, θ̇_n of J θ̈ = u − τ (B = 0) sampled at nT."""
    t = np.arange(n) * T
    a = (u - tau) / TABLE_I.J
    return theta0 + v0 * t + 0.5 * a * t * t, v0 + a * t


@pytest.mark.parametrize(
    "observer, pole",
    [
        (VTSObserver(TABLE_I.J, MODEL.omega_o, T), math.exp(-MODEL.omega_o * T)),
        (DisturbanceObserver(TABLE_I.J, MODEL.omega_o, T), 1 - MODEL.omega_o * T),
        (extended_state_observer(MODEL), math.exp(-MODEL.omega_o * T)),
    ],
    ids=["vts", "dob", "eso"],
)
def test_motor_side_observer_converges_to_a_constant_torque_at_its_rate(observer, pole):
    """τ = 1500 N m constant, u = 400 N m held: the estimate error decays to 0; for VTS and
    the DOB exactly geometrically (ratio e^{−LT}, 1 − gT), for the ESO (a model that is exact
    for constant f = −τ/J) as −J [0, 0, 1] ((I − L C) Φ)^n e_0 of its triple pole."""
    tau, u, n = 1500.0, 400.0, 4000
    theta, vel = _motor_signals(tau, u, n)
    ctl = TorsionFeedbackPD(0.0, 0.0, LINEAR, observer, "none")
    y = np.array([theta[0], vel[0], u])
    state = ctl.initial_state(y)
    err = []
    for i in range(n):
        y = np.array([theta[i], vel[i], u])
        step = ctl.step(i * T, y, state)
        state = step.state
        err.append(step.internals[0] - tau)
    err = np.array(err)
    assert abs(err[-1]) < 1e-6 * tau
    if not hasattr(observer, "phi"):
        ratios = err[10:200] / err[9:199]
        np.testing.assert_allclose(ratios, pole, rtol=1e-9)
    else:
        closed = (np.eye(3) - np.array(observer.gain) @ np.array(observer.C)) @ np.array(
            observer.phi
        )
        e0 = np.array([0.0, 0.0, tau / TABLE_I.J])  # f̂_0 = 0, f = −τ/J
        pred = [-TABLE_I.J * (np.linalg.matrix_power(closed, i) @ e0)[2] for i in range(1, 400)]
        np.testing.assert_allclose(err[1:400], pred, rtol=0, atol=1e-9 * tau)


def _two_mass_run(H: float, n: int):
    """θ, θ̇, τ of the linear two-mass model with load d under a held sine torque, integrated
    by solve_ivp (an independent reference for the discrete model)."""
    k, D, J, d = TABLE_I.k, TABLE_I.D, TABLE_I.J, 800.0
    us = 600.0 * np.sin(2 * np.pi * 3.0 * np.arange(n) * T) + d
    x = np.array([0.0, 0.0, 0.0, 0.0])
    out = []
    for i in range(n):
        out.append((x[0], x[1], k * (x[0] - x[2]) + D * (x[1] - x[3])))

        def f(t, s, u=us[i]):
            tq = k * (s[0] - s[2]) + D * (s[1] - s[3])
            return [s[1], (u - tq) / J, s[3], (tq - d) / H]

        x = scipy.integrate.solve_ivp(f, (0, T), x, method="DOP853", rtol=1e-12, atol=1e-14).y[
            :, -1
        ]
    return np.array(out), us


@pytest.mark.parametrize(
    "design", [kalman_observer, luenberger_observer], ids=["kalman", "luenberger"]
)
def test_two_mass_observer_error_follows_its_error_dynamics(design):
    """On the model itself (H = H_nominal, load 800 N m, x̂_0 with d̂ = 0) the torque error is
    c_τ ((I − L C) Φ)^n e_0, and it decays to 0."""
    n = 800
    obs = design(MODEL, 0.0)
    sig, us = _two_mass_run(H_NOMINAL, n)
    ctl = TorsionFeedbackPD(0.0, 0.0, LINEAR, obs, "none")
    state = ctl.initial_state(np.array([sig[0, 0], sig[0, 1], 0.0]))
    est = []
    for i in range(n):
        u_prev = us[i - 1] if i else 0.0
        step = ctl.step(i * T, np.array([sig[i, 0], sig[i, 1], u_prev]), state)
        state = step.state
        est.append(step.internals[0])
    err = np.array(est) - sig[:, 2]
    closed = (np.eye(5) - np.array(obs.gain) @ C_MOTOR) @ np.array(obs.phi)
    e0 = np.array([0, 0, 0, 0, -800.0])  # only the load is unknown at the start
    c_tau = np.array(obs.c_tau)
    predicted = [c_tau @ np.linalg.matrix_power(closed, i) @ e0 for i in range(1, n)]
    np.testing.assert_allclose(err[1:], predicted, rtol=0, atol=1e-5 * 800)
    assert abs(err[-1]) < 1e-3 * abs(err).max()


@pytest.mark.parametrize(
    "observer, pole",
    [
        (VTSObserver(TABLE_I.J, MODEL.omega_o, T, 50.0), math.exp(-MODEL.omega_o * T)),
        (DisturbanceObserver(TABLE_I.J, MODEL.omega_o, T, 50.0), 1 - MODEL.omega_o * T),
    ],
    ids=["vts", "dob"],
)
def test_motor_side_observer_with_viscous_friction_estimates_the_joint_torque(observer, pole):
    """Motor with viscous friction B = 50 N m s: θ̇_n = θ̇_{n−1} + (T/J)(u − τ − B θ̇_{n−1})
    (torques held over each period). Both observers subtract the known friction inside their
    filter, so the joint-torque error still decays exactly geometrically (e^{−LT}, 1 − gT)."""
    tau, u, n, B = 1500.0, 400.0, 600, 50.0
    vel = [-2.0]
    for _ in range(n - 1):
        vel.append(vel[-1] + T / TABLE_I.J * (u - tau - B * vel[-1]))
    ctl = TorsionFeedbackPD(0.0, 0.0, LINEAR, observer, "none")
    state = ctl.initial_state(np.array([0.0, vel[0], u]))
    err = []
    for i in range(n):
        step = ctl.step(i * T, np.array([0.0, vel[i], u]), state)
        state = step.state
        err.append(step.internals[0] - tau)
    err = np.array(err)
    np.testing.assert_allclose(err[10:200] / err[9:199], pole, rtol=1e-9)
