"""Play, stop and polynomial: identities, breakpoints, inverse."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hysteresis import Play, Polynomial, Stop

SETTINGS = settings(derandomize=True, max_examples=50, deadline=None)
values = st.floats(-3.0, 3.0, allow_nan=False)


@SETTINGS
@given(st.floats(0.0, 1.0), st.lists(values, min_size=2, max_size=30))
def test_stop_plus_play_is_identity(r: float, us: list[float]) -> None:
    u = np.array(us)
    play = Play(r).simulate(u, np.array([u[0]]))
    stop = Stop(1.0, r).simulate(u, np.array([u[0], 0.0]))
    np.testing.assert_allclose(play + stop, u, atol=1e-12)


@SETTINGS
@given(st.floats(0.05, 1.0), values, values, values)
def test_step_knots_are_where_the_slope_changes(r: float, a: float, b: float, c: float) -> None:
    for op, s in ((Play(r), Play(r).advance(b, np.array([a]))), (Stop(2.0, r), None)):
        s = op.advance(b, op.advance(a, op.initial_state(a))) if s is None else s
        knots = op.step_knots(c, s)
        assert knots is not None
        grid = np.sort(np.concatenate([[b, c], knots]))
        if c < b:
            grid = grid[::-1]
        assert np.all(np.diff(knots) * np.sign(c - b) > 0) if len(knots) > 1 else True
        # between consecutive knots the output is affine: the midpoint is the mean
        for lo, hi in itertools.pairwise(grid):
            mid = op.output(0.5 * (lo + hi), s)
            assert mid == pytest.approx(0.5 * (op.output(lo, s) + op.output(hi, s)), abs=1e-12)


@SETTINGS
@given(st.floats(0.1, 10.0), st.floats(0.0, 10.0), st.floats(-100.0, 100.0))
def test_polynomial_inverse(k: float, p: float, y: float) -> None:
    poly = Polynomial(k, p)
    assert poly.output(poly.inverse(y), np.zeros(0)) == pytest.approx(y, rel=1e-10, abs=1e-10)
    assert poly.step_knots(1.0, np.zeros(0)) is None if p > 0 else True
