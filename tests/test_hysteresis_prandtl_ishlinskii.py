"""Prandtl–Ishlinskii: exact inverse, wiping-out, loading curve; Maxwell-slip equivalence."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hysteresis import InvalidParameterError, MaxwellSlip, Parallel, Polynomial, Stop
from hysteresis import PrandtlIshlinskii as PI

SETTINGS = settings(derandomize=True, max_examples=50, deadline=None)
values = st.floats(-3.0, 3.0, allow_nan=False)


@st.composite
def invertible(draw: st.DrawFn) -> PI:
    n = draw(st.integers(1, 6))
    gaps = draw(st.lists(st.floats(0.01, 1.0), min_size=n - 1, max_size=n - 1))
    radii = (0.0, *np.cumsum(gaps))
    weights = [draw(st.floats(0.1, 3.0))]
    for _ in range(n - 1):  # negative weights allowed while every partial sum stays > 0
        total = sum(weights)
        weights.append(draw(st.floats(-0.9 * total, 2.0)))
    return PI(tuple(radii), tuple(weights))


@SETTINGS
@given(invertible(), st.lists(values, min_size=2, max_size=30))
def test_inverse_after_forward_is_identity(op: PI, u: list[float]) -> None:
    s = op.initial_state(u[0])
    y = op.simulate(np.array(u), s)
    inv = op.inverse_operator()
    u_back = inv.simulate(y, op.inverse_state(s))
    np.testing.assert_allclose(u_back, u, atol=1e-9)
    # and the one-shot compensator: the u that produces a desired output from a given memory
    s_mid = s
    for ui in u[:-1]:
        s_mid = op.advance(ui, s_mid)
    assert op.output(op.inverse(y[-1], s_mid), s_mid) == pytest.approx(y[-1], abs=1e-9)


@SETTINGS
@given(invertible(), st.lists(values, min_size=2, max_size=30))
def test_forward_after_inverse_is_identity(op: PI, y: list[float]) -> None:
    inv = op.inverse_operator()
    s_inv = inv.initial_state(y[0])
    u = inv.simulate(np.array(y), s_inv)
    # the forward memory matching a virgin inverse memory at y0 is virgin at u0 = y0 / W_n
    s = op.initial_state(u[0])
    np.testing.assert_allclose(op.inverse_state(s), s_inv, atol=1e-12)
    np.testing.assert_allclose(op.simulate(u, s), y, atol=1e-9)


def test_inverse_of_the_inverse_is_the_operator() -> None:
    op = PI((0.0, 0.2, 0.5), (1.5, 0.4, -0.3))
    again = op.inverse_operator().inverse_operator()
    np.testing.assert_allclose(again.radii, op.radii, atol=1e-12)
    np.testing.assert_allclose(again.weights, op.weights, atol=1e-12)


@SETTINGS
@given(
    invertible(),
    values,
    values,
    st.lists(st.floats(0.0, 1.0), max_size=10),
    st.lists(values, max_size=5),
)
def test_wiping_out(op: PI, ua: float, ub: float, inner: list[float], pre: list[float]) -> None:
    """A move u_a → u_b with inner excursions inside [u_a, u_b] leaves the direct move's memory."""
    s = op.initial_state(0.0)
    for u in [*pre, ua]:
        s = op.advance(u, s)
    direct = op.advance(ub, s)
    wiggly = s
    for f in inner:
        wiggly = op.advance(ua + f * (ub - ua), wiggly)
    wiggly = op.advance(ub, wiggly)
    np.testing.assert_allclose(wiggly, direct, atol=1e-12)


def test_memory_is_not_wiped_by_an_excursion_beyond_the_target() -> None:
    """Control for the wiping-out test: leaving [u_a, u_b] does change the memory."""
    op = PI((0.0, 2.0), (1.0, 1.0))
    s = op.initial_state(0.0)
    direct = op.advance(1.0, s)
    out = op.advance(1.0, op.advance(-2.5, s))
    assert out[1] == pytest.approx(-0.5) and direct[1] == pytest.approx(0.0)


def test_loading_curve_is_the_virgin_response() -> None:
    op = PI((0.0, 0.3, 0.8), (1.0, 0.5, 0.25))
    r = np.linspace(0.0, 2.0, 21)
    y = op.simulate(r, op.initial_state(0.0))
    np.testing.assert_allclose(op.loading_curve(r), y, atol=1e-12)
    # piecewise-linear with slopes W_i between the radii
    assert op.loading_curve(0.2) == pytest.approx(0.2)
    assert op.loading_curve(2.0) == pytest.approx(2.0 + 0.5 * 1.7 + 0.25 * 1.2)


