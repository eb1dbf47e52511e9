"""`--set actuator=FILE` on the VTS scenarios: the shipped files run (python backend; compiled is
refused with one line), the trace carries the chain, and bad combinations fail loudly."""

from __future__ import annotations

import pytest

from actuators import actuator_names
from flexbed.errors import InvalidParameterError
from flexbed.runner import resolve, run_scenario
from flexbed.sim.actuator import load_actuator
from flexbed.sim.backends import UnsupportedBackendError

SENS = "plant/sensors"


@pytest.mark.parametrize("name", actuator_names())
def test_vts_runs_each_shipped_actuator(tmp_path, name):
    """From θ = q = −1 to 0: the link comes within 0.05 rad in 1 s; the delivered motor torque
    stays within 6 % of the file's peak torque N k_t i_peak: the limit clips the reference i*,
    the loop's tracking error under back-EMF lets i overshoot it (measured 3.0 % Lemon, 4.0 %
    Orange, 0.3 % Pomegranate)."""
    res = run_scenario("vts.hyst_nograv", {"actuator": name, "duration": "1"}, out_dir=tmp_path)
    assert res.status == "ok" and (tmp_path / "trace.rrd").exists()
    tr = res.trajectory
    assert abs(tr.channel(SENS, "link_angle")[-1]) < 0.05
    spec = load_actuator(name)
    assert max(abs(tr.channel(SENS, "motor_torque"))) <= spec.peak_torque * 1.06
    assert {"gearbox", "torsion"} <= set(tr.groups["plant/joint_torque"])


def test_compiled_backend_is_refused_with_one_line(tmp_path):
    with pytest.raises(UnsupportedBackendError, match="actuator"):
        run_scenario("vts.hyst_nograv", {"actuator": "tree_lemon_50", "backend": "compiled",
                                         "duration": "0.01"}, out_dir=tmp_path)  # fmt: skip


def test_actuator_with_scenario_friction_is_refused():
    with pytest.raises(InvalidParameterError, match="from the file"):
        resolve("vts.hyst_nograv", {"actuator": "tree_lemon_50", "fc": "3"})
    with pytest.raises(InvalidParameterError, match="no actuator file"):
        resolve("vts.hyst_nograv", {"actuator": "nothing_here"})
