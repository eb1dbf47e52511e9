"""How runs are scored: plug-ins on the scenario's metrics, saturation, open-loop excitation.

Real MuJoCo runs of a few hundred milliseconds; every expected value comes from the signals
themselves (recomputed with numpy here) or from closed form (a sine's RMS A/√2).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

import flexbed
from flexbed.analysis.diagnosis import SATURATION_NOTE_FRACTION, run_notes, saturated
from flexbed.cli import main
from flexbed.runner import run_scenario
from flexbed.scenarios.metrics import saturated_fraction, spectral_band
from flexbed.traces.recording import Trajectory

HERE = Path(__file__).resolve().parent
PD = "plugin_controllers:pd"


@pytest.fixture(autouse=True)
def _plugins_importable(monkeypatch):
    monkeypatch.syspath_prepend(str(HERE))


def test_readme_snippet_works_with_a_users_controller(tmp_path):
    """README: ``r.metrics["q_final"], r["link_angle"]`` with ``controller=`` a plug-in."""
    r = flexbed.run("vts.hyst_grav", {"H": 0.5}, controller=PD, duration=0.2, out=tmp_path / "p")
    builtin = flexbed.run("vts.hyst_grav", {"H": 0.5}, duration=0.2, out=tmp_path / "b")
    assert r.metrics["q_final"] == pytest.approx(float(r["link_angle"][-1]), abs=0.0)
    assert set(r.metrics) == set(builtin.metrics)  # the same keys as the built-in
    assert r.metrics["x_hat_final"] is None and r.metrics["r_final"] is None  # no such internals
    for key in ("q_final", "peak_abs_x", "saturated_fraction", "u_chatter_rms_last_1s"):
        assert r.metrics[key] is not None, key
    # the plug-in is the built-in's PD without torsion feedback: a different, finite outcome
    assert math.isfinite(r.metrics["q_final"])
    assert r.metrics["q_final"] != builtin.metrics["q_final"]


def test_smc_plugin_scored_on_plant_metrics_with_null_internals(tmp_path):
    """An SMC scenario with a plug-in that records none of the SMC internals."""
    r = run_scenario(
        "smc.fig3", {"controller_plugin": "plugin_controllers:smc_like"}, out_dir=tmp_path,
        duration=0.05,
    )  # fmt: skip
    m = r.metrics
    assert m["s_final"] is None and m["fraction_in_layer"] is None
    assert m["x1_final"] == pytest.approx(float(r.trajectory.channel("plant/sensors", "angle")[-1]))
    assert m["v_sign_changes_per_step"] is not None and m["saturated_fraction"] == 0.0


def test_saturation_is_measured_and_noted(tmp_path, capsys):
    """arm.p2p with kd_1 = 1e300: the joint-1 command sits beyond ±300 N·m (ctrlrange)."""
    argv = ["run", "arm.p2p", "--set", "kd_1=1e300", "--duration", "0.2",
            "--out", str(tmp_path / "sat")]  # fmt: skip
    assert main(argv) == 0
    assert "note: the command was clamped at the actuator's limit" in capsys.readouterr().out
    r = run_scenario("arm.p2p", {"kd_1": "1e300"}, out_dir=tmp_path / "again", duration=0.2)
    u = r.trajectory.channel("controller/command", "motor_1")[:-1]
    frac = r.metrics["saturated_fraction"]
    assert frac > 0.9 and frac == pytest.approx(np.mean(np.abs(u) > 300.0))
    default = run_scenario("arm.p2p", {}, out_dir=tmp_path / "ok", duration=0.2)
    assert default.metrics["saturated_fraction"] < SATURATION_NOTE_FRACTION
    assert saturated(default.metrics) is None


def test_saturated_fraction_counts_rows_outside_the_limits():
    t = np.arange(6) * 0.1
    u = np.array([[0.0], [5.0], [-5.0], [2.0], [1.0], [99.0]])  # last row: never applied
    traj = Trajectory(t, np.arange(6), {"controller/command": ("motor",)},
                      {"controller/command": u})  # fmt: skip
    assert saturated_fraction(traj, {"motor": (-3.0, 3.0)}) == pytest.approx(2 / 5)
    assert saturated_fraction(traj, {"other": (-3.0, 3.0)}) == 0.0
    assert saturated({"saturated_fraction": 0.011}) and not saturated({"saturated_fraction": 0.01})


def test_open_loop_scenarios_get_excitation_metrics(tmp_path):
    """joint.sine: u = 3000 sin(2π·2 t) over whole periods: RMS A/√2, range 2A, band at 2 Hz."""
    r = run_scenario("joint.sine", {}, out_dir=tmp_path / "sine", duration=1.0)
    m = r.metrics
    assert "q_final" not in m and "settling_time_q" not in m
    assert m["u_rms"] == pytest.approx(3000 / math.sqrt(2), rel=1e-3)
    assert m["u_range"] == pytest.approx(6000, rel=1e-3)
    assert m["u_band_f05_hz"] == pytest.approx(2.0) and m["u_band_f95_hz"] == pytest.approx(2.0)
    x = r.trajectory.channel("plant/sensors", "torsion")
    assert m["x_range"] == pytest.approx(np.ptp(x), abs=0.0)
    assert run_notes("joint.sine", {}, m, 1.0, ("open-loop",)) == []
    e = run_scenario("joint.excite", {}, out_dir=tmp_path / "excite", duration=2.0)
    # a chirp 0.5 → 8 Hz over 2 s with a 1 s decay: most of its power below the end frequency
    assert 0.3 <= e.metrics["u_band_f05_hz"] < e.metrics["u_band_f95_hz"] <= 8.5
    assert "settling_time_q" not in e.metrics


def test_spectral_band_of_two_tones():
    """Power ⅓ at 5 Hz and ⅔ at 20 Hz: 5 % of the power is below 5 Hz, 95 % below 20 Hz."""
    t = np.arange(2000) / 1000.0
    u = np.sin(2 * np.pi * 5 * t) + math.sqrt(2) * np.sin(2 * np.pi * 20 * t)
    assert spectral_band(t, u) == pytest.approx((5.0, 20.0))
    assert spectral_band(t, np.ones_like(t)) == (None, None)


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
