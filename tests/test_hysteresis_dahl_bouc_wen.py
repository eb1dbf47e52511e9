"""Dahl and Bouc–Wen: closed forms against an ODE solver, invariant sets, integration order."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from hysteresis import BoucWen, Dahl, InvalidParameterError

SETTINGS = settings(derandomize=True, max_examples=40, deadline=None)
values = st.floats(-3.0, 3.0, allow_nan=False)


def ode_reference(rhs, y0: float, d: float) -> float:
    sol = solve_ivp(lambda _, y: [rhs(y[0])], (0.0, d), [y0], rtol=1e-11, atol=1e-13)
    return float(sol.y[0, -1])


@pytest.mark.parametrize("alpha", [0.5, 1.0, 2.0])
@pytest.mark.parametrize(("f0", "du"), [(0.0, 0.3), (0.5, -0.7), (-0.79, 0.05), (0.2, 2.0)])
def test_dahl_closed_form_matches_the_ode(alpha: float, f0: float, du: float) -> None:
    d = Dahl(sigma=6.0, fc=0.8, alpha=alpha)
    s = np.sign(du)

    def rhs(f: float) -> float:  # dF/dd along the step, d = |Δx|
        w = 1.0 - s * f / d.fc
        return s * d.sigma * np.sign(w) * abs(w) ** alpha

    state = np.array([1.0, f0])
    if alpha < 1:  # w = 1 − sF/F_c reaches 0 after d* = w0^(1−α) / ((1−α) σ/F_c), then stays
        w0 = 1.0 - s * f0 / d.fc
        d_star = w0 ** (1 - alpha) / ((1 - alpha) * d.sigma / d.fc)
        if abs(du) > d_star:
            assert d.output(1.0 + du, state) == pytest.approx(s * d.fc, abs=1e-12)
            du = 0.9 * d_star * s  # compare with the ODE before the non-Lipschitz point
    expected = ode_reference(rhs, f0, abs(du))
    assert d.output(1.0 + du, state) == pytest.approx(expected, abs=1e-8)


@SETTINGS
@given(st.floats(0.1, 3.0), st.lists(values, min_size=2, max_size=30))
def test_dahl_force_stays_within_coulomb_limit(alpha: float, xs: list[float]) -> None:
    d = Dahl(6.0, 0.8, alpha)
    s = d.initial_state(xs[0])
    for x in xs:
        s = d.advance(x, s)
        assert abs(s[1]) <= d.fc * (1 + 1e-12)


def test_dahl_rest_stiffness_and_saturation() -> None:
    d = Dahl(sigma=50.0, fc=2.0)
    s = d.initial_state(0.0)
    assert d.output(1e-6, s) / 1e-6 == pytest.approx(50.0, rel=1e-4)
    assert d.output(5.0, s) == pytest.approx(2.0, rel=1e-12)
    assert d.output(-5.0, s) == pytest.approx(-2.0, rel=1e-12)


def test_dahl_validation() -> None:
    with pytest.raises(InvalidParameterError, match=r"need alpha > 0, got alpha=0"):
        Dahl(1.0, 1.0, 0.0)


# ---------------------------------------------------------------------------- Bouc–Wen
@pytest.mark.parametrize(("beta", "gamma"), [(0.5, 0.5), (0.8, 0.2), (0.6, -0.4), (0.3, 0.3)])
@pytest.mark.parametrize(("z0", "du"), [(0.0, 1.0), (-0.9, 0.5), (-0.9, 3.0), (0.7, -2.0)])
def test_bouc_wen_n1_is_exact(beta: float, gamma: float, z0: float, du: float) -> None:
    bw = BoucWen(A=1.0, beta=beta, gamma=gamma, n=1.0)
    s = np.sign(du)
    expected = ode_reference(
        lambda z: s * (bw.A - (beta * np.sign(s * z) + gamma) * abs(z)), z0, abs(du)
    )
    assert bw.advance(du, np.array([0.0, z0]))[1] == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("n", [2.0, 3.0])
def test_bouc_wen_rk4_error_is_fourth_order_on_smooth_stretches(n: float) -> None:
    def err(z0: float, h: float) -> float:
        state = np.array([0.0, z0])

        def model(h: float) -> BoucWen:
            return BoucWen(A=2.0, beta=0.7, gamma=0.3, n=n, max_substep=h)

        return abs(model(h).advance(1.0, state)[1] - model(1e-4).advance(1.0, state)[1])

    e1, e2 = err(0.3, 0.1), err(0.3, 0.05)  # ζ stays > 0: smooth right-hand side
    assert e1 < 1e-4 and e1 / e2 > 12.0  # ≈ 16 for a fourth-order scheme
    # crossing ζ = 0 (kink of β sgn ζ |ζ|^n) lowers the order locally; still small at the default
    assert err(-0.5, 0.01) < 1e-6


@SETTINGS
@given(st.floats(0.5, 3.0), st.lists(values, min_size=2, max_size=20))
def test_bouc_wen_z_stays_bounded(n: float, us: list[float]) -> None:
    bw = BoucWen(A=2.0, beta=0.7, gamma=0.3, n=n, max_substep=0.05)
    s = bw.initial_state(us[0])
    for u in us:
        s = bw.advance(u, s)
        assert abs(s[1]) <= bw.z_max * (1 + 1e-6)


def test_bouc_wen_validation_names_the_condition() -> None:
    with pytest.raises(InvalidParameterError, match=r"beta >= \|gamma\|.*beta=0.2, gamma=0.5"):
        BoucWen(beta=0.2, gamma=0.5)
    with pytest.raises(InvalidParameterError, match=r"0 <= ratio <= 1, got ratio=1.5"):
        BoucWen(ratio=1.5)
