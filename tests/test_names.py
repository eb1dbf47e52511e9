"""One name per concept (``scenario``, ``out``) across the runner, the API, campaigns and
Gymnasium; the old names still work for one release and warn."""

from __future__ import annotations

import warnings

import pytest

import flexbed
from flexbed.runner import evaluate, run_scenario


def test_runner_takes_scenario_and_out_and_the_old_names_warn(tmp_path):
    r = run_scenario(scenario="joint.pd", duration=0.002, out=tmp_path / "a")
    assert r.out == tmp_path / "a" and r.status == "ok"
    with pytest.warns(DeprecationWarning, match=r"run_scenario\(out_dir=...\) is deprecated"):
        old = run_scenario("joint.pd", duration=0.002, out_dir=tmp_path / "b")
    with pytest.warns(DeprecationWarning, match=r"RunResult.out_dir is deprecated; use .out"):
        assert old.out_dir == tmp_path / "b"
    with pytest.warns(DeprecationWarning, match=r"evaluate\(name=...\)"):
        assert evaluate(name="joint.pd", duration=0.002).status == "ok"
    with pytest.raises(TypeError, match=r"both out_dir= \(deprecated\) and out="):
        run_scenario("joint.pd", out=tmp_path / "c", out_dir=tmp_path / "c")


def test_api_result_and_campaign_use_out(tmp_path):
    r = flexbed.run("joint.pd", duration=0.002, out=tmp_path / "r")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert r.out == tmp_path / "r"
    with pytest.warns(DeprecationWarning):
        assert r.out_dir == r.out
    from flexbed.studies.campaign import CampaignSpec, run_campaign

    spec = CampaignSpec("vts.hyst_grav", 1, duration=0.002)
    with pytest.warns(DeprecationWarning, match=r"run_campaign\(out_dir=...\)"):
        c = run_campaign(spec, out_dir=tmp_path / "c", limit=0, plots=False)
    assert c.out == tmp_path / "c"


def test_gym_env_takes_out_and_record_dir_warns(tmp_path):
    pytest.importorskip("gymnasium")
    from flexbed.gym_env import FlexbedEnv

    env = FlexbedEnv("joint.pd", out=tmp_path / "e")
    assert env.out == tmp_path / "e"
    with pytest.warns(DeprecationWarning, match=r"FlexbedEnv\(record_dir=...\)"):
        old = FlexbedEnv("joint.pd", record_dir=tmp_path / "f")
    with pytest.warns(DeprecationWarning):
        assert old.record_dir == tmp_path / "f"


def test_no_import_cycle_between_runner_and_plugins():
    """``flexbed.plugins`` and ``flexbed.resolve`` import nothing of the runner (checked on
    the source: module-level and function-level imports alike)."""
    import ast
    import inspect

    import flexbed.plugins
    import flexbed.resolve

    for module in (flexbed.plugins, flexbed.resolve):
        tree = ast.parse(inspect.getsource(module))
        imported = {
            n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module
        } | {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        assert not {m for m in imported if m.startswith(("flexbed.runner", "flexbed.api",
                                                         "flexbed.cli"))}, module.__name__
