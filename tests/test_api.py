"""The Python API (flexbed.run / scenarios / params): its doctests, and equality with
``flexbed run`` for the same arguments."""

from __future__ import annotations

import doctest
import json

import numpy as np
import pytest

import flexbed
import flexbed.api
from flexbed.cli import main
from flexbed.errors import OverrideError
from flexbed.plugins import PluginError
from flexbed.traces.trace import POSE_GROUP, TIME_ENTITY, read_trace


def test_doctests_run():
    result = doctest.testmod(flexbed.api)
    assert result.attempted >= 8 and result.failed == 0


def test_scenarios_and_params_match_the_registry():
    from flexbed import scenarios as registry

    assert flexbed.scenarios() == registry.names()
    assert flexbed.params("vts.hyst_grav") is registry.get("vts.hyst_grav").defaults


@pytest.mark.parametrize("controller", [None, "plugin_controllers:pd"])
def test_run_equals_the_command_line(controller, tmp_path, monkeypatch):
    """Same scenario, overrides, duration, seed (and plug-in): the CLI's metrics.json and every
    channel of its trace equal the API result bit for bit; out=None writes nothing."""
    extra = ["--controller", controller] if controller else []
    argv = ["run", "joint.pd", "--set", "kp=5000", "--set", "H=0.7", "--duration", "0.1",
            "--seed", "3", "--out", str(tmp_path / "cli"), *extra]  # fmt: skip
    assert main(argv) == 0
    monkeypatch.chdir(tmp_path / "cli")
    before = sorted(p.name for p in (tmp_path / "cli").iterdir())
    r = flexbed.run("joint.pd", {"kp": 5000, "H": "0.7"}, controller, duration=0.1, seed=3)
    assert sorted(p.name for p in (tmp_path / "cli").iterdir()) == before  # no files
    assert r.ok and r.out is None and r.controller_plugin == controller
    assert r.metrics == json.loads((tmp_path / "cli/metrics.json").read_text())
    run_json = json.loads((tmp_path / "cli/run.json").read_text())
    assert r.parameters == run_json["parameters"]
    _, groups = read_trace(tmp_path / "cli/trace.rrd")
    np.testing.assert_array_equal(r.time, groups[TIME_ENTITY][3][:, 0])
    n = 0
    for g, (names, _, _, values) in groups.items():
        if g in (TIME_ENTITY, POSE_GROUP):
            continue
        for j, name in enumerate(names):
            np.testing.assert_array_equal(r[f"{g}/{name}"], values[:, j], err_msg=f"{g}/{name}")
            n += 1
    assert n == len(r.signals)


def test_run_with_out_writes_the_run_directory(tmp_path):
    r = flexbed.run("arm.regulate", duration=0.02, out=tmp_path / "r")
    assert r.out == tmp_path / "r"
    assert {"run.json", "metrics.json", "trace.rrd"} <= {p.name for p in r.out.iterdir()}
    assert r.metrics == json.loads((r.out / "metrics.json").read_text())
    in_memory = flexbed.run("arm.regulate", duration=0.02)
    assert r.parameters == in_memory.parameters  # the same Python values either way
    assert r.metrics == in_memory.metrics


@pytest.mark.parametrize("out", [False, True])
def test_a_diverging_run_reports_its_status_and_the_rows_it_made(out, tmp_path):
    r = flexbed.run("joint.pd", {"dt": 0.01, "integrator": "euler"}, duration=0.5,
                    out=tmp_path / "d" if out else None)  # fmt: skip
    assert r.status == "diverged" and "diverged" in r.error
    assert 1 < len(r.time) < 50 and len(r["link_angle"]) == len(r.time)
    if out:
        assert json.loads((tmp_path / "d/run.json").read_text())["status"] == "diverged"


def test_bad_input_raises_and_writes_nothing(tmp_path):
    with pytest.raises(OverrideError, match="unknown parameter 'nope'"):
        flexbed.run("joint.pd", {"nope": 1}, out=tmp_path / "x")
    with pytest.raises(PluginError, match="not importable by name"):
        flexbed.run("joint.pd", controller=lambda p, i: None, out=tmp_path / "x")
    assert not (tmp_path / "x").exists()


def test_a_module_level_factory_is_recorded_by_its_import_path():
    import plugin_controllers

    r = flexbed.run("joint.pd", controller=plugin_controllers.pd, duration=0.01)
    assert r.controller_plugin == "plugin_controllers:pd"


def test_signals_lookup_and_pandas():
    r = flexbed.run("joint.pd", duration=0.01)
    with pytest.raises(KeyError, match="ambiguous"):
        r["torsion"]  # a sensor, a joint coordinate and a joint torque
    pd = pytest.importorskip("pandas")
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == list(r.signals)
    np.testing.assert_array_equal(df.index.to_numpy(), r.time)
