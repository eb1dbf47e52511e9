"""Controllers against closed forms written independently here (references and feed-forward
non-zero, so a kernel that drops one of them fails)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers import MotorPD, SineTorque, TorsionInverse, VTSController, VTSObserver
from flexbed.runner import evaluate


def test_motor_pd_step():
    ctl = MotorPD(kp=300.0, kd=20.0, theta_ref=0.4, u_ff=7.0)
    u, _, w = ctl.step(0.0, np.array([0.1, -0.5]), ctl.initial_state(np.zeros(2)))
    assert u[0] == pytest.approx(7.0 + 300.0 * (0.4 - 0.1) - 20.0 * -0.5, rel=1e-15)
    assert w[0] == pytest.approx(0.3, rel=1e-15)


def test_sine_torque_includes_its_offset():
    ctl = SineTorque((2.0, 0.5), (3.0, 7.0), offset=1.5)
    t = 0.0123
    want = 1.5 + 2.0 * math.sin(2 * math.pi * 3.0 * t) + 0.5 * math.sin(2 * math.pi * 7.0 * t)
    assert ctl.torque(t) == pytest.approx(want, rel=1e-15)


@pytest.mark.parametrize("source", ["none", "vts", "encoder"])
def test_vts_step_against_equations_4_10_12(source):
    J, L, T, B = 0.8, 150.0, 1e-3, 0.2
    ctl = VTSController(
        500.0, 30.0, VTSObserver(J, L, T, B), TorsionInverse(100.0, 0.0), source, 0.25, 3.0
    )
    y0 = np.array([0.0, 0.1, 0.0, 0.0])[: len(ctl.sensors)]
    state = ctl.initial_state(y0)
    _, state, _ = ctl.step(0.0, y0, state)  # r_0 = 0
    y1 = np.array([0.02, 0.3, 4.0, 0.015])[: len(ctl.sensors)]
    u, _, w = ctl.step(T, y1, state)
    a = math.exp(-L * T)
    r = (1 - a) * (4.0 - B * 0.1 - J * (0.3 - 0.1) / T)
    x_fb = {"none": 0.0, "vts": r / 100.0, "encoder": 0.02 - 0.015}[source]
    assert w[0] == pytest.approx(r, rel=1e-12)
    assert u[0] == pytest.approx(3.0 + 500.0 * (0.25 - 0.02 + x_fb) - 30.0 * 0.3, rel=1e-12)


def test_pd_regulates_to_its_reference_plus_feedforward():
    """Linear joint, no load: at rest τ = k x = 0, so u = u_ff + Kp (θ_r − θ) = 0."""
    ev = evaluate(
        "joint.pd",
        {"law": "linear", "theta_ref": "0.3", "u_ff": "50", "theta0": "0", "duration": "3"},
    )
    assert ev.status == "ok"
    assert ev.metrics["theta_final"] == pytest.approx(0.3 + 50 / 1e4, abs=1e-6)
    assert ev.metrics["x_final"] == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize(
    ("kind", "want"),
    [("x1cos", 0.3 * math.cos(0.3)), ("x2sqcos", 4.0 * math.cos(0.3)), ("none", 0.0)],
)
def test_smc_model_terms(kind, want):
    """φ and the drift of eq. (11): h = −a1 x2 + a2 φ − a3 sin x1, ρ = δ_a Σ a_i |term_i|."""
    from controllers.smc import OneLinkModel, phi

    assert phi(kind, 0.3, -2.0) == pytest.approx(want, rel=1e-15)
    model = OneLinkModel(1.5, 3.0, 20.0, kind, 0.25)
    h, rho = model.drift(0.3, -2.0)
    assert h == pytest.approx(1.5 * 2.0 + 3.0 * want - 20.0 * math.sin(0.3), rel=1e-14)
    assert rho == pytest.approx(
        0.25 * (1.5 * 2.0 + 3.0 * abs(want) + 20.0 * math.sin(0.3)), rel=1e-14
    )
