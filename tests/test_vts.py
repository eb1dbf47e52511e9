"""VTS paper scenarios: analytic steady states, observer lag, feedback sources."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.signal import lfilter

from controllers import TorsionInverse
from flexbed.runner import run_scenario
from flexbed.scenarios import get
from flexbed.scenarios.vts import make_controller
from hysteresis import Polynomial

K, P, G, KP = 1e4, 1e4, 2000.0, 1e4
X_INF = float(Polynomial(K, P).inverse(G))  # h(x∞) = g: 0.19283 rad


def _final(name, tmp_path, **overrides):
    sets = {k: str(v).lower() if isinstance(v, bool) else str(v) for k, v in overrides.items()}
    return run_scenario(name, sets, out_dir=tmp_path / name).metrics


@pytest.mark.parametrize(
    ("feedback", "ff", "theta_inf", "q_inf"),
    [
        # u = u_ff + Kp(−θ + x̃) and u = τ = g at rest; x̃ = x∞ for vts/encoder.
        ("none", True, 0.0, -X_INF),
        ("none", False, -G / KP, -G / KP - X_INF),
        ("vts", True, X_INF, 0.0),
        ("vts", False, X_INF - G / KP, -G / KP),
        ("encoder", True, X_INF, 0.0),
    ],
)
def test_gravity_steady_states_without_hysteresis(tmp_path, feedback, ff, theta_inf, q_inf):
    """Analytic equilibria of eqs. (1)–(4), (12) with h(x) = k x + p x³, g = 2000.

    The runs settle to ≈1e-9 within the 5 s; tolerance 1e-6 rad.
    """
    m = _final("vts.nohyst_grav", tmp_path, torsion_feedback=feedback, gravity_ff=ff)
    assert m["x_final"] == pytest.approx(X_INF, abs=1e-6)
    assert m["theta_final"] == pytest.approx(theta_inf, abs=1e-6)
    assert m["q_final"] == pytest.approx(q_inf, abs=1e-6)


@pytest.mark.parametrize("feedback", ["none", "vts"])
def test_no_gravity_no_hysteresis_regulates_to_zero(tmp_path, feedback):
    m = _final("vts.nohyst_nograv", tmp_path, torsion_feedback=feedback)
    assert abs(m["q_final"]) < 1e-9 and abs(m["theta_final"]) < 1e-9
    assert m["settling_time_q"] is not None and m["settling_time_q"] < 1.0


def test_observer_r_is_the_joint_torque_through_the_first_order_lag(tmp_path):
    """r against τ filtered by 1/(1 + s/L) (eq. 10), discretised exactly at T = dt.

    Measured max |r − filtered τ| = 2.9 N m against a 6400 N m peak and |r − τ| up to 5800 N m
    (the lag is real). Tolerance: 1e-3 of the peak torque.
    """
    res = run_scenario("vts.nohyst_grav", {}, out_dir=tmp_path / "r", duration=2.0)
    tau = res.trajectory.channel("plant/joint_torque", "torsion")
    r = res.trajectory.channel("controller/internals", "r")
    a = math.exp(-10.0 * 1e-4)
    filtered = lfilter([0.0, 1.0 - a], [1.0, -a], tau)
    peak = np.abs(tau).max()
    assert np.abs(r - filtered).max() < 1e-3 * peak
    assert np.abs(r - tau).max() > 0.5 * peak  # the comparison has teeth


def test_vts_and_encoder_agree_under_gravity_without_hysteresis(tmp_path):
    """Without gravity the undelayed encoder loop is lightly damped and has not settled after
    5 s (docs/vts-claims.md), so the equilibria are compared where both have settled."""
    vts = _final("vts.nohyst_grav", tmp_path / "a", torsion_feedback="vts")
    enc = _final("vts.nohyst_grav", tmp_path / "b", torsion_feedback="encoder")
    for key in ("q_final", "theta_final", "x_final"):
        assert vts[key] == pytest.approx(enc[key], abs=1e-6)


def test_vts_sees_motor_side_signals_only():
    params = get("vts.hyst_grav").defaults
    assert set(make_controller(params).sensors) == {"motor_angle", "motor_velocity", "motor_torque"}
    enc = make_controller(type(params)(**{**params.__dict__, "torsion_feedback": "encoder"}))
    assert "link_angle" in enc.sensors


def test_hysteresis_cases_stall_inside_the_stick_band(tmp_path):
    """With a sticking Coulomb term the link stops where |k x + p x³ − τ| ≤ c: the paper's
    claim that the hysteresis cases converge to q = 0 does not hold for a physical stick
    (docs/vts-claims.md). The stall is bounded by the band: |x_final − h⁻¹(τ)| ≤ x at c."""
    band = float(Polynomial(K, P).inverse(1000.0))
    m = _final("vts.hyst_grav", tmp_path)
    assert 1e-3 < abs(m["q_final"]) < band
    m0 = _final("vts.hyst_nograv", tmp_path)
    assert 1e-3 < abs(m0["q_final"]) < band


@pytest.mark.parametrize("x_path", [[0.0, 0.05, 0.2, 0.1, -0.15, 0.02], [0.0, -0.3, 0.3]])
def test_hysteretic_inverse_inverts_the_sticking_law(x_path):
    """h⁻¹(h(x)) = x along a path when both sides keep the same memory."""
    from hysteresis import JointTorqueLaw

    law = JointTorqueLaw.hysteretic(K, P, 1000.0, 0.0, 1e7)
    inv = TorsionInverse(K, P, 1000.0, 1e7, "hysteretic")
    s_law, s_inv = law.initial_state(), inv.initial_state()
    for x0, x1 in itertools.pairwise(x_path):
        for x in np.linspace(x0, x1, 50):
            tau = law.torque(x, 0.0, s_law)
            s_law = law.advance(x, s_law)
            x_hat, s_inv = inv.invert(tau, s_inv)
            assert x_hat == pytest.approx(x, abs=1e-12)
