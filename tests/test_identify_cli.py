"""``flexbed identify`` end to end: traces and CSV in, identified.json/fit.png out, bad input as
one line with exit 2, and a fitted law run back through ``flexbed run --params-from``."""

from __future__ import annotations

import json

import numpy as np
import pytest
from identify_cases import CASES, Case

from flexbed import scenarios
from flexbed.cli import main
from flexbed.traces.trace import read_trace
from hysteresis import JointTorqueLaw

# Low frequencies (far below the 19.5 Hz joint resonance): the re-run's stick-slip timing then
# follows the measured one (docs/identification.md, "closed-loop sensitivity").
EXCITE = ["--set", "duration=0.5", "--set", "f_stop=4", "--set", "decay=0.5"]
NOISE_SD = 5.0  # N m, seeded white noise on the joint torque


def _error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.fixture(scope="module")
def excitation_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("excite")
    assert main(["run", "joint.excite", *EXCITE, "--out", str(out)]) == 0
    return out / "trace.rrd"


def _channels(path) -> dict[str, np.ndarray]:
    _, g = read_trace(path)
    names, _, _, vals = g["controller/internals"]
    tnames, _, _, tau = g["plant/joint_torque"]
    return {
        "t": g["plant/time"][3][:, 0],
        "x": vals[:, names.index("torsion")],
        "x_velocity": vals[:, names.index("torsion_velocity")],
        "y": tau[:, tnames.index("torsion")],
    }


def test_hysteretic_law_from_an_excitation_trace_is_exact(excitation_run, tmp_path) -> None:
    out = tmp_path / "id"
    code = main([
        "identify", str(excitation_run), "--law", "hysteretic",
        "--input", "controller/internals/torsion", "--output", "plant/joint_torque/torsion",
        "--out", str(out),
    ])  # fmt: skip
    assert code == 0
    doc = json.loads((out / "identified.json").read_text())
    assert (out / "fit.png").stat().st_size > 10_000
    assert doc["data"]["velocity"] == "controller/internals/torsion_velocity"
    defaults = scenarios.get("joint.excite").defaults
    truth = {k: getattr(defaults, k) for k in ("k", "p", "c", "D", "k_stick")}
    for name, value in truth.items():
        assert doc["parameters"][name]["value"] == pytest.approx(value, rel=1e-6), name
    assert doc["scenario"]["set"].startswith("--set law=hysteretic --set k=")
    assert set(doc["correlation"]["names"]) == set(truth)
    # run back: the re-run's torque reproduces the recorded validation samples
    rerun = tmp_path / "rerun"
    assert main([
        "run", "joint.excite", *EXCITE, "--params-from", str(out / "identified.json"),
        "--out", str(rerun),
    ]) == 0  # fmt: skip
    n_val = doc["validation"]["samples"]
    y, tau = _channels(excitation_run)["y"][-n_val:], _channels(rerun / "trace.rrd")["y"][-n_val:]
    rms = float(np.sqrt(np.mean((y - tau) ** 2)))
    assert rms <= 10 * doc["validation"]["rms"] + 1e-9 * np.ptp(y)


@pytest.mark.slow
def test_fitted_law_run_back_reproduces_the_validation_data(excitation_run, tmp_path) -> None:
    """Noisy torque → fit → ``flexbed run --params-from``: the re-run's torque differs from the
    measured validation samples by the reported validation residual (the noise)."""
    data = _channels(excitation_run)
    rng = np.random.default_rng(7)
    noisy = dict(data, y=data["y"] + NOISE_SD * rng.standard_normal(len(data["y"])))
    np.savez(tmp_path / "m.npz", **noisy)
    out = tmp_path / "id"
    assert main([
        "identify", str(tmp_path / "m.npz"), "--law", "hysteretic", "--input", "x",
        "--output", "y", "--validate", "0.3", "--out", str(out),
    ]) == 0  # fmt: skip
    doc = json.loads((out / "identified.json").read_text())
    reported = doc["validation"]["rms"]
    assert reported == pytest.approx(NOISE_SD, rel=0.1)
    rerun = tmp_path / "rerun"
    assert main([
        "run", "joint.excite", *EXCITE, "--params-from", str(out / "identified.json"),
        "--out", str(rerun),
    ]) == 0  # fmt: skip
    meta = json.loads((rerun / "run.json").read_text())
    assert meta["parameters"]["c"] == doc["parameters"]["c"]["value"]
    tau = _channels(rerun / "trace.rrd")["y"]
    n_val = doc["validation"]["samples"]
    r = noisy["y"][-n_val:] - tau[-n_val:]
    assert float(np.sqrt(np.mean(r**2))) == pytest.approx(reported, rel=0.05)


