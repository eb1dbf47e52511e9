"""examples/custom_controller as a separate project: its suite passes as committed, fails once
its controller's gain changes, and passes again after --force-regen (run on a copy, with the
copy's package first on the path)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "custom_controller"


def _suite(root: Path, *extra: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(root / "src")}
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-k", "stored", *extra],
        cwd=root, env=env, capture_output=True, text=True, check=False,
    )  # fmt: skip


@pytest.mark.slow  # four pytest processes, ~12 s of CPU
def test_example_suite_passes_and_fails_when_the_gain_changes(tmp_path):
    root = tmp_path / "custom_controller"
    shutil.copytree(EXAMPLE, root, ignore=shutil.ignore_patterns("__pycache__", "*.obtained*"))
    ok = _suite(root)
    assert ok.returncode == 0, ok.stdout[-2000:]
    assert "1 passed" in ok.stdout
    source = root / "src" / "custom_controller" / "pi_vts.py"
    text = source.read_text()
    assert "KI_OVER_KP = 4.0\n" in text
    source.write_text(text.replace("KI_OVER_KP = 4.0\n", "KI_OVER_KP = 4.4\n"))
    bad = _suite(root)
    assert bad.returncode == 1, bad.stdout[-2000:]
    assert "Values are not sufficiently close" in bad.stdout
    assert "controller/internals/z" in bad.stdout
    # accepting the change: --force-regen rewrites the data next to the test, then it passes
    data = root / "tests" / "test_controller" / "pi_vts_nohyst_grav.npz"
    before = data.read_bytes()
    assert _suite(root, "--force-regen").returncode == 1
    assert data.read_bytes() != before
    assert _suite(root).returncode == 0
