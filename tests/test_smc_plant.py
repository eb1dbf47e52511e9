"""The one-link MJCF plant realises eq. (11) of the SMC paper exactly.

Checked against a scipy integration of ``ẋ1 = x2, ẋ2 = −a1 x2 + a2 φ(x) − a3 sin x1 + u`` with
the same input: the delivered ``u`` is the extended hysteresis replayed on the same command
sequence (zero-order hold over each step).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from controllers import SineTorque
from controllers.smc import phi
from flexbed.scenarios.smc import (
    ForcedPlant,
    GeneralizedForce,
    SMCParams,
    build_one_link,
    draw_perturbation,
    make_bounds,
    make_plant,
)
from flexbed.simulation import ClosedLoop
from hysteresis import ExtendedHysteresis, InvalidParameterError


@pytest.mark.parametrize("a3", [34.335, 0.75 * 34.335, 1.25 * 34.335])
def test_unit_inertia_damping_and_gravity_sign(a3):
    model = build_one_link(a1=1.3, a3=a3, g=9.81, lever=0.2, dt=1e-3, integrator="rk4")
    data = mujoco.MjData(model)
    data.qpos[0], data.qvel[0] = 0.7, -0.4
    mujoco.mj_forward(model, data)
    mass = np.zeros((1, 1))
    mujoco.mj_fullM(model, data, mass)
    assert mass[0, 0] == pytest.approx(1.0, abs=1e-12)
    # Hanging at x1 = 0: gravity restores, ẍ = −a1 ẋ − a3 sin x1 (no input, no φ term here).
    assert data.qacc[0] == pytest.approx(-1.3 * -0.4 - a3 * math.sin(0.7), rel=1e-12)


def test_lever_too_long_is_refused():
    with pytest.raises(InvalidParameterError, match="lever"):
        build_one_link(1.0, 34.335, 9.81, 0.5, 1e-3, "rk4")
    with pytest.raises(InvalidParameterError, match="lever"):
        SMCParams(lever=0.3)


def _reference(t, x0, u_hold, a1, a2, a3, kind):
    """scipy integration of eq. (11), one solve per hold interval (exact ZOH input)."""
    x = np.empty((len(t), 2))
    x[0] = x0
    for k in range(len(t) - 1):

        def rhs(_, z, uk=u_hold[k]):
            return [z[1], -a1 * z[1] + a2 * phi(kind, z[0], z[1]) - a3 * math.sin(z[0]) + uk]

        sol = solve_ivp(rhs, (t[k], t[k + 1]), x[k], method="DOP853", rtol=1e-12, atol=1e-13)
        x[k + 1] = sol.y[:, -1]
    return x


def _max_error(kind: str, perturbation: str, dt: float) -> float:
    """Max |x_mujoco − x_scipy| over 1 s of a two-sine command through the hysteresis."""
    params = SMCParams(plant_term=kind, perturbation=perturbation, x10=0.6, x20=-0.5, dt=dt)
    bounds = make_bounds(params)
    fa, fh = draw_perturbation(params, bounds, seed=0)
    actual = bounds.perturb(fh)
    plant = make_plant(params, fa, actual)
    loop = ClosedLoop(plant, SineTorque((3.0, 1.5), (1.3, 4.0), offset=0.2, actuator="actuator"))
    rec = loop.new_recorder()
    with plant.callback_installed():
        loop.start()
        loop.run(round(1.0 / dt), rec)
    tr = rec.trajectory()
    v = tr.channel("controller/command", "actuator")[:-1]
    u_replayed = actual.simulate(v, actual.initial_state(0.0))
    u_sensor = tr.channel("plant/sensors", "u")[1:]
    np.testing.assert_allclose(u_sensor, u_replayed, rtol=0, atol=1e-12)
    assert np.ptp(u_replayed) > 5.0  # the input crosses the loop: the hysteresis really acts
    a1, a2, a3 = (f * a for f, a in zip(fa, params.nominal_a, strict=True))
    ref = _reference(tr.time, [0.6, -0.5], u_replayed, a1, a2, a3, kind)
    x = np.column_stack(
        [tr.channel("plant/sensors", "angle"), tr.channel("plant/sensors", "velocity")]
    )
    assert np.ptp(x[:, 0]) > 0.3
    return float(np.max(np.abs(x - ref)))


@pytest.mark.parametrize(
    ("kind", "perturbation", "tol"),
    [
        ("x1cos", "nominal", 1e-10),
        ("x2sqcos", "wide_aplus", 2e-7),
        ("none", "narrow_aminus", 1e-10),
    ],
)
def test_mujoco_matches_scipy_with_replayed_hysteresis(kind, perturbation, tol):
    assert _max_error(kind, perturbation, 1e-3) < tol


def test_remaining_difference_is_rk4_truncation_error():
    """Halving dt divides the difference by ≈ 2⁴: no modelling mismatch is hidden in it."""
    coarse, fine = (
        _max_error("x2sqcos", "wide_aplus", 2e-3),
        _max_error("x2sqcos", "wide_aplus", 1e-3),
    )
    assert 10.0 < coarse / fine < 25.0


def test_generalized_force_is_pure_and_rejects_unknown_joint():
    model = build_one_link(1.0, 34.335, 9.81, 0.2, 1e-3, "rk4")
    op = ExtendedHysteresis()
    from flexbed.plant import HystereticActuator

    with pytest.raises(InvalidParameterError, match="nope"):
        ForcedPlant(model, (), [], [GeneralizedForce("nope", 1.0, lambda q, qd: q)])
    plant = ForcedPlant(
        model,
        (),
        [HystereticActuator("actuator", op)],
        [GeneralizedForce("hinge", 2.0, lambda q, qd: q)],
    )
    plant.reset(qpos=np.array([0.5]))
    with plant.callback_installed():
        plant.forward()
        first = plant.data.qacc.copy()
        plant.forward()
        np.testing.assert_array_equal(plant.data.qacc, first)
    # ẍ = 2·0.5 − a3 sin 0.5 − 1·0 + u(0) with u(0) = 0 at the virgin midpoint.
    assert first[0] == pytest.approx(1.0 - 34.335 * math.sin(0.5), rel=1e-12)
