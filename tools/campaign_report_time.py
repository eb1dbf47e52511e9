"""Wall time of writing a finished campaign's report (figures and report.md), this checkout's
module against another git revision's, alternated in one process.

Usage: python tools/campaign_report_time.py CAMPAIGN_DIR [REV]
e.g.   flexbed campaign smc.fig3 --samples 1000 --workers 2 --out runs/mc
       python tools/campaign_report_time.py runs/mc main

The reports go to scratch directories; with REV, also checks that both report.md are the same.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from flexbed.studies import campaign_report
from flexbed.studies.campaign import CampaignSpec, rerun_command, success_criterion, summarize
from flexbed.studies.campaign_log import _read_log
from flexbed.studies.campaign_table import _scored


def _module_at(rev: str, tmp: Path):
    src = subprocess.run(
        ["git", "show", f"{rev}:flexbed/studies/campaign_report.py"],
        cwd=Path(__file__).resolve().parent, check=True, capture_output=True, text=True,
    ).stdout  # fmt: skip
    path = tmp / f"campaign_report_{rev.replace('/', '_')}.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[path.stem] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def main(argv: list[str]) -> int:
    out = Path(argv[0])
    stored = json.loads((out / "campaign.json").read_text())["spec"]
    stored["overrides"] = tuple(stored["overrides"].items())
    spec = CampaignSpec(**stored)
    done = _read_log(out / "results.jsonl")
    crit = success_criterion(spec.target())
    rows = [_scored(done[s.id], crit) for s in spec.plan() if s.id in done]
    counts = summarize(spec, rows, len(rows))
    import matplotlib.pyplot  # noqa: F401  (imported once, outside the timings)

    with tempfile.TemporaryDirectory() as tmp:
        modules = {"this checkout": campaign_report}
        if len(argv) > 1:
            modules[argv[1]] = _module_at(argv[1], Path(tmp))
        md = {}
        for repeat in range(2):
            for name, module in modules.items():
                target = Path(tmp) / f"{repeat}-{list(modules).index(name)}"
                target.mkdir()
                t0 = time.perf_counter()
                module.write_report(spec, rows, counts, target, rerun_command)
                print(f"{name}: report of {len(rows)} rows {time.perf_counter() - t0:.2f} s")
                md.setdefault(name, (target / "report.md").read_text())
        if len(md) > 1:
            print("report.md identical:", len(set(md.values())) == 1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
