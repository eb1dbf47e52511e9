"""flexbed's VTS runs against the continuous-time reference (tests/continuous_vts_reference.py:
continuous controller and observer, rigid stick, scipy solve_ivp with events).

For each of the four Table I cases (VTS feedback, memoryless inverse, 5 s) this prints the
reference's q(2 s), q∞ = q(5 s) and peak |x|, and the errors (flexbed − continuous) of flexbed
runs that separate the causes: the default (dt = T = 10⁻⁴, k_stick = 10⁷), a finer physics step
with the control period held (dt = 10⁻⁵, T = 10⁻⁴), control at every fine step (dt = T = 10⁻⁵),
and a stiffer stick (k_stick = 10⁸) at dt = T = 10⁻⁴ and 10⁻⁵; for the hysteresis cases also
the continuous limit, k_stick = 10⁹ at dt = 10⁻⁶ with the control period held at T = 10⁻⁴ and
with T = dt = 10⁻⁶ (``control_period``; one row kept every 10⁻⁴ s and 10⁻⁵ s, ``record_period``,
a whole number of control periods: the peak of x, a smooth maximum, is then short by
≤ ½·max|ẍ|·(T_r/2)², < 1.5·10⁻⁵ and < 2·10⁻⁷, max|ẍ| = 1.2·10⁴ rad/s²). Results:
docs/vts-claims.md.

Usage: python tools/vts_continuous_check.py   (a few CPU-minutes with the compiled backend)
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from continuous_vts_reference import simulate_continuous

from flexbed.runner import evaluate
from flexbed.scenarios import get

CASES = ("vts.nohyst_nograv", "vts.hyst_nograv", "vts.nohyst_grav", "vts.hyst_grav")
RUNS = {
    "default dt=T=1e-4": {},
    "dt=1e-5, T=1e-4": {"dt": "1e-05", "control_every": "10"},
    "dt=T=1e-5": {"dt": "1e-05", "control_every": "1"},
    "k_stick=1e8, dt=T=1e-4": {"k_stick": "1e8"},
    "k_stick=1e8, dt=T=1e-5": {"k_stick": "1e8", "dt": "1e-05", "control_every": "1"},
    "k_stick=1e9, dt=1e-6, T=1e-4": {"k_stick": "1e9", "dt": "1e-06",
                                     "control_period": "1e-4", "record_period": "1e-4"},
    "k_stick=1e9, dt=T=1e-6": {"k_stick": "1e9", "dt": "1e-06", "control_period": "1e-6",
                               "record_period": "1e-5"},
}  # fmt: skip


def main() -> None:
    for name in CASES:
        P = get(name).defaults
        ref = simulate_continuous(P, P.duration, [2.0, P.duration])
        print(
            f"{name}: continuous q(2 s) = {ref.q[0]:.6f}, q∞ = {ref.q[1]:.6f}, "
            f"peak |x| = {ref.peak_abs_x:.6f} ({ref.sticks} sticks)"
        )
        for label, sets in RUNS.items():
            if "k_stick" in sets and P.law != "hysteretic":
                continue
            ev = evaluate(name, {**sets, "backend": "compiled"})
            if ev.status != "ok":
                print(f"  {label:<24} {ev.status}: {ev.error}")
                continue
            dq = ev.metrics["q_final"] - ref.q[1]
            dp = ev.metrics["peak_abs_x"] - ref.peak_abs_x
            print(f"  {label:<24} err q∞ {dq:+.2e}   err peak |x| {dp:+.2e}", flush=True)


if __name__ == "__main__":
    main()
