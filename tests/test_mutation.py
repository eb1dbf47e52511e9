"""Mutation check: a changed formula in a kernel fails a test (mutants in tests/mutants.py).

Each mutant is applied to a temporary copy of the package sources and the killing tests run
there in a fresh interpreter. ``test_mutation_score`` (slow) runs every mutant and reports the
score; ``test_a_seeded_kernel_edit_is_caught`` keeps a cheap one in the fast suite.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from mutants import KILLERS, MUTANTS, NEW_MUTANTS

ROOT = Path(__file__).resolve().parents[1]


def _copy(tmp: Path) -> Path:
    dst = tmp / "src"
    ignore = shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc", ".venv", "runs")
    names = ("hysteresis", "controllers", "flexbed", "mjcf", "tests", "tools", "pyproject.toml")
    for name in names:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dst / name, ignore=ignore)
        else:
            shutil.copy(src, dst / name)
    return dst


def killed(tmp: Path, name: str | None, killers=KILLERS) -> bool:
    """Apply mutant ``name`` to a copy under ``tmp`` and run ``killers``: True if one fails.

    ``name=None`` runs them on the unmutated copy (the control: it must be False, or a
    failure that has nothing to do with a mutant would count as killing every one)."""
    label = name or "control"
    src = _copy(tmp / label)
    if name is not None:
        _, rel, old, new = next(m for m in MUTANTS if m[0] == name)
        path = src / rel
        text = path.read_text()
        assert text.count(old) == 1, f"mutant {name}: the original text must occur once in {rel}"
        path.write_text(text.replace(old, new))
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(tmp / label / "numba"))
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
         "-m", "not slow", *killers],
        cwd=src, env=env, capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert proc.returncode in (0, 1), proc.stdout[-2000:] + proc.stderr[-2000:]
    return proc.returncode == 1


def survivors(tmp: Path, names) -> list[str]:
    """The mutants of ``names`` no killing test catches; each result is printed as it comes
    (``pytest -s`` shows the progress of a long run)."""
    out = []
    for name in names:
        caught = killed(tmp, name)
        print(f"{name}: {'killed' if caught else 'SURVIVED'}", flush=True)
        if not caught:
            out.append(name)
    return out


def test_every_mutant_applies_once():
    for name, rel, old, new in MUTANTS:
        assert (ROOT / rel).read_text().count(old) == 1, name
        assert old != new


def test_a_seeded_kernel_edit_is_caught(tmp_path):
    killers = ("tests/test_hysteresis_elementary.py",)
    assert not killed(tmp_path, None, killers)
    assert killed(tmp_path, "stop_sign", killers)


@pytest.mark.slow
@pytest.mark.skipif(
    os.environ.get("FLEXBED_MUTATION") != "new",
    reason="the new mutants' score: FLEXBED_MUTATION=new pytest -m slow tests/test_mutation.py",
)
def test_new_mutants_score(tmp_path):
    """Only the mutants of :data:`mutants.NEW_MUTANTS` (one per class of test added for issue
    23), with the control first."""
    assert not killed(tmp_path, None), "the killing tests fail on the unmutated sources"
    left = survivors(tmp_path, NEW_MUTANTS)
    print(f"new mutants: {len(NEW_MUTANTS) - len(left)}/{len(NEW_MUTANTS)} killed")
    assert not left, f"mutants not caught by any test: {left}"


@pytest.mark.slow
@pytest.mark.skipif(
    os.environ.get("FLEXBED_MUTATION") != "1",
    reason="the full mutation score takes minutes: FLEXBED_MUTATION=1 pytest -m slow "
    "tests/test_mutation.py",
)
def test_mutation_score(tmp_path):
    assert not killed(tmp_path, None), "the killing tests fail on the unmutated sources"
    left = survivors(tmp_path, [name for name, *_ in MUTANTS])
    score = 1 - len(left) / len(MUTANTS)
    print(f"mutation score {score:.0%} ({len(MUTANTS) - len(left)}/{len(MUTANTS)} killed)")
    assert not left, f"mutants not caught by any test: {left}"
