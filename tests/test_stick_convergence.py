"""The sticking hysteresis plant against the exact event-driven stick–slip reference
(tests/stick_slip_reference.py): the error is the pre-sliding compliance, ~c/k_stick."""

from __future__ import annotations

import dataclasses

import pytest
from stick_slip_reference import simulate

from flexbed.runner import evaluate
from flexbed.scenarios import get
from flexbed.scenarios.vts import make_controller


@pytest.mark.parametrize(
    ("k_stick", "q_tol", "peak_tol"),
    # docs/vts-claims.md, "Convergence": measured errors 1.9e-4 / 3.1e-4 at k_stick = 1e7 and
    # 7.2e-3 / 3.3e-3 at 1e5; the tolerances sit 30 % above them.
    [(1e7, 2.5e-4, 4.1e-4), (1e5, 9.3e-3, 4.3e-3)],
)
def test_gravity_case_converges_to_the_rigid_stick_reference(k_stick, q_tol, peak_tol):
    P = dataclasses.replace(get("vts.hyst_grav").defaults, k_stick=k_stick)
    ref = simulate(P, make_controller(P), P.duration)
    ev = evaluate("vts.hyst_grav", {"k_stick": repr(k_stick)})
    assert ev.status == "ok"
    q_err = abs(ev.metrics["q_final"] - ref.q[-1])
    peak_err = abs(ev.metrics["peak_abs_x"] - ref.peak_abs_x)
    assert q_err <= q_tol and peak_err <= peak_tol
    assert q_err >= q_tol / 2  # the error is the stated one, not accidentally smaller
    assert ref.sticks >= 1 and abs(ref.q[-1] - 0.0586) < 1e-3  # the stall is real
