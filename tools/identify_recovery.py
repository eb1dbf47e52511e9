"""Recovery errors of ``flexbed identify`` for every law (the cases of tests/identify_cases.py).

    python tools/identify_recovery.py

Per law: the largest relative error on exact data, and on data with 2 % white output noise the
largest ``|estimate − truth| / σ`` over the parameters and seeds 1–3 (σ: reported standard error).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from identify_cases import CASES

from flexbed.analysis.identify import Request, identify

NOISE, SEEDS = 0.02, (1, 2, 3)


def main() -> None:
    print(f"{'law':<20} {'exact max rel err':>18} {'noisy max |err|/σ':>18}  method")
    with tempfile.TemporaryDirectory() as tmp:
        for law, case in CASES.items():
            path = case.write(Path(tmp) / f"{law}.npz")
            res = identify(Request(path, law, "x", "y", fix=dict(case.fix)))
            exact = max(abs(res.values[k] - v) / abs(v) for k, v in case.true.items())
            worst = 0.0
            for seed in SEEDS:
                noisy = case.write(Path(tmp) / f"{law}-{seed}.npz", NOISE, seed)
                r = identify(Request(noisy, law, "x", "y", fix=dict(case.fix)))
                for i, p in enumerate(r.problem.free):
                    worst = max(worst, abs(r.fit.theta[i] - case.true[p.name]) / r.fit.stderr[i])
            method = res.fit.method.split(" (")[0]
            print(f"{law:<20} {exact:18.2e} {worst:18.2f}  {method}")


if __name__ == "__main__":
    main()
