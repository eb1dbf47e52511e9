"""Convergence of the stop element's k_stick and of dt against two exact stick–slip references.

For the hysteresis cases (vts.hyst_nograv, vts.hyst_grav; VTS feedback, memoryless inverse,
5 s) this prints q∞ = q(5 s) and peak |x| of flexbed's plant for k_stick × dt, the control
period held at T = 10⁻⁴ (``control_period`` = T at every dt), and their errors against

* the *discrete-controller* reference (tests/stick_slip_reference.py: rigid stick, the
  scenario's own controller sampled at T) — the errors of the plant's stop element and step;
* the *continuous* reference (tests/continuous_vts_reference.py: rigid stick, the papers'
  continuous controller and observer) — those plus the control period's.

Results: docs/vts-claims.md.

Usage: python tools/stick_convergence.py   (about 1 CPU-minute with the compiled backend)
The "err" columns are against the discrete-controller reference, "cont" against the continuous.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from continuous_vts_reference import simulate_continuous
from stick_slip_reference import simulate

from flexbed.runner import evaluate
from flexbed.scenarios import get
from flexbed.scenarios.vts import make_controller

K_STICK = (1e5, 1e6, 1e7, 1e8)
DT = (1e-4, 5e-5, 2e-5, 1e-5)
T = 1e-4
DURATION = 5.0


def main() -> None:
    for name in ("vts.hyst_nograv", "vts.hyst_grav"):
        P = dataclasses.replace(get(name).defaults, duration=DURATION)
        ref = simulate(P, make_controller(P), DURATION)
        cont = simulate_continuous(P, DURATION, [DURATION])
        q_c, peak_c = float(cont.q[-1]), cont.peak_abs_x
        print(f"{name}: discrete-controller reference q∞ = {ref.q[-1]:.6f}, "
              f"peak |x| = {ref.peak_abs_x:.6f}; continuous q∞ = {q_c:.6f}, "
              f"peak |x| = {peak_c:.6f}")  # fmt: skip
        head = ("k_stick", "dt", "q∞", "err q∞", "peak|x|", "err peak", "cont q∞", "cont peak")
        print("{:>8} {:>7}  {:>10} {:>10}  {:>9} {:>10}  {:>10} {:>10}".format(*head))
        for ks in K_STICK:
            for dt in DT:
                sets = {"k_stick": repr(ks), "dt": repr(dt), "control_period": repr(T),
                        "backend": "compiled"}  # fmt: skip
                ev = evaluate(name, sets, duration=DURATION)
                if ev.status != "ok":
                    print(f"{ks:8.0e} {dt:7.0e}  {ev.status}: {ev.error}")
                    continue
                q, peak = ev.metrics["q_final"], ev.metrics["peak_abs_x"]
                print(
                    f"{ks:8.0e} {dt:7.0e}  {q:10.6f} {q - ref.q[-1]:+10.2e}  {peak:9.6f} "
                    f"{peak - ref.peak_abs_x:+10.2e}  {q - q_c:+10.2e} {peak - peak_c:+10.2e}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
