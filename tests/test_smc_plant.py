"""The one-link MJCF plant realises eq. (11) of the SMC paper exactly.

Checked against a scipy integration of ``ẋ1 = x2, ẋ2 = −a1 x2 + a2 φ(x) − a3 sin x1 + u`` with
the same input: the delivered ``u`` is the extended hysteresis replayed on the same command
sequence (zero-order hold over each step). The reference uses nothing of the project's maths:
φ is written out from the paper, and the hysteresis is replayed by an independent max/min
formulation of the paper's boundary motion (docs/papers: Section 2.1), only reading the
operator's parameters.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from controllers import SineTorque
from flexbed.scenarios.smc import (
    ForcedPlant,
    GeneralizedForce,
    SMCParams,
    build_one_link,
    draw_perturbation,
    make_bounds,
    make_plant,
)
from flexbed.sim.simulation import ClosedLoop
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


def _phi_paper(kind: str, x1: float, x2: float) -> float:
    """The paper's middle term of eq. (11), written out here (not imported)."""
    return {"x1cos": x1 * math.cos(x1), "x2sqcos": x2**2 * math.cos(x1), "none": 0.0}[kind]


def _extended_hysteresis_replay(h: ExtendedHysteresis, v: np.ndarray) -> np.ndarray:
    """Delivered ``u_k`` for commands ``v_k`` held over each step, from the virgin state at 0.

    Lines: top ``T(v) = m_t v + c_t``, bottom ``B(v) = m_b v + c_b``, right ``R(v) = m_r (v −
    c_r)``, left ``L(v) = m_l (v − c_l)``; corners P3 = R∩T and P4 = L∩B; outer half-lines
    through them with slopes m_s (v ≥ v3) and m_i (v ≤ v4). From ``(v0, u0)`` a rising input
    follows the m_b line through it until the right line or the top, then the boundary:
    ``u = min(max(u0 + m_b (v − v0), R(v)), T(v))``; a falling one
    ``u = max(min(u0 + m_t (v − v0), L(v)), B(v))``; beyond P3 / P4 the half-lines.
    """
    T = lambda x: h.m_t * x + h.c_t  # noqa: E731
    B = lambda x: h.m_b * x + h.c_b  # noqa: E731
    R = lambda x: h.m_r * (x - h.c_r)  # noqa: E731
    L = lambda x: h.m_l * (x - h.c_l)  # noqa: E731
    v3 = (h.m_r * h.c_r + h.c_t) / (h.m_r - h.m_t)
    v4 = (h.m_l * h.c_l + h.c_b) / (h.m_l - h.m_b)
    u3, u4 = T(v3), B(v4)
    S = lambda x: u3 + h.slope_s * (x - v3)  # noqa: E731
    In = lambda x: u4 + h.slope_i * (x - v4)  # noqa: E731
    v0 = 0.0
    u0 = 0.5 * (max(B(0.0), R(0.0)) + min(T(0.0), L(0.0)))  # virgin: middle of the section
    out = np.empty(len(v))
    for k, x in enumerate(v):
        if x >= v3:
            u = S(x)
        elif x <= v4:
            u = In(x)
        elif x >= v0:
            a, b = (v4, u4) if v0 < v4 else (v0, u0)
            u = min(max(b + h.m_b * (x - a), R(x)), T(x))
        else:
            a, b = (v3, u3) if v0 > v3 else (v0, u0)
            u = max(min(b + h.m_t * (x - a), L(x)), B(x))
        out[k] = u
        v0, u0 = x, u
    return out


def test_independent_hysteresis_replay_traces_the_boundary():
    """The reference replay itself: a large rising then falling sweep ends on the corners'
    half-lines and rides the right line going up and the left line going down."""
    h = ExtendedHysteresis()
    up = np.linspace(0.0, 3.0, 301)
    down = np.linspace(3.0, -3.0, 601)
    u = _extended_hysteresis_replay(h, np.concatenate([up, down]))
    v3 = (h.m_r * h.c_r + h.c_t) / (h.m_r - h.m_t)
    on_right = (up > 1.2) & (up < v3 - 1e-9)
    np.testing.assert_allclose(u[:301][on_right], h.m_r * (up[on_right] - h.c_r), atol=1e-12)
    v1 = (h.m_l * h.c_l + h.c_t) / (h.m_l - h.m_t)
    v4 = (h.m_l * h.c_l + h.c_b) / (h.m_l - h.m_b)
    on_left = (down < v1 - 1e-9) & (down > v4 + 1e-9)
    np.testing.assert_allclose(u[301:][on_left], h.m_l * (down[on_left] - h.c_l), atol=1e-12)


def _reference(t, x0, u_hold, a1, a2, a3, kind):
    """scipy integration of eq. (11), one solve per hold interval (exact ZOH input)."""
    x = np.empty((len(t), 2))
    x[0] = x0
    for k in range(len(t) - 1):

        def rhs(_, z, uk=u_hold[k]):
            return [
                z[1],
                -a1 * z[1] + a2 * _phi_paper(kind, z[0], z[1]) - a3 * math.sin(z[0]) + uk,
            ]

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
    u_replayed = _extended_hysteresis_replay(actual, v)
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
    from flexbed.sim.plant import HystereticActuator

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
