"""Print the measured final values of the four VTS scenarios for each torsion feedback source.

Usage: python tools/vts_claims_table.py   (the table in docs/vts-claims.md)
"""

from __future__ import annotations

from flexbed.runner import evaluate

CASES = ("vts.nohyst_nograv", "vts.hyst_nograv", "vts.nohyst_grav", "vts.hyst_grav")
KEYS = ("q_final", "theta_final", "x_final", "x_hat_final", "peak_abs_x", "settling_time_q")


def fmt(v):
    return "never" if v is None else f"{v:.4g}"


def main() -> None:
    print("| scenario | feedback | inverse | " + " | ".join(KEYS) + " |")
    print("|" + "---|" * (3 + len(KEYS)))
    for case in CASES:
        for fb in ("none", "vts", "encoder"):
            inverses = (
                ("memoryless", "hysteretic")
                if ("hyst_" in case and fb == "vts")
                else ("memoryless",)
            )
            for inv in inverses:
                ev = evaluate(case, {"torsion_feedback": fb, "inverse": inv})
                row = " | ".join(fmt(ev.metrics[k]) for k in KEYS)
                print(f"| {case} | {fb} | {inv} | {row} |")


if __name__ == "__main__":
    main()
