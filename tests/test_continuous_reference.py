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
    for name, x_inf in (("vts.nohyst_nograv", 0.0), ("vts.nohyst_grav", 0.192831)):
        P = dataclasses.replace(get(name).defaults, duration=20.0)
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
    assert fine.q[2] == fine.q[1] and fine.sticks >= 1  # stuck from before 2 s on
    # the stall lies inside the no-gravity stick band |k x + p x³| ≤ c
    x = fine.x[-1]
    assert abs(P.k * x + P.p * x**3) <= P.c


@pytest.mark.parametrize(
    ("name", "dq", "dpeak"),
    # measured (tools/vts_continuous_check.py): the default runs' errors against the continuous
    # reference; tolerance 5 % of each (they are the control period's, not noise)
    [("vts.hyst_nograv", -2.00e-4, 1.04e-3), ("vts.hyst_grav", None, None)],
)
def test_default_runs_against_the_continuous_reference(name, dq, dpeak) -> None:
    P = get(name).defaults
    ref = simulate_continuous(P, P.duration, [P.duration])
    ev = evaluate(name, {})
    assert ev.status == "ok"
    err_q = ev.metrics["q_final"] - ref.q[-1]
    err_peak = ev.metrics["peak_abs_x"] - ref.peak_abs_x
    if dq is None:
        assert abs(err_q) < 1e-3 and abs(err_peak) < 2e-3
        return
    assert err_q == pytest.approx(dq, rel=0.05)
    assert err_peak == pytest.approx(dpeak, rel=0.05)
