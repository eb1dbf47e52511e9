"""The identification excitation (``joint.excite``, :class:`ChirpTorque`) and identification
straight from recorded traces (row alignment of commands and plant channels)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from controllers.excitation import ChirpTorque
from flexbed.analysis.identify import Request, identify
from flexbed.cli import main
from flexbed.runner import run_scenario
from hysteresis import InvalidParameterError


def test_chirp_is_a_decaying_linear_sweep() -> None:
    c = ChirpTorque(2.0, 1.0, 5.0, 2.0, decay=0.5)
    t = np.linspace(0.0, 2.0, 20001)
    u = np.array([c.torque(float(x)) for x in t])
    # instantaneous frequency f0 + (f1 − f0) t/T from the zero crossings
    idx = np.flatnonzero(np.diff(np.sign(u)) != 0)
    mid = 0.5 * (t[idx[1:]] + t[idx[:-1]])
    freq = 0.5 / np.diff(t[idx])
    assert np.allclose(freq, 1.0 + 2.0 * mid, rtol=0.01, atol=0.02)
    peak_late = np.max(np.abs(u[t > 1.8]))
    assert peak_late <= 2.0 * math.exp(-1.8 / 0.5) * 1.001
    with pytest.raises(InvalidParameterError):
        ChirpTorque(sweep_time=0.0)


def test_excitation_slips_first_then_sticks(tmp_path) -> None:
    sets = {"duration": "0.6", "decay": "0.15", "f_start": "5", "f_stop": "10"}
    res = run_scenario("joint.excite", sets, out_dir=tmp_path)
    traj = res.trajectory
    x_enc = traj.channel("controller/internals", "torsion")
    x = traj.channel("plant/sensors", "torsion")
    assert np.max(np.abs(x_enc - x)) < 1e-12  # θ − q of the encoders is the torsion
    xd = traj.channel("controller/internals", "torsion_velocity")
    tau = traj.channel("plant/joint_torque", "torsion")
    p = json.loads((tmp_path / "run.json").read_text())["parameters"]
    stop = tau - (p["k"] * x + p["p"] * x**3 + p["D"] * xd)  # the stop element's force
    t = traj.time
    assert np.max(np.abs(stop[t < 0.2])) == pytest.approx(p["c"], rel=1e-9)  # slips
    assert np.ptp(stop[t > 0.5]) < 0.5 * p["c"]  # later minor loops stay in pre-sliding


def test_extended_hysteresis_from_an_smc_trace(tmp_path) -> None:
    """Command → delivered torque, aligned by the default one-row delay, recovers the run's
    actual (randomly perturbed) actuator; the left line, never reached, is held."""
    res = run_scenario(
        "smc.fig3", {"perturbation": "random", "duration": "1.5"}, seed=3, out_dir=tmp_path
    )
    actual = {k: res.metrics[f"actual_{k}"] for k in ("m_r", "m_t", "m_b", "c_t", "c_r", "c_b")}
    fix = {"m_l": repr(res.metrics["actual_m_l"]), "c_l": repr(res.metrics["actual_c_l"])}
    out = identify(
        Request(
            tmp_path / "trace.rrd", "extended", "controller/command/actuator",
            "plant/sensors/u", fix=fix,
        )
    )  # fmt: skip
    assert out.series.delay == 1
    for name, value in actual.items():
        assert out.values[name] == pytest.approx(value, rel=1e-6), name
    assert out.part_stats("fit")["rms"] < 1e-9


def test_params_lists_the_excitation_parameters(capsys) -> None:
    assert main(["params", "joint.excite"]) == 0
    text = capsys.readouterr().out
    assert "f_stop = 8.0" in text and "law = 'hysteretic'" in text


def test_encoder_settings_reach_the_recorded_torsion(tmp_path) -> None:
    """With a sensing layer (docs/sensing.md) the recorded torsion is the encoders' reading: a
    coarse link encoder must change it (a setting that is silently ignored would fake data)."""
    import dataclasses

    from flexbed.scenarios.excitation import ExcitationParams

    if "counts_link" not in {f.name for f in dataclasses.fields(ExcitationParams)}:
        pytest.skip("no sensing layer in this version")
    sets = {"duration": "0.05", "counts_link": "4096"}
    traj = run_scenario("joint.excite", sets, out_dir=tmp_path).trajectory
    x_enc = traj.channel("controller/internals", "torsion")
    assert np.max(np.abs(x_enc - traj.channel("plant/sensors", "torsion"))) > 1e-4
