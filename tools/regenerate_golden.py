"""Regenerate flexbed's golden data (tests/test_golden/) from a source checkout.

Usage: python tools/regenerate_golden.py [SCENARIO ...]   (default: every paper scenario)

Runs ``pytest tests/test_golden.py --regen-all`` in this checkout (pytest-regressions rewrites
the data next to the test), then the same tests again without it to confirm they pass. The data
belong to the source tree: this refuses to run outside a checkout, or when ``flexbed`` is
imported from somewhere else (a non-editable install), whose code is not the checkout's.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TEST = ROOT / "tests" / "test_golden.py"


def refusal() -> str | None:
    """Why this cannot regenerate here (None when it can)."""
    if not (ROOT / "pyproject.toml").is_file() or not TEST.is_file():
        return f"{ROOT} is not a flexbed source checkout (no pyproject.toml and {TEST.name})"
    try:
        import flexbed
    except ImportError:
        return "flexbed is not importable: run pip install -e . in the checkout first"
    src = Path(flexbed.__file__).resolve()
    if src != ROOT / "flexbed" / "__init__.py":  # e.g. site-packages, even of a venv in ROOT
        return (
            f"flexbed is imported from {src.parent}, not from this checkout {ROOT}: the data "
            "would describe other code; pip install -e . here (or set PYTHONPATH="
            + str(ROOT)
            + ") and rerun"
        )
    return None


def main(argv: list[str]) -> int:
    why = refusal()
    if why:
        print(f"regenerate_golden: refusing: {why}", file=sys.stderr)
        return 2
    names = f" and ({' or '.join(f'[{n}]' for n in argv)})" if argv else ""
    base = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(TEST)]
    regen = subprocess.run(
        [*base, "-k", f"matches_golden{names}", "--regen-all"], cwd=ROOT, check=False
    )
    if regen.returncode != 0:
        return regen.returncode
    check = subprocess.run(base, cwd=ROOT, check=False)
    if check.returncode == 0:
        print(f"regenerated {TEST.parent / 'test_golden'}; review with git diff and commit")
    return check.returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
