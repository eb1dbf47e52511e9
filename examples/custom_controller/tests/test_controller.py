"""Regression and physics tests of custom_controller.pi_vts on flexbed's VTS scenarios.

The regression data sit next to this file (tests/test_controller/*.npz); accept an intended
change of behaviour with ``pytest --force-regen`` and commit the files.
"""

from __future__ import annotations

import pytest

import flexbed

PI_VTS = "custom_controller.pi_vts:make"
LOAD = {"gravity_ff": False}  # the link load g = 2000 N m, not compensated by feed-forward
DURATION = 3.0


def test_trajectory_matches_the_stored_one(flexbed_regression):
    flexbed_regression.run_and_check(
        "vts.nohyst_grav", controller=PI_VTS, overrides=LOAD, duration=1.0,
        basename="pi_vts_nohyst_grav",
    )  # fmt: skip


def test_integral_removes_the_load_offset_the_paper_law_leaves():
    """Without hysteresis x̃ = x at rest, so the paper's law settles at q = −g/Kp exactly
    (Kp (θ_r − θ + x̃) = g) and the integral drives q to 0."""
    p = flexbed.params("vts.nohyst_grav")
    paper = flexbed.run("vts.nohyst_grav", LOAD, duration=DURATION)
    pi = flexbed.run("vts.nohyst_grav", LOAD, PI_VTS, duration=DURATION)
    assert paper.metrics["q_final"] == pytest.approx(-p.g / p.kp, abs=1e-6)
    assert abs(pi.metrics["q_final"]) < 1e-4
    assert pi.metrics["x_hat_final"] == pytest.approx(pi.metrics["x_final"], abs=1e-6)


def test_with_hysteresis_the_offset_left_is_the_torsion_estimate_error():
    """The integral makes θ − x̃ = θ_r; the link then sits at q = x̃ − x, which motor-side
    signals cannot see (the hysteresis keeps x off the memoryless inverse of τ)."""
    pi = flexbed.run("vts.hyst_grav", LOAD, PI_VTS, duration=DURATION)
    m = pi.metrics
    assert m["q_final"] == pytest.approx(m["x_hat_final"] - m["x_final"], abs=1e-4)
    assert abs(m["q_final"]) > 1e-2  # not removed
