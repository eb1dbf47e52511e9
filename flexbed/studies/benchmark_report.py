"""leaderboard.md and the score plots of a benchmark's results (see :mod:`.benchmark`).

One table per question, best first:

1. **Which observer?** motor-side torsion observers by their RMS estimation error ‖x̂ − x‖,
   per sensing grade, without and with hysteresis (mean over the joint cases, payloads, seeds);
2. **Which controller?** every joint entry over all joint cases and grades: link error (RMS,
   RMS over the second half and its worst case over payload and seeds, final), settling, peak
   torsion, effort, chattering, failures; ranked by the worst-case second-half RMS;
3. **Under which sensing grade?** every joint entry's mean second-half RMS link error and its
   rank, per grade (an entry with failed runs in a grade ranks after those without);

then the arm, and one detail table per scenario × grade.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

__all__ = ["write_report"]

MRAD = 1e3


def _fmt(v: float | None, scale: float = 1.0, digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return f"{v * scale:.{digits}g}"


def _joint(results: dict[str, Any]) -> dict[str, Any]:
    return {s: g for s, g in results["scores"].items() if s.startswith("vts.")}


def _pool(
    results: dict[str, Any],
    entry: str,
    grade: str | None,
    hyst: bool | None,
    metric: str,
    stat: str = "mean",
) -> float | None:
    """Mean (or max, for ``worst``) of an entry's per-case ``stat`` over the joint cases."""
    vals = []
    for scenario, grades in _joint(results).items():
        if hyst is not None and ("hyst_" in scenario and "nohyst" not in scenario) != hyst:
            continue
        for g, ents in grades.items():
            if grade is not None and g != grade:
                continue
            m = ents.get(entry, {}).get(metric)
            if m and m.get(stat) is not None:
                vals.append(m[stat])
    if not vals:
        return None
    return max(vals) if stat == "worst" else math.fsum(vals) / len(vals)


def _failures(
    results: dict[str, Any], entry: str, grade: str | None = None
) -> tuple[int, int, int]:
    """``(runs, failed, saturated)`` of an entry over the joint cases (of one grade)."""
    runs = failed = sat = 0
    for grades in _joint(results).values():
        for g, ents in grades.items():
            if grade is not None and g != grade:
                continue
            a = ents.get(entry)
            if a:
                runs += a["runs"]
                failed += a["failed"]
                sat += a["saturated_runs"]
    return runs, failed, sat


def _key(v: float | None) -> float:
    return math.inf if v is None else v


