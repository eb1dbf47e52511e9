"""Toward the continuous-time system: the exact lag stage and the continuous limit of VTS.

* The first-order lag of the actuation layer (flexbed.sim.sensing) is discretised exactly for
  its zero-order-held input: its state at every step boundary is the continuous step response
  1 − e^{−t/τ} sampled, and the torque applied over [t_k, t_k + dt) is that response's mean
  over the interval (so the impulse ∫u dt is exact), to round-off.
* With the controller sampling at dt = control_period = 1e-6 and a stop element of stiffness
  k_stick = 1e9, ``vts.hyst_nograv`` reaches the continuous reference's stick–slip value
  q(2 s) = 0.038805 (tests/continuous_vts_reference.py: continuous controller and observer,
  rigid stick, solve_ivp at rtol 1e-11) within 2e-5, keeping one row per millisecond.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from continuous_vts_reference import simulate_continuous

from flexbed.runner import evaluate
from flexbed.scenarios import get
from flexbed.sim.sensing import SensingLayer, SensingParams, SensorRoles


def _lag(tau: float, dt: float):
    layer = SensingLayer(SensingParams(u_lag=tau), SensorRoles())
    return layer.bind((), 1, dt, dt)


@pytest.mark.parametrize(("tau", "dt"), [(2e-3, 1e-4), (1e-3, 1e-6), (1e-4, 1e-3)])
def test_the_lag_is_the_sampled_continuous_step_response(tau, dt):
    bound = _lag(tau, dt)
    state = bound.initial_state(np.zeros(0), np.zeros(1))
    n = 4000
    applied, x = np.empty(n), np.empty(n + 1)
    x[0] = state[-1]
    for k in range(n):  # a unit command, held
        u, state = bound.actuate(np.ones(1), state)
        applied[k], x[k + 1] = u[0], state[-1]
    t = np.arange(n + 1) * dt
    np.testing.assert_allclose(x, -np.expm1(-t / tau), rtol=0, atol=1e-13)
    # the mean of 1 − e^{−t/τ} over [t_k, t_k+1): 1 − (τ/dt)(e^{−t_k/τ} − e^{−t_k+1/τ})
    mean = 1 + (tau / dt) * np.exp(-t[:-1] / tau) * np.expm1(-dt / tau)
    np.testing.assert_allclose(applied, mean, rtol=0, atol=1e-13)
    impulse = np.cumsum(applied) * dt  # ∫0^t (1 − e^{−s/τ}) ds = t − τ (1 − e^{−t/τ})
    exact = t[1:] + tau * np.expm1(-t[1:] / tau)
    np.testing.assert_allclose(impulse, exact, rtol=1e-11, atol=1e-15)


def test_the_lag_applies_the_interval_mean_not_the_end_value():
    tau, dt = 2e-3, 1e-4
    bound = _lag(tau, dt)
    u, _ = bound.actuate(np.ones(1), bound.initial_state(np.zeros(0), np.zeros(1)))
    end = -math.expm1(-dt / tau)  # what the lag reaches at t_1: it would lead by a step
    assert u[0] == pytest.approx(1 - (tau / dt) * end, rel=1e-14)
    assert abs(u[0] - end / 2) < end**2  # the mean is half-way, to second order


CONTINUOUS_Q2 = 0.038805  # tests/continuous_vts_reference.py (0.0388048), docs/vts-claims.md


@pytest.mark.slow
def test_vts_reaches_the_continuous_stick_slip_value_at_fine_control():
    name = "vts.hyst_nograv"
    sets = {"dt": "1e-6", "control_period": "1e-6", "k_stick": "1e9", "record_period": "1e-3",
            "backend": "compiled"}  # fmt: skip
    ev = evaluate(name, sets, duration=2.0)
    assert ev.status == "ok", ev.error
    traj = ev.trajectory
    assert len(traj) == 2001 and traj.time[-1] == pytest.approx(2.0, abs=1e-9)
    ref = simulate_continuous(get(name).defaults, 2.0, [2.0]).q[0]
    assert ref == pytest.approx(CONTINUOUS_Q2, abs=1e-6)
    q2 = ev.metrics["q_final"]
    assert abs(q2 - ref) < 2e-5, (q2, ref)
