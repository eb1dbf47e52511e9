"""flexbed's pytest plugin: what it stores, per-signal tolerances, and failing runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

import flexbed
from flexbed.pytest_plugin import regression_data, regression_tolerances


@pytest.fixture(scope="module")
def short_run():
    return flexbed.run("vts.hyst_grav", duration=0.05)


def test_stored_form_downsamples_and_keeps_undefined_metrics_as_nan(short_run):
    data = regression_data(short_run, rows=100)
    assert len(data["time"]) == 101 and data["time"][1] == pytest.approx(5e-4)
    assert "plant/sensors/link_angle" in data and "controller/internals/x_hat" in data
    assert not any(k.startswith("plant/qpos") for k in data)
    assert short_run.metrics["settling_time_q"] is None
    assert math.isnan(data["metrics/settling_time_q"])
    tol = regression_tolerances(data, 1e-6)
    peak = np.max(np.abs(data["plant/sensors/link_angle"]))
    assert tol["plant/sensors/link_angle"] == {"atol": 1e-6 * peak, "rtol": 0.0}
    assert tol["time"] == {"atol": 0.0, "rtol": 0.0}


def test_a_per_signal_tolerance_decides_a_nudged_signal(short_run, flexbed_regression, tmp_path):
    data = regression_data(short_run)
    key = "plant/sensors/motor_angle"
    data[key] = data[key] + 1e-3
    np.savez_compressed(tmp_path / "ref.npz", **data)
    with pytest.raises(AssertionError, match="motor_angle"):
        flexbed_regression.check(short_run, fullpath=tmp_path / "ref.npz")
    flexbed_regression.check(short_run, fullpath=tmp_path / "ref.npz",
                             tolerances={key: {"atol": 2e-3}})  # fmt: skip


def test_a_diverged_run_fails_the_check(flexbed_regression, tmp_path):
    r = flexbed.run("joint.pd", {"dt": 0.01, "integrator": "euler"}, duration=0.5)
    with pytest.raises(pytest.fail.Exception, match="ended diverged"):
        flexbed_regression.check(r, fullpath=tmp_path / "never.npz")
    assert not (tmp_path / "never.npz").exists()
