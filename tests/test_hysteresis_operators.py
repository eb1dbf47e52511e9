"""Checks every operator must pass: purity, scalar = batched, rate and step-size independence,
and the sign of the loop energy (eq. 17) against the operator's orientation."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hysteresis import (
    BoucWen,
    Dahl,
    ExtendedHysteresis,
    HysteresisOperator,
    MaxwellSlip,
    Parallel,
    Play,
    Polynomial,
    PrandtlIshlinskii,
    Stop,
)
from hysteresis.analysis import cycle_energy, loop_orientation, trace

SETTINGS = settings(derandomize=True, max_examples=25, deadline=None)

# name -> (operator, tolerance of "exact" comparisons, orientation of a settled loop)
OPERATORS: dict[str, tuple[HysteresisOperator, float, str]] = {
    "polynomial": (Polynomial(2.0, 0.5), 1e-12, "none"),
    "play": (Play(0.3), 1e-12, "counter-clockwise"),
    "stop": (Stop(4.0, 0.5), 1e-12, "clockwise"),
    "spring+stop": (Parallel((Polynomial(1.0), Stop(20.0, 0.4))), 1e-12, "clockwise"),
    "extended": (ExtendedHysteresis(), 1e-10, "counter-clockwise"),
    "backlash": (ExtendedHysteresis.backlash(1.5, 0.3, -0.2, 100.0), 1e-10, "counter-clockwise"),
    "dead_zone": (ExtendedHysteresis.dead_zone(2.0, 1.0, 0.4, -0.3), 1e-10, "none"),
    "prandtl_ishlinskii": (
        PrandtlIshlinskii((0.0, 0.1, 0.3, 0.6), (1.0, 0.4, 0.3, 0.2)),
        1e-12,
        "counter-clockwise",
    ),
    "maxwell_slip": (MaxwellSlip((3.0, 2.0, 1.0), (0.1, 0.3, 0.6), 0.5), 1e-12, "clockwise"),
    "dahl_a1": (Dahl(6.0, 0.8, 1.0), 1e-12, "clockwise"),
    "dahl_a0.5": (Dahl(6.0, 0.8, 0.5), 1e-12, "clockwise"),
    "dahl_a2": (Dahl(6.0, 0.8, 2.0), 1e-12, "clockwise"),
    "bouc_wen_n1": (BoucWen(2.0, 0.2, 3.0, 0.6, 0.4, n=1.0), 1e-11, "clockwise"),
    # RK4 in sub-steps of at most 0.02: a move split elsewhere takes other sub-steps, so two
    # parametrisations of one path differ by the O(h⁴) error (1.05e-6 for the reversals
    # 2, −0.75, 0, −0.25 with the first move split at 0.75)
    "bouc_wen_n2": (BoucWen(2.0, 0.2, 3.0, 0.6, 0.4, n=2.0, max_substep=0.02), 1e-5, "clockwise"),
}
NAMES = sorted(OPERATORS)
EXACT = [n for n in NAMES if n != "bouc_wen_n2"]

values = st.floats(-3.0, 3.0, allow_nan=False)
histories = st.lists(values, min_size=1, max_size=12)


def run(op: HysteresisOperator, us: list[float]) -> np.ndarray:
    s = op.initial_state(us[0])
    for u in us:
        s = op.advance(u, s)
    return s


def close(a: float, b: float, tol: float) -> bool:
    return abs(a - b) <= tol * max(1.0, abs(a), abs(b))


@pytest.mark.parametrize("name", NAMES)
@SETTINGS
@given(history=histories, u=values)
def test_output_is_pure(name: str, history: list[float], u: float) -> None:
    op, tol, _ = OPERATORS[name]
    s = run(op, history)
    before = s.copy()
    y = op.output(u, s)
    assert op.output(u, s) == y
    assert np.array_equal(s, before)
    s2 = op.advance(u, s)
    assert np.array_equal(s, before) and s2 is not s
    assert close(op.output(u, s2), y, tol)


@pytest.mark.parametrize("name", NAMES)
@SETTINGS
@given(rows=st.lists(st.tuples(histories, values), min_size=1, max_size=8))
def test_batched_matches_scalar(name: str, rows: list[tuple[list[float], float]]) -> None:
    op, _, _ = OPERATORS[name]
    states = np.array([run(op, h) for h, _ in rows]).reshape(len(rows), op.state_size)
    u = np.array([t for _, t in rows])
    y = np.array([op.output(float(ui), si) for ui, si in zip(u, states, strict=True)])
    s_next = np.array([op.advance(float(ui), si) for ui, si in zip(u, states, strict=True)])
    np.testing.assert_allclose(op.output_batch(u, states), y, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(
        op.advance_batch(u, states), s_next.reshape(len(u), -1), rtol=1e-12, atol=1e-12
    )


def refine(reversals: list[float], fractions: list[list[float]], pauses: int) -> list[float]:
    """Samples through every reversal value, at the given fractions of each leg, with repeats."""
    out = [reversals[0]]
    for j, (a, b) in enumerate(itertools.pairwise(reversals)):
        fr = fractions[j % len(fractions)] if fractions else []
        out += [a + f * (b - a) for f in sorted(fr)] + [b] * (1 + (pauses if j % 2 else 0))
    return out


@pytest.mark.parametrize("name", NAMES)
@SETTINGS
@given(
    reversals=st.lists(values, min_size=2, max_size=8),
    fr1=st.lists(st.lists(st.floats(0.01, 0.99), max_size=6), max_size=4),
    fr2=st.lists(st.lists(st.floats(0.01, 0.99), max_size=6), max_size=4),
    pauses=st.integers(0, 3),
)
def test_rate_independence(
    name: str, reversals: list[float], fr1: list[list[float]], fr2: list[list[float]], pauses: int
) -> None:
    """Two time parametrisations of one input path (different speeds, pauses): same outputs at
    the points they share (the reversal points)."""
    op, tol, _ = OPERATORS[name]
    assert op.rate_independent
    ys = []
    for fr, p in ((fr1, 0), (fr2, pauses)):
        samples = refine(reversals, fr, p)
        s = op.initial_state(samples[0])
        at_rev = []
        targets = iter(reversals[1:])
        target = next(targets)
        for u in samples[1:]:
            s = op.advance(u, s)
            if u == target:
                at_rev.append(op.output(u, s))
                target = next(targets, None)
        ys.append(np.array(at_rev))
    assert len(ys[0]) == len(ys[1]) == len(reversals) - 1
    for a, b in zip(ys[0], ys[1], strict=True):
        assert close(a, b, tol), (ys[0], ys[1])


@pytest.mark.parametrize("name", EXACT)
@SETTINGS
@given(history=histories, u=values, n=st.integers(2, 50))
def test_one_big_step_equals_many_small_ones(
    name: str, history: list[float], u: float, n: int
) -> None:
    op, tol, _ = OPERATORS[name]
    s0 = run(op, history)
    u0 = history[-1]
    s = s0
    for w in np.linspace(u0, u, n + 1)[1:]:
        s = op.advance(float(w), s)
    assert close(op.output(u, s0), op.output(u, s), tol)


@pytest.mark.parametrize("name", NAMES)
@SETTINGS
@given(a=st.floats(-3.0, -0.2), b=st.floats(0.2, 3.0), start=st.booleans())
def test_loop_energy_sign_matches_orientation(name: str, a: float, b: float, start: bool) -> None:
    """ΔE ≥ 0 for clockwise operators, ≤ 0 for counter-clockwise ones, on a settled cycle."""
    op, _, orientation = OPERATORS[name]
    if name in {"extended", "backlash"}:  # its minor loops drift: cycle through saturation
        a, b = a - 10.0, b + 10.0
    cycle = [a, b, a] if start else [b, a, b]
    s = op.initial_state(cycle[0])
    for _ in range(12):  # settle the non-wiping models (Dahl, Bouc–Wen)
        for u in cycle[1:]:
            s = op.advance(u, s)
    u, y = trace(op, np.array(cycle), s, subdivisions=200)
    energy = cycle_energy(u, y)
    scale = float(np.ptp(u) * np.ptp(y))
    if orientation == "clockwise":
        assert energy >= -1e-6 * scale
    elif orientation == "counter-clockwise":
        assert energy <= 1e-6 * scale
    else:
        assert abs(energy) <= 1e-9 * scale
    if abs(energy) > 1e-3 * scale:
        assert loop_orientation(u, y) == orientation
