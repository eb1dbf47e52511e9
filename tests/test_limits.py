"""The stated limits are upper bounds that hold (docs/errors.md clause 9): the trace-size bound
against real .rrd files, and the limit refusing before anything is written."""

from __future__ import annotations

import json

import pytest

from flexbed.cli import main
from flexbed.limits import check_work, duration_note, trace_bytes_bound
from flexbed.runner import build, resolve


def _width(name: str) -> int:
    scenario, params = resolve(name)
    setup = build(scenario, params, 0)
    return sum(len(v) for v in setup.loop.channel_groups().values()) + 2


@pytest.mark.parametrize(("name", "duration"), [("joint.pd", 0.3), ("smc.fig3", 0.5),
                                                ("arm.p2p", 0.05)])  # fmt: skip
def test_the_trace_size_bound_holds_for_real_files(name, duration, tmp_path):
    """Measured on files the run writes (figures embedded): size ≤ bound, and the bound is not
    loose by more than the fixed part plus 3x per value."""
    out = tmp_path / "r"
    assert main(["run", name, "--duration", str(duration), "--out", str(out)]) == 0
    steps = json.loads((out / "run.json").read_text())["steps"]
    size = (out / "trace.rrd").stat().st_size
    bound = trace_bytes_bound(steps, _width(name))
    assert size <= bound, (size, bound)
    assert bound <= 2 * 2**20 + 3 * size


def test_the_limit_refuses_what_the_bound_exceeds_and_passes_what_fits(tmp_path, capsys):
    width = _width("joint.pd")
    bound_mb = trace_bytes_bound(3000, width) / 2**20
    argv = ["run", "joint.pd", "--duration", "0.3", "--out", str(tmp_path / "r")]
    assert main([*argv, "--max-trace-mb", f"{bound_mb * 0.99:.6f}"]) == 2
    assert "could reach" in capsys.readouterr().err and not (tmp_path / "r").exists()
    assert main([*argv, "--max-trace-mb", f"{bound_mb * 1.01:.6f}"]) == 0
    assert (tmp_path / "r" / "trace.rrd").stat().st_size <= bound_mb * 2**20


def test_step_count_rounding_and_its_note():
    assert check_work(0.00026, 1e-4) == 3 and check_work(0.00004, 1e-4) == 1
    assert duration_note(0.00026, 3, 1e-4).endswith("simulated 3 steps = 0.0003 s")
    assert duration_note(0.05, 500, 1e-4) is None  # 0.05 / 1e-4 = 499.99999999999994
    assert duration_note(None, 10, 1e-4) is None
