"""Samples per second of a campaign with 1 and 2 workers, measured back to back.

Usage: python tools/campaign_rates.py SCENARIO SAMPLES [KEY=VALUE ...]
e.g.   python tools/campaign_rates.py smc.fig3 100
       python tools/campaign_rates.py vts.hyst_grav 20 backend=compiled

Also checks that both worker counts produced the same results table.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from flexbed.overrides import parse_assignments
from flexbed.studies.campaign import CampaignSpec, run_campaign


def main(argv: list[str]) -> int:
    name, samples = argv[0], int(argv[1])
    overrides = tuple(parse_assignments(argv[2:]).items())
    spec = CampaignSpec(name, samples, overrides=overrides)
    tables, rates = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (1, 2):
            out = Path(tmp) / f"w{workers}"
            t0 = time.perf_counter()
            result = run_campaign(spec, out, workers=workers, plots=False)
            elapsed = time.perf_counter() - t0
            rates[workers] = len(result.rows) / elapsed
            tables.append((out / "results.csv").read_text())
            print(f"{workers} worker(s): {len(result.rows)} samples in {elapsed:.1f} s "
                  f"= {rates[workers]:.2f} samples/s")  # fmt: skip
    print(
        f"ratio 2/1 workers: {rates[2] / rates[1]:.2f}; identical tables: {tables[0] == tables[1]}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