def _table(head: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + [
        "| " + " | ".join(r) + " |" for r in rows
    ]


def _grades(results: dict[str, Any]) -> list[str]:
    """The suite's grades that hold joint results, in the suite's order."""
    present = {g for grades in _joint(results).values() for g in grades}
    return [g for g in results["grades"] if g in present]


def leaderboard(results: dict[str, Any]) -> str:
    grades = _grades(results)
    joint_entries = [e for e in results["entries"] if not e.startswith(("arm:", "robot:"))]
    observers = [e for e in joint_entries if results["entries"][e]["observer"]]
    lines = [
        f"# flexbed benchmark — suite {results['suite_version']}"
        f"{' (quick)' if results['quick'] else ''}",
        "",
        f"flexbed {results['versions']['flexbed']}; {results['duration']:g} s per run; "
        "runs: every scenario × grade × entry × payload × seed in results.json. "
        "Angles in mrad, torques in N m, times in s; mean over the cases, payloads and seeds "
        "unless marked worst (the largest over them). – : not defined (no estimate, never "
        "settled).",
        "",
        "Sensing grades: " + "; ".join(
            f"`{g}`: {d['description']}" for g, d in results["grades"].items()
        ) + ".",
        "",
        "## 1. Which observer? RMS torsion-estimation error ‖x̂ − x‖ [mrad]",
        "",
    ]  # fmt: skip
    head = ["observer (entry)"] + [f"{g} {h}" for g in grades for h in ("no hyst.", "hyst.")]
    rows = []
    for e in observers:
        vals = [_pool(results, e, g, h, "observer_rms") for g in grades for h in (False, True)]
        rows.append((_key(_pool(results, e, None, None, "observer_rms")), e, vals))
    rows.sort(key=lambda r: (r[0], r[1]))
    lines += _table(head, [[f"{results['entries'][e]['observer']} (`{e}`)"]
                           + [_fmt(v, MRAD) for v in vals] for _, e, vals in rows])  # fmt: skip
    lines += [
        "",
        "## 2. Which controller? All joint cases and grades",
        "",
        "Ranked by the worst case, over every case, payload and seed, of the RMS link error over "
        "the second half of the run (the regulation left after the initial 1 rad step).",
        "",
    ]
    head = [
        "entry", "RMS error [mrad]", "2nd-half RMS [mrad]", "worst 2nd-half RMS [mrad]",
        "final error [mrad]",
        "settling [s]", "peak torsion [mrad]", "effort [N m]", "chattering [N m]",
        "failed / saturated / runs",
    ]  # fmt: skip
    rows2 = []
    for e in joint_entries:
        runs, failed, sat = _failures(results, e)
        worst = _pool(results, e, None, None, "tail_rms_error", "worst")
        rows2.append((failed > 0, _key(worst), e, [
            f"`{e}`",
            _fmt(_pool(results, e, None, None, "rms_error"), MRAD),
            _fmt(_pool(results, e, None, None, "tail_rms_error"), MRAD),
            _fmt(worst, MRAD),
            _fmt(_pool(results, e, None, None, "final_error"), MRAD),
            _fmt(_pool(results, e, None, None, "settling_time")),
            _fmt(_pool(results, e, None, None, "peak_torsion"), MRAD),
            _fmt(_pool(results, e, None, None, "effort")),
            _fmt(_pool(results, e, None, None, "chattering")),
            f"{failed} / {sat} / {runs}",
        ]))  # fmt: skip
    rows2.sort(key=lambda r: (r[0], r[1], r[2]))
    lines += _table(head, [r[3] for r in rows2])
    lines += [
        "",
        "## 3. Under which sensing grade? Mean 2nd-half RMS link error [mrad] (rank in grade)",
        "",
        "The mean is over the runs that did not fail; an entry with failed runs in a grade "
        "ranks after those without.",
        "",
    ]
    # an entry with a failed run in a grade ranks after those without (its mean is over the
    # runs that did not fail only)
    per = {g: sorted(joint_entries, key=lambda e, g=g: (_failures(results, e, g)[1] > 0,
           _key(_pool(results, e, g, None, "tail_rms_error")), e)) for g in grades}  # fmt: skip
    order = per[grades[-1]]

    def cell(e: str, g: str) -> str:
        v = _pool(results, e, g, None, "tail_rms_error")
        runs, failed, _ = _failures(results, e, g)
        rank = f"{per[g].index(e) + 1}" + (f"; {failed} of {runs} failed" if failed else "")
        return f"{_fmt(v, MRAD)} ({rank})" if v is not None else "–"

    lines += _table(["entry", *grades], [[f"`{e}`"] + [cell(e, g) for g in grades] for e in order])
    lines += ["", "## The 2-joint arm (ideal sensing)", ""]
    lines += _detail(results, "arm.regulate", "ideal")
    for g in results["scores"].get("robot.posture", {}):
        lines += ["", f"## The 3-joint robot (robot.posture on mjcf/arm3), {g}", ""]
        lines += _detail(results, "robot.posture", g)
    lines += ["", "## Every case", ""]
    for scenario, gs in _joint(results).items():
        for g in gs:
            lines += [f"### {scenario}, {g}", "", *_detail(results, scenario, g), ""]
    return "\n".join(lines) + "\n"


def _detail(results: dict[str, Any], scenario: str, grade: str) -> list[str]:
    ents = results["scores"].get(scenario, {}).get(grade, {})
    if not ents:
        return ["(not in this suite)"]

    def get(a, m, stat="mean"):
        v = a.get(m)
        return v.get(stat) if v else None

    def rank(kv):
        return (kv[1]["failed"] > 0, _key(get(kv[1], "tail_rms_error", "worst")), kv[0])

    rows = sorted(ents.items(), key=rank)
    head = [
        "entry", "RMS error [mrad]", "2nd-half RMS [mrad]", "worst 2nd-half [mrad]",
        "final [mrad]", "settling [s]", "peak torsion [mrad]", "effort [N m]",
        "chattering [N m]", "x̂ error RMS [mrad]", "failed / runs",
    ]  # fmt: skip
    return _table(head, [[
        f"`{e}`", _fmt(get(a, "rms_error"), MRAD), _fmt(get(a, "tail_rms_error"), MRAD),
        _fmt(get(a, "tail_rms_error", "worst"), MRAD),
        _fmt(get(a, "final_error"), MRAD), _fmt(get(a, "settling_time")),
        _fmt(get(a, "peak_torsion"), MRAD), _fmt(get(a, "effort")), _fmt(get(a, "chattering")),
        _fmt(get(a, "observer_rms"), MRAD) if results["entries"][e]["observer"] else "–",
        f"{a['failed']} / {a['runs']}",
    ] for e, a in rows])  # fmt: skip


def plot(results: dict[str, Any], out: Path) -> list[Path]:
    """score_vs_grade.png (mean 2nd-half RMS link error and RMS observer error per grade) and
    score_vs_payload.png (2nd-half RMS link error against H in the ideal grade)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grades = _grades(results)
    entries = [e for e in results["entries"] if not e.startswith("arm:")]
    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    for e in entries:
        ys = [_pool(results, e, g, None, "tail_rms_error") for g in grades]
        axes[0].plot(grades, [math.nan if y is None else y * MRAD for y in ys], "o-", label=e)
        if results["entries"][e]["observer"]:
            ys = [_pool(results, e, g, None, "observer_rms") for g in grades]
            axes[1].plot(grades, [math.nan if y is None else y * MRAD for y in ys], "o-", label=e)
    axes[0].set(yscale="log", ylabel="mean 2nd-half RMS link error [mrad]", title="controllers")
    axes[1].set(yscale="log", ylabel="mean RMS torsion estimate error [mrad]", title="observers")
    for ax in axes:
        ax.set_xlabel("sensing grade")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    paths = [out / "score_vs_grade.png"]
    _save(fig, paths[0])
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 5))
    for e in entries:
        by_h: dict[float, list[float]] = {}
        for r in results["runs"]:
            if r["entry"] == e and r["grade"] == grades[0] and r["status"] == "ok" and "H" in r:
                by_h.setdefault(r["H"], []).append(r["metrics"]["tail_rms_error"])
        if by_h:
            hs = sorted(by_h)
            ax.plot(hs, [MRAD * math.fsum(by_h[h]) / len(by_h[h]) for h in hs], "o-", label=e)
    ax.set(xlabel="link inertia H [kg m²]", ylabel="mean 2nd-half RMS link error [mrad]",
           yscale="log",
           title=f"payload, {grades[0]} sensing (mean over the joint cases)")  # fmt: skip
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    paths.append(out / "score_vs_payload.png")
    _save(fig, paths[1])
    plt.close(fig)
    return paths


def _save(fig: Any, path: Path) -> None:
    """``fig`` as a PNG in ``path``, atomically (a reader never sees a partial figure)."""
    import io

    from flexbed.traces.rundir import write_atomic

    buf = io.BytesIO()
    fig.savefig(buf, dpi=110, format="png")
    write_atomic(path, buf.getvalue())


def write_report(results: dict[str, Any], out: Path) -> list[Path]:
    """leaderboard.md and the two figures, each written atomically."""
    from flexbed.traces.rundir import write_atomic

    path = out / "leaderboard.md"
    write_atomic(path, leaderboard(results).encode())
    return [path, *plot(results, out)]
