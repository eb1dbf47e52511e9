"""`--set actuator=FILE` on the VTS scenarios: the shipped files run (on every backend: the
compiled one gives the python trace bit for bit), the trace carries the chain, and bad
combinations fail loudly."""

from __future__ import annotations

import json

import numpy as np
import pytest

from actuators import actuator_names
from flexbed.errors import InvalidParameterError
from flexbed.runner import resolve, run_scenario
from flexbed.sim.actuator import load_actuator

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


def test_compiled_backend_runs_the_actuator_as_python_does(tmp_path):
    sets = {"actuator": "tree_lemon_50", "duration": "0.02"}
    runs = {
        b: run_scenario("vts.hyst_nograv", {**sets, "backend": b}, out=tmp_path / b)
        for b in ("python", "compiled")
    }
    run_json = json.loads((tmp_path / "compiled" / "run.json").read_text())
    assert run_json["backend"] == "compiled"
    a, b = runs["python"].trajectory, runs["compiled"].trajectory
    for group in a.groups:
        np.testing.assert_array_equal(a.values[group], b.values[group], err_msg=group)


def test_actuator_with_scenario_friction_is_refused():
    with pytest.raises(InvalidParameterError, match="from the file"):
        resolve("vts.hyst_nograv", {"actuator": "tree_lemon_50", "fc": "3"})
    with pytest.raises(InvalidParameterError, match="no actuator file"):
        resolve("vts.hyst_nograv", {"actuator": "nothing_here"})


ARM_FILES = {"actuator_1": "tree_pomegranate_160", "actuator_2": "tree_orange_80"}


def test_arm_runs_with_an_actuator_file_per_joint(tmp_path):
    """Pomegranate on joint 1, Orange on joint 2: regulation runs (ok) and ends within 1 cm at
    the tip after 1 s (measured 5.7 mm); the command is clamped at each file's peak torque
    (ctrlrange) and the delivered torque stays within 6 % of it."""
    res = run_scenario("arm.regulate", {**ARM_FILES, "duration": "1"}, out_dir=tmp_path)
    assert res.status == "ok"
    assert res.metrics["ee_error_final"] < 0.01
    tr = res.trajectory
    for j, name in ((1, "tree_pomegranate_160"), (2, "tree_orange_80")):
        peak = load_actuator(name).peak_torque
        assert abs(tr.channel(SENS, f"motor_torque_{j}")).max() <= peak * 1.06


def test_arm_drives_start_holding_the_static_equilibrium(tmp_path):
    """Target = start: the drives begin in the steady state that delivers g(q_start), so the
    links stay within 1e-4 rad for 50 ms (without it the arm would sag until the current
    loop caught up)."""
    sets = {**ARM_FILES, "q1_target": "-0.3", "q2_target": "0.8", "duration": "0.05"}
    res = run_scenario("arm.regulate", sets, out_dir=tmp_path)
    assert res.status == "ok"
    for j in (1, 2):
        q = res.trajectory.channel(SENS, f"link_angle_{j}")
        assert abs(q - q[0]).max() < 1e-4


def test_arm_refuses_a_gearbox_it_cannot_lump(tmp_path):
    bad = tmp_path / "hd.toml"
    bad.write_text(
        'source = "test"\n[motor]\ninertia = 1e-5\ntorque_constant = 0.05\nresistance = 0.3\n'
        'inductance = 1e-4\n[gear]\nratio = 100\ninertia = 0.01\nlaw = "hysteretic"\n'
        "stiffness = 1e4\ncoulomb_limit = 2.0\n[torsion_bar]\nstiffness = 5e3\n"
    )
    with pytest.raises(InvalidParameterError, match="cannot be lumped"):
        resolve("arm.regulate", {"actuator_1": str(bad)})


@pytest.mark.slow
def test_identify_fits_the_hysteretic_gearbox_law_from_an_actuator_trace(tmp_path):
    """joint.sine through the Orange chain with a hysteretic gearbox (k = 16000, c = 3 N m,
    k_stick = 1.6e6, D = 100): `flexbed identify` on the trace's gearbox deflection and torque
    recovers k, c, D and k_stick to 1e-9 relative (the data are the law's own output)."""
    import json
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from test_actuator_electrics import spec_with

    from flexbed.cli import main

    gear = {"law": "hysteretic", "stiffness": 16000.0, "cubic": 0.0, "coulomb_limit": 3.0,
            "k_stick": 1.6e6, "damping": 100.0}  # fmt: skip
    spec_with(tmp_path, gear=gear)
    sets = {"actuator": str(tmp_path / "actuator.toml"), "duration": "1", "amplitude": "150",
            "frequency": "3", "H": "0.5"}  # fmt: skip
    assert run_scenario("joint.sine", sets, out_dir=tmp_path / "run").status == "ok"
    trace, out = str(tmp_path / "run" / "trace.rrd"), str(tmp_path / "id")
    args = ["identify", trace, "--law", "hysteretic", "--input", "plant/sensors/gearbox",
            "--output", "plant/joint_torque/gearbox",
            "--velocity", "plant/sensors/gearbox_velocity", "--out", out]  # fmt: skip
    code = main(args)
    assert code == 0
    got = json.loads((tmp_path / "id" / "identified.json").read_text())["parameters"]
    for key, value in (("k", 16000.0), ("c", 3.0), ("D", 100.0), ("k_stick", 1.6e6)):
        assert got[key]["value"] == pytest.approx(value, rel=1e-9)
