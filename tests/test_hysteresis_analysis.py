"""Loop energy (eq. 17), lost motion (eq. 19), orientation and the passivity test (eq. 25)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hysteresis import JointTorqueLaw, Parallel, Play, Polynomial, Stop
from hysteresis.analysis import (
    analyse_loop,
    cycle_energy,
    loop_orientation,
    lost_motion_band,
    passivity_test,
    trace,
)

SETTINGS = settings(derandomize=True, max_examples=40, deadline=None)


def test_unit_square_energy_and_orientation() -> None:
    u = np.array([0.0, 1.0, 1.0, 0.0, 0.0])
    y = np.array([1.0, 1.0, 0.0, 0.0, 1.0])  # along the top to the right, back along the bottom
    assert cycle_energy(u, y) == pytest.approx(1.0)
    assert loop_orientation(u, y) == "clockwise"
    assert loop_orientation(u[::-1], y[::-1]) == "counter-clockwise"
    assert loop_orientation(u, 2 * u) == "none"


@SETTINGS
@given(
    k=st.floats(0.5, 20.0),
    c=st.floats(0.05, 2.0),
    k_spring=st.floats(0.0, 5.0),
    extra=st.floats(0.01, 3.0),
)
def test_bilinear_loop_area_matches_closed_form(
    k: float, c: float, k_spring: float, extra: float
) -> None:
    """Linear spring ‖ stop: a parallelogram of area 4c(a − c/k) for a cycle ±a, a > c/k."""
    a = c / k + extra
    op = Parallel((Polynomial(k_spring), Stop(k, c))) if k_spring > 0 else Stop(k, c)
    s = op.initial_state(-a)
    for u in (a, -a):  # settle onto the closed loop
        s = op.advance(u, s)
    u, y = trace(op, np.array([-a, a, -a]), s)
    res = analyse_loop(u, y)
    assert res.energy == pytest.approx(4 * c * (a - c / k), rel=1e-9)
    assert res.orientation == "clockwise"
    if k_spring == 0:
        assert res.lost_motion_band == pytest.approx(2 * (a - c / k), rel=1e-9)


def test_lost_motion_band_of_the_vts_hysteretic_law_is_2c_over_k() -> None:
    """Eq. (19) for τ = kx + c·sign(ẋ) (eq. 26/39 with a stiff stick): α = 2c/k."""
    k, c = 10000.0, 1000.0
    law = JointTorqueLaw.hysteretic(k, 0.0, c, k_stick=1e7)
    s = law.advance(0.5, law.advance(-0.5, law.initial_state(0.0)))  # onto the closed loop
    x, tau = trace(law.torsion_map, np.array([0.5, -0.5, 0.5]), s)
    alpha = lost_motion_band(x, tau)
    assert alpha == pytest.approx(2 * c / k, rel=1e-9)
    # ΔE = 4c(a − c/k_stick) for the stick-slip element; the spring stores and returns
    assert cycle_energy(x, tau) == pytest.approx(4 * c * (0.5 - c / 1e7), rel=1e-9)


def test_play_loop_is_counter_clockwise_and_mirrors_the_stop() -> None:
    r, a = 0.3, 1.0
    u, y_play = trace(Play(r), np.array([-a, a, -a]), np.array([-a + r]))
    us, y_stop = trace(Stop(1.0, r), np.array([-a, a, -a]), np.array([-a, -r]))
    assert cycle_energy(u, y_play) == pytest.approx(-4 * r * (a - r))
    assert cycle_energy(us, y_stop) == pytest.approx(4 * r * (a - r))
    assert loop_orientation(u, y_play) == "counter-clockwise"


def test_lost_motion_band_nan_without_zero_crossing() -> None:
    assert np.isnan(lost_motion_band(np.array([0.0, 1.0]), np.array([1.0, 2.0])))


def test_passivity_of_the_upper_boundary_case_follows_eq_30_31() -> None:
    """τ = kx + c sign(ẋ) on x = A sin t: with the paper's storage (28), uniformly in the rate,
    the test fails exactly for decreasing x in (0, c/k) and increasing x in (−c/k, 0)."""
    k, c, amp = 10.0, 2.0, 1.0
    t = np.linspace(0.0, 4 * np.pi, 20001)
    x = amp * np.sin(t)
    xdot = amp * np.cos(t)
    tau = k * x + c * np.sign(xdot)
    res = passivity_test(x, tau, t, gamma=1.0 / k, storage="input", uniform_in_rate=True)
    expected_fail = ((x > 0) & (x < c / k) & (xdot < 0)) | ((x < 0) & (x > -c / k) & (xdot > 0))
    interior = np.abs(np.abs(x) - c / k) > 1e-3  # away from the threshold itself
    interior &= (np.abs(xdot) > 1e-3) & (np.abs(x) > 1e-3)
    assert np.array_equal(~res.passive[interior], expected_fail[interior])
    assert 0.0 < res.fraction_passive < 1.0
    # at the actual speed, (29) −c|ẋ| ≤ xτ fails only where |ẋ| < |xτ|/c ≤ c/(4k)
    literal = passivity_test(x, tau, t, gamma=1.0 / k, storage="input")
    assert np.all(literal.passive[np.abs(xdot) > c / (4 * k) + 1e-3])
    assert literal.fraction_passive > res.fraction_passive


def test_linear_spring_is_passive_with_gamma_one_over_k() -> None:
    k = 4.0
    t = np.linspace(0.0, 10.0, 2001)
    x = np.sin(1.3 * t) + 0.3 * np.sin(3.1 * t)
    res = passivity_test(x, k * x, t, gamma=1.0 / k)
    assert res.all_passive
    np.testing.assert_allclose(res.margin, k * x * x, atol=1e-6)
    with pytest.raises(ValueError, match="storage"):
        passivity_test(x, k * x, t, gamma=1.0, storage="bogus")
