"""Regenerate tests/golden/ for every paper scenario (or those named on the command line).

Usage: python tools/regenerate_golden.py [SCENARIO ...]
"""

from __future__ import annotations

import sys

from flexbed.golden import paper_scenarios, write_golden


def main(argv: list[str]) -> int:
    names = argv or paper_scenarios()
    for name in names:
        print(f"wrote {write_golden(name)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
