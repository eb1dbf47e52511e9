"""`flexbed actuator FILE`: every shipped file's datasheet figures recomputed here from the TOML
text (tomllib, closed forms, scipy's generalized eigensolver), and the files ship as package
data."""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import eigh

from actuators import ACTUATORS_DIR, actuator_names
from flexbed.analysis.actuator_datasheet import BODE_FILES, datasheet, state_space
from flexbed.cli import main
from flexbed.sim.actuator import load_actuator

ROOT = Path(__file__).resolve().parents[1]
NAMES = actuator_names()


def test_at_least_three_cited_files_ship():
    assert len(NAMES) >= 3
    for name in NAMES:
        data = tomllib.loads((ACTUATORS_DIR / f"{name}.toml").read_text(encoding="utf-8"))
        assert len(data["source"]) > 80 and "assumed" in data
        for key in ("inertia", "torque_constant", "resistance", "inductance"):
            assert data["motor"][key] > 0
        assert data["gear"]["ratio"] > 0


@pytest.mark.parametrize("name", NAMES)
def test_datasheet_figures_recomputed_from_the_file(name):
    raw = tomllib.loads((ACTUATORS_DIR / f"{name}.toml").read_text(encoding="utf-8"))
    m, g, b = raw["motor"], raw["gear"], raw["torsion_bar"]
    N = g["ratio"]
    d = datasheet(load_actuator(name))
    J = m["inertia"] * N**2
    assert d.reflected_inertia == pytest.approx(J, rel=1e-12)
    assert d.electrical_time_constant == pytest.approx(m["inductance"] / m["resistance"])
    assert d.peak_torque == pytest.approx(N * m["torque_constant"] * m["peak_current"])
    assert d.continuous_torque == pytest.approx(N * m["torque_constant"] * m["continuous_current"])
    assert d.no_load_speed == pytest.approx(m["bus_voltage"] / (m["torque_constant"] * N))
    kg, kb, Ig, Ib = g["stiffness"], b["stiffness"], g["inertia"], b["inertia"]
    # Output locked: J Ig ω⁴ − (J (kg + kb) + Ig kg) ω² + kg kb = 0.
    p = [J * Ig, -(J * (kg + kb) + Ig * kg), kg * kb]
    np.testing.assert_allclose(d.locked_frequencies, np.sqrt(np.sort(np.roots(p))), rtol=1e-9)
    K = np.array([[kg, -kg, 0], [-kg, kg + kb, -kb], [0, -kb, kb]])
    w2 = eigh(K, np.diag([J, Ig, Ib]), eigvals_only=True)
    np.testing.assert_allclose(d.free_frequencies, np.sqrt(w2[1:]), rtol=1e-7)
    # The file's own maximum output speed (CJT dq_p) is the no-load speed within 1 %.
    assert d.no_load_speed == pytest.approx(raw["limits"]["max_output_speed"], rel=1e-2)


@pytest.mark.parametrize("name", NAMES)
def test_bode_models_have_the_static_gains_of_the_chain(name):
    """Locked: current → torque has DC gain N k_t; loaded (H = 1): current → angle falls as
    N k_t / ((J + I_g + I_b + H) ω²) well below the first resonance."""
    spec = load_actuator(name)
    A, B, C = state_space(spec, "locked")
    dc = (-C[1] @ np.linalg.solve(A, B)).item()
    assert dc == pytest.approx(spec.gear.ratio * spec.motor.torque_constant, rel=1e-9)
    A, B, C = state_space(spec, "load", 1.0)
    w = 0.5
    G = (C[0] @ np.linalg.solve(1j * w * np.eye(len(A)) - A, B)).item()
    total = spec.reflected_inertia + spec.gear.inertia + spec.torsion_bar.inertia + 1.0
    assert abs(G) == pytest.approx(spec.gear.ratio * spec.motor.torque_constant / (total * w**2),
                                   rel=0.05)  # fmt: skip


def test_cli_prints_the_datasheet_and_writes_bode_plots(tmp_path, capsys):
    assert main(["actuator", "tree_lemon_50", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert re.search(r"reflected inertia = inertia × ratio² = .* = 0\.0472 kg m²", out)
    assert "electrical time constant L/R = 0.2817 ms" in out
    for tag in ("link_angle", "joint_torque"):
        assert (tmp_path / f"bode_{tag}.png").stat().st_size > 10_000


def test_cli_bad_file_is_one_line_exit_2(tmp_path, capsys):
    assert main(["actuator", "no_such_drive"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "shipped: tree_lemon_50" in err
    bad = tmp_path / "bad.toml"
    bad.write_text('source = "x"\n[motor]\ninertia = 1e-5\n[gear]\nratio = 10\n')
    assert main(["actuator", str(bad)]) == 2
    assert "torque_constant" in capsys.readouterr().err


def test_the_files_are_package_data():
    """pyproject ships actuators/*.toml with the `actuators` package (a non-editable install
    then finds them next to actuators/__init__.py, where actuator_path looks)."""
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"]
    assert "actuators*" in cfg["packages"]["find"]["include"]
    assert cfg["package-data"]["actuators"] == ["*.toml"]
    assert sorted(p.name for p in ACTUATORS_DIR.glob("*.toml")) == [f"{n}.toml" for n in NAMES]
    assert math.isfinite(load_actuator(ACTUATORS_DIR / f"{NAMES[0]}.toml").reflected_inertia)


def test_cli_out_follows_the_run_directory_rule(tmp_path, capsys):
    """--out holding files is refused without --overwrite; --overwrite replaces only the
    datasheet's own plots and refuses a directory holding anything else."""
    out = tmp_path / "ds"
    assert main(["actuator", "tree_lemon_50", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["actuator", "tree_lemon_50", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "already holds files" in err and "--overwrite" in err and "\n" not in err
    assert main(["actuator", "tree_lemon_50", "--out", str(out), "--overwrite"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(BODE_FILES)
    (out / "notes.txt").write_text("mine")
    capsys.readouterr()
    assert main(["actuator", "tree_lemon_50", "--out", str(out), "--overwrite"]) == 2
    assert "notes.txt" in capsys.readouterr().err
    assert (out / "notes.txt").read_text() == "mine"
