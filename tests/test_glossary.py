"""Every parameter and every metric of every scenario has a unit and a one-line meaning."""

from __future__ import annotations

import dataclasses

import pytest

from flexbed import scenarios
from flexbed.cli import main
from flexbed.glossary import RUN_OPTIONS, metric, parameter, parameter_rows
from flexbed.runner import evaluate


@pytest.mark.parametrize("name", scenarios.names())
def test_every_parameter_is_described(name):
    defaults = scenarios.get(name).defaults
    rows = parameter_rows(defaults)
    assert [r[0] for r in rows] == [f.name for f in dataclasses.fields(defaults)]
    cls = type(defaults).__name__
    missing = [f.name for f in dataclasses.fields(defaults) if parameter(f.name, cls) is None]
    assert not missing, f"{name}: no glossary entry (flexbed/glossary.py) for {missing}"
    for pname, _, unit, rng, meaning in rows:
        assert meaning and rng and unit != "?", f"{name}: {pname} lacks a range or a meaning"


def test_class_specific_meaning_wins():
    assert parameter("g", "SMCParams").unit == "m/s²"
    assert parameter("g", "VTSParams").unit == "N·m"
    assert "joint 2" in parameter("kp_2", "ArmParams").meaning


@pytest.mark.parametrize("name", ["joint.pd", "vts.hyst_grav", "smc.fig3", "arm.p2p"])
def test_every_metric_has_a_unit(name):
    ev = evaluate(name, {}, duration=0.05)
    assert ev.metrics
    missing = [m for m in ev.metrics if metric(m) is None]
    assert not missing, f"{name}: metrics without a glossary entry: {missing}"


def test_params_command_shows_units_ranges_meanings_and_run_options(capsys):
    assert main(["params", "smc.fig3"]) == 0
    out = capsys.readouterr().out
    assert "lambda_" in out and "1/s" in out and "slope λ of the sliding surface" in out
    assert "g  " in out and "m/s²" in out
    for option in RUN_OPTIONS:
        assert option in out