def test_csv_with_named_columns(tmp_path) -> None:
    case = CASES["cubic"]
    d = case.data()
    path = tmp_path / "lab.csv"
    cols = ["time", "torsion", "rate", "torque"]
    np.savetxt(
        path, np.column_stack([d["t"], d["x"], d["x_velocity"], d["y"]]), delimiter=",",
        header=",".join(cols), comments="",
    )  # fmt: skip
    out = tmp_path / "id"
    assert main([
        "identify", str(path), "--law", "cubic", "--input", "torsion", "--output", "torque",
        "--velocity", "rate", "--out", str(out),
    ]) == 0  # fmt: skip
    doc = json.loads((out / "identified.json").read_text())
    for name, value in case.true.items():
        assert doc["parameters"][name]["value"] == pytest.approx(value, rel=1e-9)
    assert doc["method"].startswith("linear least squares")


def test_unknown_channel_lists_the_available_ones(tmp_path, capsys) -> None:
    path = CASES["dahl"].write(tmp_path / "d.npz")
    code = main(["identify", str(path), "--law", "dahl", "--input", "u", "--output", "y",
                 "--out", str(tmp_path / "o")])  # fmt: skip
    assert code == 2
    line = _error_line(capsys)
    assert "unknown input channel 'u'" in line and "available: t, x, y" in line
    assert not (tmp_path / "o").exists()  # nothing written for bad input


def test_damping_needs_a_rate_or_a_time_column(tmp_path, capsys) -> None:
    path = tmp_path / "notime.csv"
    np.savetxt(path, np.ones((50, 2)).cumsum(axis=0), delimiter=",", header="x,y", comments="")
    code = main(["identify", str(path), "--law", "linear", "--input", "x", "--output", "y",
                 "--out", str(tmp_path / "o")])  # fmt: skip
    assert code == 2
    assert "needs the input rate" in _error_line(capsys)


def test_too_few_samples(tmp_path, capsys) -> None:
    path = CASES["dahl"].write(tmp_path / "d.npz", n=16)
    code = main(["identify", str(path), "--law", "dahl", "--input", "x", "--output", "y",
                 "--out", str(tmp_path / "o")])  # fmt: skip
    assert code == 2
    assert "too few samples" in _error_line(capsys)


def test_stop_that_never_slips_is_not_identifiable(tmp_path, capsys) -> None:
    never = Case(
        "hysteretic", {"k": 1e4, "p": 1e5, "c": 1e5, "D": 5.0, "k_stick": 2e5},
        lambda v: JointTorqueLaw.hysteretic(**v), 0.1,
    )  # fmt: skip
    path = never.write(tmp_path / "d.npz")
    code = main(["identify", str(path), "--law", "hysteretic", "--input", "x", "--output", "y",
                 "--out", str(tmp_path / "o")])  # fmt: skip
    assert code == 2
    line = _error_line(capsys)
    assert "not identifiable" in line and "c=" in line and "stop element slipping" in line
    # holding c makes the rest identifiable (k and k_stick apart through the virgin stop's offset)
    code = main(["identify", str(path), "--law", "hysteretic", "--input", "x", "--output", "y",
                 "--fix", "c=1e5", "--out", str(tmp_path / "o")])  # fmt: skip
    assert code == 0
    doc = json.loads((tmp_path / "o" / "identified.json").read_text())
    assert doc["parameters"]["k_stick"]["value"] == pytest.approx(2e5, rel=1e-6)
    assert doc["parameters"]["c"]["fixed"] is True


