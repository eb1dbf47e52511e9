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


def test_stored_data_without_a_new_metric_stay_valid_and_the_new_key_is_reported(
    short_run, flexbed_regression, tmp_path
):
    data = regression_data(short_run)
    old = {k: v for k, v in data.items() if k != "metrics/peak_abs_x"}  # stored before it existed
    np.savez_compressed(tmp_path / "ref.npz", **old)
    from flexbed.pytest_plugin import NewRegressionKeys

    with pytest.warns(NewRegressionKeys, match="metrics/peak_abs_x"):
        flexbed_regression.check(short_run, fullpath=tmp_path / "ref.npz")
    assert set(np.load(tmp_path / "ref.npz").files) == set(old)  # the stored file is untouched


def test_a_stored_key_the_run_no_longer_has_still_fails(short_run, flexbed_regression, tmp_path):
    data = regression_data(short_run)
    data["metrics/removed_metric"] = np.array(1.0)
    np.savez_compressed(tmp_path / "ref.npz", **data)
    with pytest.raises(AssertionError, match="removed_metric"):
        flexbed_regression.check(short_run, fullpath=tmp_path / "ref.npz")


def test_a_new_key_still_compares_the_stored_ones(short_run, flexbed_regression, tmp_path):
    data = regression_data(short_run)
    del data["metrics/peak_abs_x"]
    data["plant/sensors/motor_angle"] = data["plant/sensors/motor_angle"] + 1e-3
    np.savez_compressed(tmp_path / "ref.npz", **data)
    with pytest.warns(UserWarning), pytest.raises(AssertionError, match="motor_angle"):
        flexbed_regression.check(short_run, fullpath=tmp_path / "ref.npz")


@pytest.mark.parametrize("bad", [math.nan, -1.0, math.inf, "x"])
def test_run_and_check_refuses_a_tolerance_that_is_not_a_finite_number(bad, flexbed_regression):
    with pytest.raises(ValueError, match="need a finite rtol >= 0"):
        flexbed_regression.run_and_check("joint.pd", duration=0.01, rtol=bad)
