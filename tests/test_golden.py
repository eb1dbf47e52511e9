"""Every paper scenario against its golden trace and metrics (tests/golden/)."""

from __future__ import annotations

import pytest

from flexbed.golden import GOLDEN_DIR, compare_golden, paper_scenarios


@pytest.mark.parametrize("name", paper_scenarios())
def test_scenario_matches_golden(name):
    assert (GOLDEN_DIR / f"{name}.json").is_file(), (
        f"no golden data for {name}: run python tools/regenerate_golden.py {name}"
    )
    problems = compare_golden(name)
    assert not problems, "\n".join(problems)


def test_golden_comparison_detects_a_change(tmp_path):
    """A golden file whose stored signal is nudged by 10 tolerances must fail."""
    import json
    import shutil

    import numpy as np

    name = "vts.nohyst_nograv"
    for ext in ("json", "npz"):
        shutil.copy(GOLDEN_DIR / f"{name}.{ext}", tmp_path / f"{name}.{ext}")
    doc = json.loads((tmp_path / f"{name}.json").read_text())
    data = dict(np.load(tmp_path / f"{name}.npz"))
    key = "plant/sensors/link_angle"
    data[key] = data[key] + 10 * doc["tolerances"][key]
    np.savez_compressed(tmp_path / f"{name}.npz", **data)
    problems = compare_golden(name, tmp_path)
    assert any(key in p for p in problems)
