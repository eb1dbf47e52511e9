"""The continuous-time VTS reference (tests/continuous_vts_reference.py) checked on its own —
analytic equilibria, integration tolerance, the stick it ends in — and flexbed's default runs
measured against it (docs/vts-claims.md, "Which reference")."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from continuous_vts_reference import simulate_continuous

from flexbed.runner import evaluate
from flexbed.scenarios import get


def test_without_hysteresis_the_reference_reaches_the_analytic_equilibria() -> None:
    """No gravity: q, x → 0; gravity with u_ff = g and VTS feedback: q → 0, x → h₀⁻¹(g)."""
    for name in ("vts.nohyst_nograv", "vts.nohyst_grav"):
        P = dataclasses.replace(get(name).defaults, duration=20.0)
        roots = np.roots([P.p, 0.0, P.k, -P.g])  # h₀(x) = k x + p x³ = g
        x_inf = float(roots[np.abs(roots.imag) < 1e-12].real[0])
        ref = simulate_continuous(P, 20.0, [20.0])
        assert abs(ref.q[-1]) < 1e-9 and ref.x[-1] == pytest.approx(x_inf, abs=1e-6), name
        assert ref.sticks == 0


def test_stick_slip_reference_is_converged_and_ends_stuck() -> None:
    """Tolerance 1e-9 against 1e-11 agrees to 1e-9; the run ends in stick (q constant after the
    last stick, |F_req| ≤ c there by construction) at q(2 s) = 0.038805."""
    P = get("vts.hyst_nograv").defaults
    fine = simulate_continuous(P, 5.0, [1.0, 2.0, 5.0])
    coarse = simulate_continuous(P, 5.0, [1.0, 2.0, 5.0], rtol=1e-9, atol=1e-11)
    assert np.max(np.abs(fine.q - coarse.q)) < 1e-9
    assert abs(fine.peak_abs_x - coarse.peak_abs_x) < 1e-9
    assert fine.q[1] == pytest.approx(0.038805, abs=1e-6)
    # stuck from before 2 s on: θ and q then move together, by < 1e-9 rad over 3 s
    assert abs(fine.q[2] - fine.q[1]) < 1e-9 and fine.sticks >= 1
    # the stall lies inside the no-gravity stick band |k x + p x³| ≤ c
    x = fine.x[-1]
    assert abs(P.k * x + P.p * x**3) <= P.c


@pytest.mark.parametrize(
    ("name", "dq", "dpeak"),
    # measured (tools/vts_continuous_check.py): the default runs' errors against the continuous
    # reference; tolerance 5 % of each (they are the control period's, not noise)
    [("vts.hyst_nograv", -2.00e-4, 1.04e-3), ("vts.hyst_grav", -3.71e-5, 3.64e-4)],
)
def test_default_runs_against_the_continuous_reference(name, dq, dpeak) -> None:
    P = get(name).defaults
    ref = simulate_continuous(P, P.duration, [P.duration])
    ev = evaluate(name, {})
    assert ev.status == "ok"
    err_q = ev.metrics["q_final"] - ref.q[-1]
    err_peak = ev.metrics["peak_abs_x"] - ref.peak_abs_x
    assert err_q == pytest.approx(dq, rel=0.05)
    assert err_peak == pytest.approx(dpeak, rel=0.05)