def test_collinear_parameters_are_reported(tmp_path, capsys) -> None:
    """A linear law with a rate proportional to the torsion: k and D act together."""
    t = np.linspace(0, 1, 200)
    x = np.exp(2 * t) * 1e-3
    np.savez(tmp_path / "d.npz", t=t, x=x, x_velocity=2 * x, y=1e4 * x + 5 * 2 * x)
    code = main(["identify", str(tmp_path / "d.npz"), "--law", "linear", "--input", "x",
                 "--output", "y", "--out", str(tmp_path / "o")])  # fmt: skip
    assert code == 2
    line = _error_line(capsys)
    assert "k, D act on the output only together" in line or "D, k act" in line


def test_bad_fix_and_init_keys(tmp_path, capsys) -> None:
    path = CASES["bouc_wen"].write(tmp_path / "d.npz")
    base = ["identify", str(path), "--law", "bouc_wen", "--input", "x", "--output", "y",
            "--out", str(tmp_path / "o")]  # fmt: skip
    assert main([*base, "--fix", "kk=1"]) == 2
    assert "unknown parameter 'kk' in --fix" in _error_line(capsys)
    assert main([*base, "--init", "A=2"]) == 2
    assert "held fixed" in _error_line(capsys)
    assert main([*base, "--law", "bouc-wen"]) == 2
    assert "unknown law 'bouc-wen'; choose one of linear, cubic" in _error_line(capsys)


def test_params_from_checks_the_scenario(tmp_path, capsys) -> None:
    ext = CASES["extended"]
    path = ext.write(tmp_path / "e.npz")
    out = tmp_path / "ext"
    assert main(["identify", str(path), "--law", "extended", "--input", "x", "--output", "y",
                 "--out", str(out)]) == 0  # fmt: skip
    capsys.readouterr()
    code = main(["run", "joint.sine", "--params-from", str(out / "identified.json"),
                 "--out", str(tmp_path / "r")])  # fmt: skip
    assert code == 2
    line = _error_line(capsys)
    assert "scenario 'joint.sine' cannot take law 'extended'" in line
    dahl = tmp_path / "dahl"
    assert main(["identify", str(CASES["dahl"].write(tmp_path / "d.npz")), "--law", "dahl",
                 "--input", "x", "--output", "y", "--out", str(dahl)]) == 0  # fmt: skip
    capsys.readouterr()
    assert main(["run", "joint.sine", "--params-from", str(dahl / "identified.json")]) == 2
    assert "law 'dahl' is not taken by any scenario" in _error_line(capsys)


def test_params_from_a_joint_of_the_arm(tmp_path) -> None:
    from flexbed.analysis.identify.apply import params_from
    from flexbed.analysis.identify.data import IdentifyInputError

    case = CASES["hysteretic"]
    out = tmp_path / "id"
    assert main(["identify", str(case.write(tmp_path / "h.npz")), "--law", "hysteretic",
                 "--input", "x", "--output", "y", "--out", str(out)]) == 0  # fmt: skip
    path = out / "identified.json"
    sets = params_from("arm.regulate", f"{path}:2")
    assert sets["law_2"] == "hysteretic"
    assert float(sets["k_stick_2"]) == pytest.approx(case.true["k_stick"], rel=1e-9)
    assert set(sets) == {"law_2", "k_2", "p_2", "c_2", "D_2", "k_stick_2"}
    with pytest.raises(IdentifyInputError, match="name the joint"):
        params_from("arm.regulate", path)
    with pytest.raises(IdentifyInputError, match="has no joint 3"):
        params_from("arm.regulate", f"{path}:3")
    with pytest.raises(IdentifyInputError, match="has no joint 1"):
        params_from("joint.sine", f"{path}:1")
    assert params_from("joint.sine", path)["law"] == "hysteretic"
