"""Recovery errors of ``flexbed identify`` for every law (the cases of tests/identify_cases.py).

    python tools/identify_recovery.py          # every law, exact and noisy output
    python tools/identify_recovery.py --eiv    # errors in the input: linear, cubic, hysteretic

Per law: the largest relative error on exact data, and on data with 2 % white output noise the
largest ``|estimate − truth| / σ`` over the parameters and seeds 1–3 (σ: reported standard error).

``--eiv``: white input noise as well (σ_u = 5e-3 rad, 1000 samples, 20 seeded replicates for
linear and cubic; 3e-4 rad, 2000 samples, 5 replicates for hysteretic), fitted with the input
taken as exact and on the latent input: per parameter the mean error/σ, the replicates' spread
over the mean σ, and the mean (error/σ)² (1 when σ is the Monte-Carlo spread). Results:
docs/identification.md, "Errors in the input". About 15 CPU-minutes (the hysteretic fits on the
raw input are the slow part).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from identify_cases import CASES

from flexbed.analysis.identify import Request, identify

NOISE, SEEDS = 0.02, (1, 2, 3)


EIV_CASES = {"linear": (5e-3, 1000, 20), "cubic": (5e-3, 1000, 20), "hysteretic": (3e-4, 2000, 5)}


def eiv(tmp: Path) -> None:
    for law, (sx, n, reps) in EIV_CASES.items():
        case = CASES[law]
        for mode in ("ignore", "auto"):
            errs, ses = [], []
            for seed in range(reps):
                d = case.data(n)
                rng = np.random.default_rng(100 + seed)
                d["y"] = d["y"] + NOISE * float(np.std(d["y"])) * rng.standard_normal(n)
                d["x"] = d["x"] + sx * rng.standard_normal(n)
                np.savez(tmp / "eiv.npz", **d)
                r = identify(Request(tmp / "eiv.npz", law, "x", "y", input_errors=mode))
                names = [p.name for p in r.problem.free]
                errs.append([r.fit.theta[i] - case.true[k] for i, k in enumerate(names)])
                ses.append(r.fit.stderr)
            E, S = np.array(errs), np.array(ses)
            what = "input as exact" if mode == "ignore" else "latent input"
            print(f"{law} (σ_u = {sx:g}, {n} samples, {reps} replicates), {what}:")
            for i, name in enumerate(names):
                print(f"  {name:<8} mean error/σ {np.mean(E[:, i] / S[:, i]):+7.2f}   spread/σ "
                      f"{np.std(E[:, i], ddof=1) / np.mean(S[:, i]):5.2f}")  # fmt: skip
            print(f"  mean (error/σ)² {np.mean((E / S) ** 2):.2f}", flush=True)


def main() -> None:
    if "--eiv" in sys.argv[1:]:
        with tempfile.TemporaryDirectory() as tmp:
            eiv(Path(tmp))
        return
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
