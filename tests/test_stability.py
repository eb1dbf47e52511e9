"""VTS Section V stability report: A, G(s) and the Popov/circle numbers against independent maths.

The independent model is the Laplace transform of eqs. (1), (2), (4), (12), (32) in the
coordinates (Q, Θ, X̃), written down without A:

    (H s² + D s + k) Q − (D s + k) Θ                        = −U      link, ψ-input −b₂ = 1/H
    −(D s + k) Q + (J s² + (D + Kd + B) s + k + Kp) Θ − Kp X̃ = U       motor
    L Q − L Θ + (s + L) X̃                                   = 0       observer lag (32)

so det M(s) = H J det(sI − A) and G(s) = (Θ − Q)/U.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from flexbed import scenarios
from flexbed.analysis.stability import (
    StabilityParams,
    analyze,
    build_A,
    build_b,
    build_c,
    build_report,
    frequency_response,
    params_from_overrides,
    report_figures,
    rhp_sweep,
    run_stability,
    state_space,
    transfer_function,
)
from flexbed.errors import OverrideError
from flexbed.vts_table import TABLE_I
from hysteresis import InvalidParameterError

P = np.polynomial.polynomial  # coefficient arrays in increasing powers
FAST = {"points_per_decade": 300}


def laplace_matrix(p: StabilityParams) -> list[list[np.ndarray]]:
    """The 3×3 polynomial matrix M(s) above (increasing-power coefficients)."""
    link = np.array([p.k, p.D, p.H])
    spring = np.array([p.k, p.D])
    motor = np.array([p.k + p.Kp, p.D + p.Kd + p.B, p.J])
    return [
        [link, -spring, np.zeros(1)],
        [-spring, motor, np.array([-p.Kp])],
        [np.array([p.L]), np.array([-p.L]), np.array([p.L, 1.0])],
    ]


def det3(M: list[list[np.ndarray]]) -> np.ndarray:
    """Cofactor expansion of a 3×3 polynomial determinant."""

    def m2(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
        return P.polysub(P.polymul(a, d), P.polymul(b, c))

    t0 = P.polymul(M[0][0], m2(M[1][1], M[1][2], M[2][1], M[2][2]))
    t1 = P.polymul(M[0][1], m2(M[1][0], M[1][2], M[2][0], M[2][2]))
    t2 = P.polymul(M[0][2], m2(M[1][0], M[1][1], M[2][0], M[2][1]))
    return P.polyadd(P.polysub(t0, t1), t2)


def G_direct(p: StabilityParams, w: np.ndarray) -> np.ndarray:
    """G(jω) = (Θ − Q)/U from the 3×3 Laplace system, solved at each s = jω."""
    s = 1j * w
    M = np.empty((w.size, 3, 3), dtype=complex)
    for i, row in enumerate(laplace_matrix(p)):
        for j, poly in enumerate(row):
            M[:, i, j] = P.polyval(s, poly)
    rhs = np.broadcast_to(np.array([-1.0, 1.0, 0.0], dtype=complex)[None, :, None], (w.size, 3, 1))
    sol = np.linalg.solve(M, rhs)[:, :, 0]
    return sol[:, 1] - sol[:, 0]


W_FINE = np.logspace(-4, 6, 200_001)


def popov_min(F: np.ndarray, w: np.ndarray, sigma: float, eps: float) -> float:
    """min over the grid of Re[(1 + jωσ)F(jω)] + eps = X − σY + eps."""
    return float(np.min(F.real - sigma * w * F.imag + eps))


@pytest.mark.parametrize("H", [0.5, 2.0])
@pytest.mark.parametrize("B", [0.0, 3.0])
def test_eigenvalues_match_hand_derived_characteristic_polynomial(H: float, B: float) -> None:
    p = StabilityParams(H=H, B=B)
    res = analyze(replace_fast(p))
    char = det3(laplace_matrix(p)) / (p.H * p.J)  # increasing powers, monic
    assert char[-1] == pytest.approx(1.0)
    np.testing.assert_allclose(char[::-1], np.poly(build_A(p)), rtol=1e-10)
    roots = np.roots(char[::-1])
    key = np.lexsort((roots.imag, roots.real))
    np.testing.assert_allclose(roots[key], res.eigenvalues, rtol=1e-8)
    assert res.hurwitz
    assert res.ctrb_rank == 5 and res.obsv_rank == 5


def test_table_i_eigenvalues_regression() -> None:
    eig = analyze(replace_fast(StabilityParams())).eigenvalues
    expected = [-92.5373967 - 100.1965034j, -92.5373967 + 100.1965034j]
    np.testing.assert_allclose(eig[:2], expected, rtol=1e-8)
    assert eig[-1].real == pytest.approx(-9.7738097, rel=1e-7) and eig[-1].imag == 0


@pytest.mark.parametrize("H", [0.5, 2.0])
def test_G_python_control_matches_direct_solve(H: float) -> None:
    p = StabilityParams(H=H)
    w = np.logspace(-2, 4, 301)
    ref = G_direct(p, w)
    A, b, c = build_A(p), build_b(p), build_c()
    inv = np.array([c @ np.linalg.inv(1j * wi * np.eye(5) - A) @ b for wi in w])
    ss = state_space(p)
    tf = transfer_function(p)
    np.testing.assert_allclose(np.squeeze(ss(1j * w)), ref, rtol=1e-9)
    np.testing.assert_allclose(np.squeeze(tf(1j * w)), ref, rtol=1e-9)
    np.testing.assert_allclose(inv, ref, rtol=1e-9)
    np.testing.assert_allclose(frequency_response(A, b, c, 0.0, w), ref, rtol=1e-9)
    sG = np.squeeze(transfer_function(p, "sG")(1j * w))
    np.testing.assert_allclose(sG, 1j * w * ref, rtol=1e-9)
    np.testing.assert_allclose(np.squeeze(state_space(p, "sG")(1j * w)), 1j * w * ref, rtol=1e-9)
    assert G_direct(p, np.array([1e-9]))[0].real == pytest.approx(1 / p.k, rel=1e-6)  # G(0) = 1/k


def replace_fast(p: StabilityParams) -> StabilityParams:
    from dataclasses import replace

    return replace(p, **FAST)


@pytest.mark.parametrize("H", [0.5, 2.0])
def test_gamma_sigma_range_consistent_with_fine_grid(H: float) -> None:
    p = StabilityParams(H=H)
    res = analyze(p).gamma
    eps = 1.0 / res.k2
    F = G_direct(p, W_FINE)
    assert res.sigma_range is not None
    lo, hi = res.sigma_range
    inside = [lo * 1.02 + 1e-9, *([hi * 0.98] if math.isfinite(hi) else [lo * 10 + 1.0])]
    for sigma in inside:
        assert popov_min(F, W_FINE, sigma, eps) > 0, sigma
    if lo > 0:
        assert popov_min(F, W_FINE, lo * 0.98, eps) < 0
    if math.isfinite(hi):
        assert popov_min(F, W_FINE, hi * 1.02, eps) < 0
    # circle criterion (σ = 0): k2 < −1/min Re G on the fine grid
    assert res.circle_k2 == pytest.approx(-1.0 / float(np.min(F.real)), rel=1e-6)
    assert res.min_re == pytest.approx(float(np.min(F.real)), rel=1e-6)


def test_delta_loop_hmin_admits_sigma_and_hmax_does_not() -> None:
    """The RHP claim for G(s)·s: holds at H_min, fails at H_max (measured, not assumed)."""
    lo_res = analyze(StabilityParams(H=0.5)).delta
    hi_res = analyze(StabilityParams(H=2.0)).delta
    assert lo_res.rhp and not hi_res.rhp
    assert hi_res.min_re == pytest.approx(-1.03347e-4, rel=1e-4)
    assert hi_res.w_min_re == pytest.approx(28.237, rel=1e-3)
    # At the leftmost point Re jωG < 0 while ω·Im jωG = ω² Re G > 0: X − σY < 0 for all σ ≥ 0.
    w = np.array([hi_res.w_min_re])
    sG = 1j * w * G_direct(StabilityParams(H=2.0), w)
    assert sG.real[0] < 0 and (w * sG.imag)[0] > 0
    assert hi_res.sigma_range is None and hi_res.sigma_range_k2_inf is None
    # H_min: an admissible σ for k2 = ∞ holds pointwise on the fine grid; above σ_hi it fails.
    p = StabilityParams(H=0.5)
    F = 1j * W_FINE * G_direct(p, W_FINE)
    assert lo_res.sigma_range is not None
    lo, hi = lo_res.sigma_range
    assert lo == 0.0 and 0 < hi < 1e-3
    assert popov_min(F, W_FINE, 0.5 * hi, 0.0) > 0
    assert popov_min(F, W_FINE, 1.05 * hi, 0.0) < 0
    # ω → ∞ end point of the G(s)·s Popov plot: (0, −(1/J + 1/H))
    assert lo_res.limits["w_to_inf"] == pytest.approx((0.0, -(1.0 + 1.0 / 0.5)))


def test_delta_k2_max_equals_circle_bound_at_hmax() -> None:
    res = analyze(StabilityParams(H=2.0)).delta
    assert res.k2_max == pytest.approx(res.circle_k2, rel=1e-8)
    assert res.sigma_at_k2_max == 0.0
    below = analyze(StabilityParams(H=2.0, k2_delta=0.99 * res.k2_max)).delta
    above = analyze(StabilityParams(H=2.0, k2_delta=1.01 * res.k2_max)).delta
    assert below.sigma_range is not None and above.sigma_range is None


def test_rhp_sweep_finds_critical_inertia() -> None:
    sweep = rhp_sweep(StabilityParams(n_sweep=3, **FAST))
    assert not sweep["holds_for_all_H"]
    assert [r["rhp"] for r in sweep["rows"]] == [True, False, False]
    (h_crit,) = sweep["H_critical"]
    assert h_crit == pytest.approx(0.57882, abs=2e-4)
    for H, ok in ((h_crit - 1e-3, True), (h_crit + 1e-3, False)):
        w = np.logspace(0, 3, 30001)
        F = 1j * w * G_direct(StabilityParams(H=H), w)
        assert (float(np.min(F.real)) >= 0) == ok


def test_run_stability_writes_report(tmp_path) -> None:
    doc = run_stability(
        {"H": "0.5", "k2_delta": "inf", "n_sweep": "3", "points_per_decade": "200"}, tmp_path
    )
    data = json.loads((tmp_path / "stability.json").read_text())
    assert data == json.loads(json.dumps(doc))
    assert data["result"]["params"]["H"] == 0.5
    assert data["result"]["hurwitz"] is True
    assert data["H_max"]["delta_loop_sG"]["rhp"] is False
    for name in data["figures"]:
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(OverrideError):
        run_stability({"nope": "1"}, tmp_path)
    with pytest.raises(OverrideError):
        run_stability({"H": "heavy"}, tmp_path)
    with pytest.raises(InvalidParameterError):
        run_stability({"H": "-1"}, tmp_path)
    with pytest.raises(InvalidParameterError):
        run_stability({"H_min": "3"}, tmp_path)


def test_table_i_is_read_by_the_scenarios_and_the_stability_command() -> None:
    """The paper's values (Section V-C) once, in TABLE_I; the VTS scenarios and
    ``flexbed stability`` default to the same numbers."""
    paper = {"J": 1, "D": 5, "Kp": 1e4, "Kd": 200, "H_min": 0.5, "H_max": 2, "k": 1e4, "p": 1e4}
    paper |= {"L": 10, "g": 2000, "c": 1000, "e0": 1, "B": 0}
    assert {k: getattr(TABLE_I, k) for k in paper} == paper
    st = StabilityParams()
    assert (st.H, st.H_min, st.H_max, st.k2_gamma) == (2.0, 0.5, 2.0, TABLE_I.p)
    for name in ("vts.nohyst_nograv", "vts.hyst_nograv", "vts.nohyst_grav", "vts.hyst_grav"):
        sc = scenarios.get(name)
        d = sc.defaults
        ours = (d.J, d.H, d.D, d.kp, d.kd, d.k, d.L, d.B, d.p)
        assert ours == (st.J, st.H, st.D, st.Kp, st.Kd, st.k, st.L, st.B, st.p), name
        assert (d.theta0, d.c) == (-TABLE_I.e0, TABLE_I.c)
        assert d.g == (TABLE_I.g if name.endswith("_grav") else 0.0)
        assert sc.uncertainty.corners == {
            "Hmin": {"H": repr(st.H_min)},
            "Hmax": {"H": repr(st.H_max)},
        }


def _given_curve(fig, gid: str = "given") -> tuple[np.ndarray, np.ndarray]:
    (line,) = [ln for ln in fig.axes[0].get_lines() if ln.get_gid() == gid]
    return np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)


@pytest.mark.parametrize("loop", ["G", "sG"])
def test_popov_plots_draw_the_given_H(loop: str) -> None:
    """``flexbed stability --set H=...``: the bold curve is that H's Popov plot, checked against
    the independent Laplace-domain G(jω) on the report's own ω grid; two H give two curves."""
    name = f"popov_{loop}.png"
    curves = {}
    for H in (1.0, 1.5):
        params = params_from_overrides({"H": repr(H), "n_sweep": "3", **_FAST_STR})
        report = build_report(params)
        fig = report_figures(report)[name]
        X, Y = _given_curve(fig)
        g = report.given.grid
        w = np.logspace(math.log10(g["w_min"]), math.log10(g["w_max"]), g["points"])
        F = G_direct(params, w) * (1j * w if loop == "sG" else 1.0)
        np.testing.assert_allclose(X, F.real, rtol=1e-7, atol=1e-12 * np.max(np.abs(F.real)))
        np.testing.assert_allclose(Y, w * F.imag, rtol=1e-7, atol=1e-12 * np.max(np.abs(w * F)))
        bounds = {ln.get_gid() for ln in fig.axes[0].get_lines()} & {"H_min", "H_max"}
        assert bounds == {"H_min", "H_max"}
        assert f"H = {H:g}" in fig.axes[0].get_title()
        curves[H] = (X, Y)
    (X1, Y1), (X2, Y2) = curves[1.0], curves[1.5]
    for a, b in ((X1.min(), X2.min()), (Y1.min(), Y2.min()), (Y1.max(), Y2.max())):
        assert abs(a - b) > 0.01 * max(abs(a), abs(b)), (a, b)  # different curves, not a relabel


def test_rhp_plot_marks_the_given_H_and_a_bound_is_not_drawn_twice() -> None:
    marks = {}
    for H in (0.5, 1.25):
        report = build_report(params_from_overrides({"H": repr(H), "n_sweep": "3", **_FAST_STR}))
        figs = report_figures(report)
        marks[H] = _given_curve(figs["popov_sG_rhp_vs_H.png"])
        assert marks[H][0].tolist() == [H]
        assert marks[H][1].tolist() == [report.given.delta.min_re]
        gids = [ln.get_gid() for ln in figs["popov_G.png"].axes[0].get_lines()]
        want = ["H_max", "given"] if H == 0.5 else ["H_min", "H_max", "given"]
        assert [g for g in gids if g in ("H_min", "H_max", "given")] == want
    assert marks[0.5][1][0] >= 0 > marks[1.25][1][0]  # the right-half-plane claim at each H


_FAST_STR = {k: str(v) for k, v in FAST.items()}
