"""The SMC paper's extended hysteresis: geometry, closed-form motion, special cases, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from hysteresis import ExtendedHysteresis, InvalidParameterError, Segment
from hysteresis.analysis import cycle_energy, loop_orientation, trace

SETTINGS = settings(derandomize=True, max_examples=60, deadline=None)
finite = st.floats(-3.0, 3.0, allow_nan=False)


@st.composite
def models(draw: st.DrawFn) -> ExtendedHysteresis:
    m_t = draw(st.floats(0.0, 2.0))
    m_b = draw(st.floats(0.0, 2.0))
    base = max(m_t, m_b)
    kw = dict(
        m_t=m_t,
        m_b=m_b,
        m_r=base + draw(st.floats(0.1, 10.0)),
        m_l=base + draw(st.floats(0.1, 10.0)),
        c_t=draw(st.floats(0.05, 3.0)),
        c_b=-draw(st.floats(0.05, 3.0)),
        c_r=draw(st.floats(0.05, 3.0)),
        c_l=-draw(st.floats(0.05, 3.0)),
        m_s=draw(st.floats(0.1, 10.0)),
        m_i=draw(st.floats(0.1, 10.0)),
    )
    try:
        return ExtendedHysteresis(**kw)
    except InvalidParameterError:
        assume(False)
        raise


def inputs(n: int = 25) -> st.SearchStrategy[list[float]]:
    return st.lists(st.floats(-6.0, 6.0, allow_nan=False), min_size=2, max_size=n)


def run(h: ExtendedHysteresis, vs: list[float], state: np.ndarray | None = None) -> np.ndarray:
    s = h.initial_state(vs[0]) if state is None else state
    for v in vs:
        s = h.advance(v, s)
    return s


# ------------------------------------------------------------------------------------ geometry
def test_defaults_are_the_reference_reading() -> None:
    h = ExtendedHysteresis()
    assert (h.m_r, h.m_l, h.m_t, h.m_b) == (5.0, 8.0, 0.7, 0.5)
    assert (h.c_t, h.c_r, h.c_b, h.c_l) == (1.0, 1.0, -1.0, -1.0)
    assert (h.slope_s, h.slope_i) == (h.m_r, h.m_l)
    v3, u3 = h.corners["P3"]
    assert v3 == pytest.approx((h.m_r * h.c_r + h.c_t) / (h.m_r - h.m_t))
    assert u3 == pytest.approx(h.m_r * (v3 - h.c_r))
    assert h.describe()["v3"] == pytest.approx(v3)
    # with m_s = m_r the s half-line continues the right line
    assert h.c_s == pytest.approx(-h.m_r * h.c_r)
    assert h.c_i == pytest.approx(-h.m_l * h.c_l)


@SETTINGS
@given(models())
def test_corners_lie_on_their_lines_and_outer_lines_are_continuous(h: ExtendedHysteresis) -> None:
    c = h.corners
    lines = {
        "P1": (Segment.LEFT, Segment.TOP),
        "P2": (Segment.RIGHT, Segment.BOTTOM),
        "P3": (Segment.RIGHT, Segment.TOP),
        "P4": (Segment.LEFT, Segment.BOTTOM),
    }
    for name, segs in lines.items():
        v, u = c[name]
        for seg in segs:
            assert h.line(seg).u_at(v) == pytest.approx(u, abs=1e-9 * max(1, abs(u)))
    assert h.line(Segment.OUTER_S).u_at(c["P3"][0]) == pytest.approx(c["P3"][1], abs=1e-9)
    assert h.line(Segment.OUTER_I).u_at(c["P4"][0]) == pytest.approx(c["P4"][1], abs=1e-9)
    assert c["P4"][0] <= c["P1"][0] < c["P3"][0]
    assert c["P4"][0] < c["P2"][0] <= c["P3"][0]


def test_line_helper_gives_the_papers_equivalent_inputs() -> None:
    h = ExtendedHysteresis()
    w_over_r = 0.37
    for seg, (m, c) in {
        Segment.TOP: (h.m_t, h.c_t),
        Segment.BOTTOM: (h.m_b, h.c_b),
        Segment.OUTER_S: (h.slope_s, h.c_s),
        Segment.OUTER_I: (h.slope_i, h.c_i),
    }.items():
        assert h.line(seg).v_at(-w_over_r) == pytest.approx(-(c + w_over_r) / m)
        assert (h.line(seg).paper_m, h.line(seg).paper_c) == (pytest.approx(m), pytest.approx(c))
    for seg, (m, c) in {Segment.RIGHT: (h.m_r, h.c_r), Segment.LEFT: (h.m_l, h.c_l)}.items():
        assert h.line(seg).v_at(-w_over_r) == pytest.approx(c - w_over_r / m)
    assert h.line(Segment.RIGHT).v_min == pytest.approx(h.corners["P2"][0])
    assert h.line(Segment.OUTER_S).v_max == math.inf
    with pytest.raises(ValueError, match="interior"):
        h.line(Segment.INTERIOR)
    assert math.isnan(ExtendedHysteresis.backlash().line(Segment.TOP).v_at(1.0))


# ------------------------------------------------------------------------------------ motion
def test_default_major_loop_segment_sequence() -> None:
    h = ExtendedHysteresis()
    s = h.initial_state(0.0)
    assert np.allclose(s, [0.0, 0.0]) and h.segment(s) is Segment.INTERIOR
    # rising from (0, 0): slope m_b to the right line at v_u = (m_r c_r + 0)/(m_r − m_b)
    v_u = h.m_r * h.c_r / (h.m_r - h.m_b)
    assert h.output(0.5, s) == pytest.approx(0.5 * h.m_b)
    assert h.segment_after(0.5, s) is Segment.INTERIOR
    assert h.output(1.2, s) == pytest.approx(h.m_r * (1.2 - h.c_r))
    assert h.segment_after(1.2, s) is Segment.RIGHT
    assert np.allclose(h.step_knots(3.0, s), [v_u, h.corners["P3"][0]])
    s = h.advance(3.0, s)
    assert h.segment(s) is Segment.OUTER_S and s[1] == pytest.approx(h.slope_s * 3 + h.c_s)
    # falling back along s to P3, then along the top (slope m_t), then the left line, then i
    assert h.output(0.0, s) == pytest.approx(h.c_t)
    assert h.segment_after(0.0, s) is Segment.TOP
    assert h.segment_after(-1.0, s) is Segment.LEFT
    assert h.segment_after(-2.0, s) is Segment.OUTER_I
    assert h.output(-2.0, s) == pytest.approx(h.slope_i * -2.0 + h.c_i)


def test_falling_meets_the_bottom_first_when_m_t_exceeds_m_b() -> None:
    h = ExtendedHysteresis()  # m_t = 0.7 > m_b = 0.5
    s = h.state(0.8, -0.55)  # just above the bottom near P2
    c_d = -0.55 - h.m_t * 0.8
    v_b = (h.c_b - c_d) / (h.m_t - h.m_b)
    assert h.corners["P4"][0] < v_b < 0.8
    assert h.segment_after(v_b + 1e-3, s) is Segment.INTERIOR
    assert h.segment_after(v_b - 1e-3, s) is Segment.BOTTOM
    assert h.output(v_b - 0.1, s) == pytest.approx(h.m_b * (v_b - 0.1) + h.c_b)


def test_rising_meets_the_top_first_when_m_b_exceeds_m_t() -> None:
    h = ExtendedHysteresis(m_t=0.5, m_b=0.7)
    v3 = h.corners["P3"][0]
    s = h.state(0.0, 0.9)  # just below the top
    c_u = 0.9
    v_h = (h.c_t - c_u) / (h.m_b - h.m_t)
    v_u = (h.m_r * h.c_r + c_u) / (h.m_r - h.m_b)
    assert v_u > v3 and v_h < v3  # the paper's case "v_u > v3"
    assert h.segment_after(v_h - 1e-3, s) is Segment.INTERIOR
    assert h.segment_after(v_h + 1e-3, s) is Segment.TOP
    assert h.output(v_h + 0.05, s) == pytest.approx(h.m_t * (v_h + 0.05) + h.c_t)
    assert h.segment_after(v3 + 0.1, s) is Segment.OUTER_S


def test_minor_loops_do_not_close_unless_m_t_equals_m_b() -> None:
    """Rise–fall–rise inside A shifts u by (m_b − m_t)·(fall length): no wiping-out."""
    h = ExtendedHysteresis()
    s0 = h.initial_state(0.0)
    direct = h.output(0.4, s0)
    via = run(h, [0.0, 0.3, 0.1, 0.4], s0)[1]
    assert via - direct == pytest.approx((h.m_b - h.m_t) * 0.2)
    g = ExtendedHysteresis(m_t=0.6, m_b=0.6)
    assert run(g, [0.0, 0.3, 0.1, 0.4])[1] == pytest.approx(g.output(0.4, g.initial_state(0.0)))


@SETTINGS
@given(models(), inputs(40))
def test_state_stays_admissible(h: ExtendedHysteresis, vs: list[float]) -> None:
    s = h.initial_state(vs[0])
    assert h.is_admissible(s)
    for v in vs:
        s = h.advance(v, s)
        assert h.is_admissible(s, tol=1e-8 * max(1.0, abs(s[0]), abs(s[1]))), (s, h.corners)


@SETTINGS
@given(models(), inputs(12), st.integers(2, 30))
def test_one_big_step_equals_many_small_ones(
    h: ExtendedHysteresis, vs: list[float], n: int
) -> None:
    s_big = s_small = h.initial_state(vs[0])
    for v in vs[1:]:
        for w in np.linspace(s_small[0], v, n + 1)[1:]:
            s_small = h.advance(float(w), s_small)
        s_big = h.advance(v, s_big)
        assert s_big[1] == pytest.approx(s_small[1], abs=1e-9 * max(1.0, abs(s_big[1])))


@SETTINGS
@given(models(), inputs(20), st.floats(-6, 6))
def test_output_is_pure_and_consistent_with_advance(
    h: ExtendedHysteresis, vs: list[float], v: float
) -> None:
    s = run(h, vs)
    before = s.copy()
    y1, y2 = h.output(v, s), h.output(v, s)
    assert y1 == y2 and np.array_equal(s, before)
    assert h.output(v, h.advance(v, s)) == pytest.approx(y1, abs=1e-12 * max(1, abs(y1)))


@SETTINGS
@given(models(), st.lists(st.tuples(finite, finite, finite), min_size=1, max_size=20))
def test_batched_matches_scalar(
    h: ExtendedHysteresis, rows: list[tuple[float, float, float]]
) -> None:
    states = np.array([run(h, [a, b]) for a, b, _ in rows])
    v = np.array([c for _, _, c in rows])
    scalar = np.array([h.output(float(vi), si) for vi, si in zip(v, states, strict=True)])
    assert np.allclose(h.output_batch(v, states), scalar, rtol=1e-12, atol=1e-12)
    assert np.allclose(h.advance_batch(v, states)[:, 1], scalar, rtol=1e-12, atol=1e-12)


# ------------------------------------------------------------------------------------ inverse
@SETTINGS
@given(models(), st.floats(-8.0, 8.0))
def test_boundary_inverse_reaches_the_target(h: ExtendedHysteresis, u: float) -> None:
    far_left, far_right = h.corners["P4"][0] - 10.0, h.corners["P3"][0] + 10.0
    low = h.initial_state(far_left)
    v = h.boundary_inverse(u, "rising")
    assume(v > far_left)
    assert h.output(v, low) == pytest.approx(u, abs=1e-9 * max(1, abs(u)))
    high = h.initial_state(far_right)
    w = h.boundary_inverse(u, "falling")
    assume(w < far_right)
    assert h.output(w, high) == pytest.approx(u, abs=1e-9 * max(1, abs(u)))
    assert w <= v + 1e-9  # the falling branch lies left of (above) the rising one


def test_inverse_on_a_segment_checks_its_range() -> None:
    h = ExtendedHysteresis()
    v = h.inverse(0.5, Segment.RIGHT)
    assert h.m_r * (v - h.c_r) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="outside its range"):
        h.inverse(10.0, Segment.RIGHT)


# ------------------------------------------------------------------------------------ special cases
@SETTINGS
@given(st.floats(0.2, 5.0), st.floats(0.0, 2.0), st.floats(0.0, 2.0), inputs(40))
def test_backlash_matches_its_closed_form(m: float, a: float, b: float, vs: list[float]) -> None:
    c_r, c_l = a + 0.05, -b - 0.05
    h = ExtendedHysteresis.backlash(m, c_r, c_l, u_max=1e3)
    s = h.initial_state(vs[0])
    u = s[1]
    for v in vs:
        u = max(m * (v - c_r), min(m * (v - c_l), u))  # classical backlash
        s = h.advance(v, s)
        assert s[1] == pytest.approx(u, abs=1e-9)


@SETTINGS
@given(st.floats(0.2, 5.0), st.floats(0.2, 5.0), st.floats(0.0, 2.0), inputs(40))
def test_dead_zone_matches_its_closed_form(ms: float, mi: float, w: float, vs: list[float]) -> None:
    c_r, c_l = w + 0.01, -0.5 * w - 0.01
    h = ExtendedHysteresis.dead_zone(ms, mi, c_r, c_l)
    assert h.area == pytest.approx(0.0, abs=1e-12)
    s = h.initial_state(vs[0])
    for v in vs:
        expected = ms * (v - c_r) if v >= c_r else (mi * (v - c_l) if v <= c_l else 0.0)
        s = h.advance(v, s)
        assert s[1] == pytest.approx(expected, abs=1e-9)


def test_major_loop_energy_is_minus_the_quadrilateral_area() -> None:
    h = ExtendedHysteresis()
    v, u = trace(h, np.array([-3.0, 3.0, -3.0]))
    assert loop_orientation(v, u) == "counter-clockwise"
    assert cycle_energy(v, u) == pytest.approx(-h.area, rel=1e-12)
    # shoelace by hand for the defaults
    p4, p2, p3, p1 = (h.corners[k] for k in ("P4", "P2", "P3", "P1"))
    xs, ys = zip(p4, p2, p3, p1, strict=True)
    shoelace = 0.5 * abs(np.dot(xs, np.roll(ys, -1)) - np.dot(ys, np.roll(xs, -1)))
    assert h.area == pytest.approx(shoelace)


# ------------------------------------------------------------------------------------ validation
@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"m_r": 0.6}, r"side slope m_r must exceed m_t and m_b, got m_r=0.6, m_t=0.7"),
        ({"m_l": 0.5}, r"side slope m_l must exceed m_t and m_b, got m_l=0.5"),
        ({"m_s": 0.0}, r"outer slope m_s must be > 0, got m_s=0"),
        ({"m_i": -1.0}, r"outer slope m_i must be > 0, got m_i=-1"),
        ({"m_t": -0.1}, r"m_t >= 0 and m_b >= 0, got m_t=-0.1"),
        ({"c_t": -3.0}, r"corners out of order.*need v4 <= v1.*got v1=-1.50685"),
        ({"c_r": -3.0}, r"need v1 < v3.*got v1=-0.958904, v2=-3.55556, v3=-3.25581"),
        ({"c_b": float("nan")}, r"c_b must be a finite number"),
    ],
)
def test_invalid_geometry_is_rejected_with_the_failing_condition(
    kwargs: dict[str, float], pattern: str
) -> None:
    with pytest.raises(InvalidParameterError, match=pattern):
        ExtendedHysteresis(**kwargs)


def test_inadmissible_state_is_rejected() -> None:
    h = ExtendedHysteresis()
    with pytest.raises(InvalidParameterError, match="not admissible"):
        h.state(0.0, 5.0)


def test_replace_moves_the_defaulted_outer_slopes_with_the_side_slopes() -> None:
    from dataclasses import replace

    h = replace(ExtendedHysteresis(), m_r=6.0, m_l=9.0)
    assert (h.slope_s, h.slope_i) == (6.0, 9.0)
    assert h.output(10.0, h.initial_state(5.0)) == pytest.approx(6.0 * 10.0 + h.c_s)
    pinned = replace(ExtendedHysteresis(m_s=5.0), m_r=6.0)
    assert pinned.slope_s == 5.0  # an explicit m_s stays
