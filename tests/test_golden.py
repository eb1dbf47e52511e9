"""Every paper scenario against its golden data (tests/test_golden/<scenario>.npz), through the
same ``flexbed_regression`` fixture users get from flexbed's pytest plugin."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import flexbed
from flexbed.pytest_plugin import regression_tolerances
from flexbed.traces.golden import GROUPS, ROWS, RTOL, paper_scenarios

DATA = Path(__file__).resolve().parent / "test_golden"


def _check(flexbed_regression, name: str, **where) -> None:
    result = flexbed.run(name)
    flexbed_regression.check(result, groups=GROUPS, rows=ROWS, rtol=RTOL, **where)


@pytest.mark.parametrize("name", paper_scenarios())
def test_scenario_matches_golden(name, flexbed_regression):
    """A scenario without data fails too (pytest-regressions writes the file it lacked)."""
    _check(flexbed_regression, name, basename=name)


def test_golden_comparison_detects_a_change(tmp_path, flexbed_regression):
    """Golden data whose stored signal is nudged by 10 tolerances must fail on that signal."""
    name = "vts.nohyst_nograv"
    data = dict(np.load(DATA / f"{name}.npz"))
    key = "plant/sensors/link_angle"
    data[key] = data[key] + 10 * regression_tolerances(data, RTOL)[key]["atol"]
    np.savez_compressed(tmp_path / f"{name}.npz", **data)
    with pytest.raises(AssertionError, match="Values are not sufficiently close") as info:
        _check(flexbed_regression, name, fullpath=tmp_path / f"{name}.npz")
    text = str(info.value)
    assert key in text and "plant/sensors/motor_angle" not in text


def test_golden_data_sits_in_the_source_tree_not_in_the_package():
    import flexbed.traces.golden

    assert not hasattr(flexbed.traces.golden, "GOLDEN_DIR")
    assert DATA.is_dir() and not (Path(flexbed.__file__).parent / "test_golden").exists()


def test_regenerate_tool_refuses_outside_a_checkout_and_with_foreign_code(tmp_path):
    import shutil
    import subprocess
    import sys

    tool = Path(__file__).resolve().parents[1] / "tools" / "regenerate_golden.py"
    alone = tmp_path / "alone" / "tools"
    alone.mkdir(parents=True)
    shutil.copy(tool, alone)
    fake = tmp_path / "fake"
    (fake / "tools").mkdir(parents=True)
    (fake / "tests").mkdir()
    (fake / "pyproject.toml").write_text("")
    (fake / "tests" / "test_golden.py").write_text("")
    shutil.copy(tool, fake / "tools")
    for where, needle in ((alone, "not a flexbed source checkout"), (fake / "tools", "imported")):
        proc = subprocess.run(
            [sys.executable, str(where / "regenerate_golden.py")],
            capture_output=True, text=True, check=False,
        )  # fmt: skip
        assert proc.returncode == 2 and needle in proc.stderr, proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1
    assert not (fake / "tests" / "test_golden").exists()


def test_regenerate_tool_refuses_a_site_packages_flexbed_inside_the_checkout(tmp_path, monkeypatch):
    """CI's layout: a non-editable install in a venv inside the checkout is still not the
    checkout's code."""
    import importlib.util

    tool = Path(__file__).resolve().parents[1] / "tools" / "regenerate_golden.py"
    spec = importlib.util.spec_from_file_location("regenerate_golden", tool)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    (tmp_path / "tests").mkdir()
    (tmp_path / "pyproject.toml").write_text("")
    (tmp_path / "tests" / "test_golden.py").write_text("")
    monkeypatch.setattr(mod, "ROOT", tmp_path)
    monkeypatch.setattr(mod, "TEST", tmp_path / "tests" / "test_golden.py")
    site = tmp_path / ".venv" / "lib" / "python3" / "site-packages" / "flexbed" / "__init__.py"
    monkeypatch.setattr(flexbed, "__file__", str(site))
    assert "site-packages" in mod.refusal()
    monkeypatch.setattr(flexbed, "__file__", str(tmp_path / "flexbed" / "__init__.py"))
    assert mod.refusal() is None