def test_inverse_thresholds_and_weights_closed_form() -> None:
    op = PI((0.0, 1.0), (2.0, 2.0))
    inv = op.inverse_operator()
    assert inv.radii == pytest.approx((0.0, 2.0))  # r'_1 = w_0 (r_1 − r_0)
    assert inv.weights == pytest.approx((0.5, -2.0 / (4.0 * 2.0)))


@pytest.mark.parametrize(
    ("args", "pattern"),
    [
        (((0.0, 0.5, 0.5), (1.0, 1.0, 1.0)), r"strictly increasing, got r_1=0.5 >= r_2=0.5"),
        (((-0.1,), (1.0,)), r"need radii >= 0, got r_0=-0.1"),
        (((0.0, 1.0), (1.0,)), r"equal length, got 2 and 1"),
    ],
)
def test_invalid_parameters(args: tuple, pattern: str) -> None:
    with pytest.raises(InvalidParameterError, match=pattern):
        PI(*args)


def test_non_invertible_is_reported() -> None:
    with pytest.raises(InvalidParameterError, match=r"W_1=-0.5"):
        PI((0.0, 1.0), (1.0, -1.5)).inverse_operator()
    with pytest.raises(InvalidParameterError, match=r"need r_0 = 0"):
        PI((0.1, 1.0), (1.0, 1.0)).inverse_operator()


# ------------------------------------------------------------------------------- Maxwell-slip
@SETTINGS
@given(
    st.lists(st.tuples(st.floats(0.1, 10.0), st.floats(0.0, 2.0)), min_size=1, max_size=5),
    st.floats(0.0, 3.0),
    st.lists(values, min_size=2, max_size=30),
)
def test_maxwell_slip_equals_stops_and_its_pi_form(
    elements: list[tuple[float, float]], k0: float, u: list[float]
) -> None:
    k, f = zip(*elements, strict=True)
    ms = MaxwellSlip(k, f, k0)
    parts = (Polynomial(k0),) if k0 > 0 else ()
    par = Parallel(parts + tuple(Stop(ki, fi) for ki, fi in elements))
    x = np.array(u)
    y = ms.simulate(x)
    np.testing.assert_allclose(y, par.simulate(x), atol=1e-10)
    pi = ms.to_prandtl_ishlinskii()
    np.testing.assert_allclose(pi.simulate(x, ms.pi_state(ms.initial_state(u[0]))), y, atol=1e-9)
    s = ms.initial_state(u[0])
    for xi in u:
        s = ms.advance(xi, s)
        assert np.all(np.abs(s[1:]) <= np.array(f) + 1e-12)  # admissible: |F_i| <= f_i


def test_maxwell_slip_inverse_through_pi_needs_k0() -> None:
    ms = MaxwellSlip((2.0, 1.0), (0.2, 0.4), 0.5)
    pi = ms.to_prandtl_ishlinskii()
    x = np.array([0.0, 1.0, -0.5, 0.7])
    s = ms.pi_state(ms.initial_state(0.0))
    y = pi.simulate(x, s)
    back = pi.inverse_operator().simulate(y, pi.inverse_state(s))
    np.testing.assert_allclose(back, x, atol=1e-12)
    with pytest.raises(InvalidParameterError, match="partial weight sum"):
        MaxwellSlip((2.0,), (0.2,), 0.0).to_prandtl_ishlinskii().inverse_operator()


def test_maxwell_slip_from_breakaway_and_validation() -> None:
    ms = MaxwellSlip.from_breakaway((2.0, 4.0), (0.1, 0.05))
    assert ms.limits == pytest.approx((0.2, 0.2))
    with pytest.raises(InvalidParameterError, match=r"need k_1 > 0, got k_1=0.0"):
        MaxwellSlip((1.0, 0.0), (0.1, 0.1))
    with pytest.raises(InvalidParameterError, match=r"need f_0 >= 0, got f_0=-1.0"):
        MaxwellSlip((1.0,), (-1.0,))


@SETTINGS
@given(invertible(), st.lists(values, min_size=2, max_size=30))
def test_play_states_stay_admissible(op: PI, u: list[float]) -> None:
    """Every play output stays within its band: |z_i − u| ≤ r_i."""
    s = op.initial_state(u[0])
    for ui in u:
        s = op.advance(ui, s)
        assert np.all(np.abs(s - ui) <= np.array(op.radii) + 1e-12)
