"""The zoo's controllers against independent references.

* one source: :class:`TorsionFeedbackPD` with a VTS observer is :class:`VTSController` bit for
  bit on a random measurement stream;
* the LQR gain against ``scipy.linalg.solve_discrete_are``; the closed-loop poles of the linear
  model (LQR, singular perturbation, sliding mode inside its layer) stable over H ∈ [0.5, 2];
* regulation of the linear plant (the two-mass model with load, discretised by
  ``scipy.signal.cont2discrete``, true H ≠ the design's) to the analytic steady state: q = θ_r
  with x = g/k for every entry with torsion feedback, q = −g/k for the motor PD.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from controllers import VTSController
from controllers.lqr import Q_LINK, lqr_gain, lqr_weight
from controllers.singular_perturbation import singular_perturbation_gain
from controllers.torsion_pd import TorsionFeedbackPD
from controllers.two_mass import TwoMassModel
from controllers.vts import TorsionInverse, VTSObserver
from controllers.zoo import ENTRIES, JointDesign, build
from flexbed.vts_table import TABLE_I

T = 1e-4
G = TABLE_I.g
LINEAR = JointDesign(TABLE_I.J, TABLE_I.k, 0.0, 0.0, 1e7, TABLE_I.D, 0.0, T, u_ff=G)
MODEL = LINEAR.model


@pytest.mark.parametrize("source", ["vts", "encoder", "none"])
@pytest.mark.parametrize("kind", ["memoryless", "hysteretic"])
def test_torsion_pd_with_vts_is_vts_controller_bit_for_bit(source, kind):
    inv = TorsionInverse(1e4, 1e4, 1e3, 1e7, kind)
    obs = VTSObserver(1.0, 300.0, T, 0.5)
    ref = VTSController(1e4, 200.0, obs, inv, source, 0.1, 2000.0)
    fb = {"vts": "observer", "encoder": "encoder", "none": "none"}[source]
    ctl = TorsionFeedbackPD(1e4, 200.0, inv, obs, fb, 0.1, 2000.0)  # type: ignore[arg-type]
    rng = np.random.default_rng(4)
    ys = rng.normal(size=(300, 4)) * [0.3, 5.0, 3000.0, 0.3]
    s_ref, s = ref.initial_state(ys[0]), ctl.initial_state(ys[0])
    for i, y in enumerate(ys):
        a, b = ref.step(i * T, y, s_ref), ctl.step(i * T, y, s)
        assert a.u.tobytes() == b.u.tobytes()
        assert a.internals[:2].tobytes() == b.internals[:2].tobytes()  # r, x̂
        s_ref, s = a.state, b.state


def test_lqr_gain_is_that_of_solve_discrete_are():
    phi, gamma = MODEL.discrete()
    rho = lqr_weight(MODEL)
    X = scipy.linalg.solve_discrete_are(phi, gamma[:, None], Q_LINK, np.array([[rho]]))
    K = (gamma @ X @ phi) / (rho + gamma @ X @ gamma)
    np.testing.assert_allclose(lqr_gain(phi, gamma, Q_LINK, rho), K, rtol=1e-7)
    assert rho == pytest.approx(1 / TABLE_I.Kp**2)


def _linear_gain(ctl) -> np.ndarray:
    """u − u_ff = −K_eff x̃ of a StateFeedback inside its boundary layer."""
    return np.array(ctl.K) + ctl.c / ctl.epsilon * np.array(ctl.S)


@pytest.mark.parametrize("entry", ["lqr", "singular-perturbation", "sliding-mode"])
@pytest.mark.parametrize("H", [0.5, 1.0, 2.0])
def test_full_state_closed_loop_is_stable_over_the_payload_range(entry, H):
    A, b = TwoMassModel(TABLE_I.J, H, TABLE_I.k, TABLE_I.D, 0.0, T).continuous()
    poles = np.linalg.eigvals(A - np.outer(b, _linear_gain(build(entry, LINEAR))))
    assert poles.real.max() < -1.0


def test_singular_perturbation_needs_its_time_scale_separation():
    """With the slow loop at ω_c itself (no separation from ω_f = 141 rad/s) the composite law
    destabilises the linear model for every H in the range: why SLOW_RATIO = 2."""
    for H in (0.5, 1.0, 2.0):
        A, b = TwoMassModel(TABLE_I.J, H, TABLE_I.k, TABLE_I.D, 0.0, T).continuous()
        K = np.array(singular_perturbation_gain(MODEL, slow_ratio=1.0))
        assert np.linalg.eigvals(A - np.outer(b, K)).real.max() > 0


def _regulate(ctl, H: float, seconds: float):
    """The controller on the linear two-mass plant with load G (exact ZOH at T), from
    θ = q = −1 at rest; returns the final [θ, θ̇, q, q̇]."""
    A, b = TwoMassModel(TABLE_I.J, H, TABLE_I.k, TABLE_I.D, 0.0, T).continuous(with_load=True)
    phi, gam, *_ = scipy.signal.cont2discrete((A, b[:, None], np.eye(5), 0 * b[:, None]), T)
    x = np.array([-1.0, 0.0, -1.0, 0.0, G])
    u_prev = 0.0
    read = {
        "motor_angle": 0, "motor_velocity": 1, "link_angle": 2, "link_velocity": 3,
    }  # fmt: skip

    def measure():
        return np.array([u_prev if s == "motor_torque" else x[read[s]] for s in ctl.sensors])

    state = ctl.initial_state(measure())
    for i in range(round(seconds / T)):
        step = ctl.step(i * T, measure(), state)
        state, u_prev = step.state, float(step.u[0])
        x = phi @ x + gam[:, 0] * u_prev
    return x[:4]


@pytest.mark.slow
@pytest.mark.parametrize("entry", list(ENTRIES))
def test_entry_regulates_the_linear_plant_to_its_analytic_steady_state(entry):
    """True H = 0.7 (the design assumes 1). Torsion feedback of any source makes the estimated
    link angle θ − x̃ reach θ_r = 0 with x̃ = x exactly at rest (the static torque is u_ff = g
    for every observer), so q → 0, x → g/k; the motor PD stops at θ = 0, q = −g/k. Tolerance
    1e-6 rad after 8 s: the slowest closed-loop pole is the lightly damped link mode of the
    paper's PD + torsion law (real part −3.7 1/s at H = 0.7 with the encoder, e^{−30} after 8 s)."""
    theta, _, q, _ = _regulate(build(entry, LINEAR), 0.7, 8.0)
    q_expected = -G / TABLE_I.k if entry == "pd" else 0.0
    assert q == pytest.approx(q_expected, abs=1e-6)
    assert theta - q == pytest.approx(G / TABLE_I.k, abs=1e-6)
    assert math.isfinite(theta)


def _loop_spectral_radius(entry: str, H: float, velocity: str, cutoff: float = 500.0):
    """Spectral radius of one control period of the linear loop: the two-mass plant (exact ZOH
    by ``scipy.signal.cont2discrete``, true H), the motor-velocity sensor of docs/sensing.md
    (``exact`` or ``filtered``: v_n = a v_{n−1} + (1 − a)(θ_n − θ_{n−1})/T, a = e^{−ω T}), the
    motor-torque sensor reading the last command, and the entry's own ``step`` (linear here:
    no load, θ_r = 0, linear spring). The loop matrix is built column by column from steps."""
    design = JointDesign(TABLE_I.J, TABLE_I.k, 0.0, 0.0, 1e7, TABLE_I.D, 0.0, T)
    ctl = build(entry, design)
    A, b = TwoMassModel(TABLE_I.J, H, TABLE_I.k, TABLE_I.D, 0.0, T).continuous()
    phi, gam, *_ = scipy.signal.cont2discrete((A, b[:, None], np.eye(4), 0 * b[:, None]), T)
    a = math.exp(-cutoff * T)
    n_ctl = len(ctl.initial_state(np.zeros(len(ctl.sensors)))) - 1  # without "started"
    read = {"motor_angle": 0, "motor_velocity": 1, "link_angle": 2, "link_velocity": 3}

    def period(z):  # z = [x (4), controller state, θ_{n−1}, v_{n−1}, u_{n−1}]
        x, s, (th_prev, v_prev, u_prev) = z[:4], z[4 : 4 + n_ctl], z[4 + n_ctl :]
        if velocity == "exact":
            v = x[1]
        else:
            v = a * v_prev + (1 - a) * (x[0] - th_prev) / T
        meas = {**{k: x[i] for k, i in read.items()}, "motor_velocity": v, "motor_torque": u_prev}
        step = ctl.step(0.0, np.array([meas[k] for k in ctl.sensors]), np.concatenate([[1.0], s]))
        u = float(step.u[0])
        return np.concatenate([phi @ x + gam[:, 0] * u, step.state[1:], [x[0], v, u]])

    n = 4 + n_ctl + 3
    loop = np.column_stack([period(e) for e in np.eye(n)])
    z = np.random.default_rng(1).normal(size=n)
    np.testing.assert_allclose(loop @ z, period(z), rtol=1e-9, atol=1e-9)  # it is linear
    return float(np.max(np.abs(np.linalg.eigvals(loop))))


def test_lqg_is_stable_with_the_exact_velocity_and_unstable_with_the_filtered_one():
    """Why ``lqg`` diverges in every noisy grade of the benchmark: the rule's Kalman filter
    (slowest pole at ω_o, q ≈ 6·10¹⁵, the fastest poles beyond 10⁴ rad/s, a gain ≈ 1 on the
    measured velocity) passes the velocity sensor's lag straight into the LQR. With the exact
    velocity the linear loop is stable at the nominal H and above; with the benchmark's
    filtered difference (500 rad/s) the loop's spectral radius is ≈ 1.43 per period for every
    H (an e-fold in 0.3 ms), and still > 1.2 with a ten times faster filter. The PD entries on
    the same Kalman filter or on the Luenberger observer are linearly unstable too under that
    filter (1.08, 1.01 per period); in the benchmark the cubic inverse bounds them into a limit
    cycle (their chattering and their estimate errors of the noisy grades). Not a sign or
    discretisation error: the same loops with the exact velocity are stable."""
    for H in (1.0, 2.0):
        assert _loop_spectral_radius("lqg", H, "exact") < 1.0
        assert _loop_spectral_radius("pd+kalman", H, "exact") < 1.0
        assert _loop_spectral_radius("pd+luenberger", H, "exact") < 1.0
    for H in (0.5, 2.0):
        assert _loop_spectral_radius("lqg", H, "filtered") > 1.4
        assert _loop_spectral_radius("pd+kalman", H, "filtered") > 1.05
        assert _loop_spectral_radius("pd+luenberger", H, "filtered") > 1.005
        # VTS and the DOB (first-order filters at ω_o) keep no fast unstable mode: at most the
        # PD + torsion law's own lightly damped link mode (1 + 2·10⁻⁵ at H = 2)
        assert _loop_spectral_radius("pd+vts", H, "filtered") < 1.0001
        assert _loop_spectral_radius("pd+dob", H, "filtered") < 1.0001
    assert _loop_spectral_radius("lqg", 2.0, "filtered", cutoff=5000.0) > 1.2
