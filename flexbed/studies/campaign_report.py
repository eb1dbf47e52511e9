"""The report of a finished campaign: what came out, against what was drawn, and how to rerun
the worst cases.

Columns of the result rows are split in two:

* **drawn inputs** – the numeric overrides of a sample (``H``, ``payload_mass``) and the
  metrics that only report a drawn value (``actual_*``);
* **outcomes** – every other metric, plus ``success`` (the campaign's success criterion).

Columns that are the same in every sample say nothing about this campaign and are left out.
Writes ``histograms.png`` (one histogram per outcome over the random samples, its unit on the
axis, the corners as numbered markers listed once in a legend), ``sensitivity.png`` (each
outcome–input pair ranked by Spearman's rank correlation, the strongest first, and scatter
panels of the strongest pairs with the worst samples circled in red) and ``report.md`` (success
rate, outcome table, sensitivity ranking, the worst cases with the ``flexbed run`` command that
reproduces each). Outcomes whose spread is floating-point round-off get no panel.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flexbed.glossary import HIGHER_IS_BETTER, metric, parameter
from flexbed.traces.figures import figure

__all__ = [
    "Columns",
    "rank_correlation",
    "round_off",
    "sensitivity_pairs",
    "split_columns",
    "worst_cases",
    "write_report",
]

Row = dict[str, Any]
DRAWN_METRIC_PREFIX = "actual_"
#: Worst cases listed in the report (failures first, then the worst of each outcome).
MAX_WORST = 8


def _num(v: Any) -> float | None:
    if isinstance(v, bool):
        return float(v)
    if isinstance(v, (int, float)) and math.isfinite(v):
        return float(v)
    if isinstance(v, str):
        try:
            x = float(v)
        except ValueError:
            return None
        return x if math.isfinite(x) else None
    return None


@dataclass(frozen=True)
class Columns:
    """``inputs[name]`` and ``outcomes[name]``: one value per row (None: undefined)."""

    inputs: dict[str, list[float | None]]
    outcomes: dict[str, list[float | None]]


def split_columns(rows: Sequence[Row]) -> Columns:
    """Drawn inputs and outcomes of ``rows`` (see the module doc); constant columns dropped."""
    inputs: dict[str, list[float | None]] = {}
    outcomes: dict[str, list[float | None]] = {}
    keys = dict.fromkeys(k for r in rows for k in r["overrides"])
    for k in keys:
        inputs[k] = [_num(r["overrides"].get(k)) for r in rows]
    for m in dict.fromkeys(m for r in rows for m in r["metrics"]):
        col = [_num(r["metrics"].get(m)) for r in rows]
        (inputs if m.startswith(DRAWN_METRIC_PREFIX) else outcomes)[m] = col
    outcomes["success"] = [float(bool(r.get("success"))) for r in rows]

    ok = [r["status"] == "ok" for r in rows]

    def varies(col: list[float | None], among_ok: bool) -> bool:
        """Inputs: defined values differ; outcomes: values of the runs that ended ok differ
        (undefined there, e.g. never settled, counts as a value)."""
        if among_ok:
            return len({v for v, k in zip(col, ok, strict=True) if k}) > 1
        return len({v for v in col if v is not None}) > 1

    kept: dict[str, list[float | None]] = {}
    for k, c in inputs.items():  # an input tied to another (m_s = m_r) is listed once
        if varies(c, False) and c not in kept.values():
            kept[k] = c
    return Columns(kept, {k: c for k, c in outcomes.items() if varies(c, k != "success")})


def unit_of(name: str) -> str:
    term = metric(name) or parameter(name)
    if name == "success":
        return "1 = success"
    return term.unit if term is not None and term.unit else "1"


def label(name: str) -> str:
    return f"{name} [{unit_of(name)}]"


def _badness(name: str, value: float | None) -> float:
    """Larger is worse: undefined (never settled) worst, then by the outcome's direction."""
    if value is None:
        return math.inf
    if name == "success" or name in HIGHER_IS_BETTER:
        return -value
    return abs(value)


def worst_cases(rows: Sequence[Row], cols: Columns) -> list[tuple[Row, str]]:
    """Up to :data:`MAX_WORST` ``(row, why)``: unsuccessful samples first, then for each
    outcome the sample where it is worst (largest |value|, undefined counts as worst)."""
    out: list[tuple[Row, str]] = []
    seen: set[int] = set()
    for r in rows:
        if not r.get("success") and r["sample"] not in seen:
            why = r["status"] if r["status"] != "ok" else "success criterion not met"
            out.append((r, why + (f": {r['error']}" if r.get("error") else "")))
            seen.add(r["sample"])
    for name, col in cols.outcomes.items():
        if name == "success":
            continue
        ok = [(r, v) for r, v in zip(rows, col, strict=True) if r["status"] == "ok"]
        if not ok:
            continue
        r, v = max(ok, key=lambda t: (_badness(name, t[1]), -t[0]["sample"]))
        if r["sample"] not in seen:
            unit = unit_of(name)
            shown = "undefined" if v is None else f"{v:.4g}" + (f" {unit}" if unit != "1" else "")
            out.append((r, f"worst {name} = {shown}"))
            seen.add(r["sample"])
    return out[:MAX_WORST]


#: A spread below this fraction of the magnitude is floating-point round-off, not an outcome.
ROUND_OFF = 1e-9
#: Below this spread an outcome in flexbed's units (rad, N·m, s, of order 1e-3 … 1e4) is
#: round-off of a zero (e.g. a chattering RMS of 1e-13 N·m); an assumed, not measured, floor.
ROUND_OFF_ABS = 1e-10


def round_off(col: Sequence[float | None]) -> bool:
    """Whether the defined values of ``col`` differ only by round-off: max − min at most
    :data:`ROUND_OFF` times max |value|, or at most :data:`ROUND_OFF_ABS`."""
    v = np.array([x for x in col if x is not None], dtype=float)
    if len(v) < 2:
        return False
    return float(np.ptp(v)) <= max(ROUND_OFF * float(np.max(np.abs(v))), ROUND_OFF_ABS)


def shown_outcomes(cols: Columns) -> list[str]:
    """The outcomes worth a panel: not ``success``, not constant up to round-off."""
    return [n for n, c in cols.outcomes.items() if n != "success" and not round_off(c)]


def _corner_markers(rows: Sequence[Row]) -> dict[str, tuple[str, str]]:
    markers = "v^<>sDph*P"
    names = [r["name"] for r in rows if r["kind"] == "corner"]
    colors = ("tab:red", "tab:purple", "tab:brown", "tab:olive", "tab:cyan")
    return {n: (markers[i % len(markers)], colors[i % len(colors)]) for i, n in enumerate(names)}


def plot_outcomes(rows: Sequence[Row], cols: Columns, path: Path, title: str) -> Path | None:
    """One histogram per outcome over the random samples (outcomes whose spread is round-off
    left out); corners as markers on the axis."""
    names = shown_outcomes(cols) or (["success"] if "success" in cols.outcomes else [])
    if not names:
        return None
    marks = _corner_markers(rows)
    ncols = min(3, len(names))
    nrows = math.ceil(len(names) / ncols)
    width, height = 4.2 * ncols, 2.9 * nrows + 0.8
    with figure(path, (width, height), title, layout=None) as fig:
        # fixed margins (inches) for the titles, axis labels and the corner legend
        fig.subplots_adjust(left=0.75 / width, right=1 - 0.2 / width, bottom=1.0 / height,
                            top=1 - 0.6 / height, wspace=0.35, hspace=0.55)  # fmt: skip
        axes = fig.subplots(nrows, ncols, squeeze=False)
        for ax, name in zip(axes.flat, names, strict=False):
            col = cols.outcomes[name]
            rnd = [v for r, v in zip(rows, col, strict=True) if r["kind"] == "random"]
            finite = [v for v in rnd if v is not None]
            if finite:
                ax.hist(finite, bins=min(30, max(5, len(finite) // 5)), color="tab:blue",
                        alpha=0.75, histtype="stepfilled")  # one polygon, not a patch per bin
            undefined = len(rnd) - len(finite)
            for r, v in zip(rows, col, strict=True):
                if r["kind"] == "corner" and v is not None:
                    m, c = marks[r["name"]]
                    ax.plot([v], [0], m, color=c, ms=8, clip_on=False, zorder=4,
                            label=r["name"])  # fmt: skip
            ax.set_xlabel(label(name))
            ax.set_ylabel("random samples")
            ax.locator_params(axis="x", nbins=4)  # tick labels that never run together
            ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 4), useOffset=True)
            if undefined:
                ax.set_title(f"{undefined} undefined (e.g. never settled)", fontsize=9)
        for ax in list(axes.flat)[len(names) :]:
            ax.set_visible(False)
        if marks:
            handles = [
                axes.flat[0].plot([], [], m, color=c, ms=8, ls="")[0] for m, c in marks.values()
            ]
            fig.legend(handles, list(marks), loc="lower center", ncols=min(8, len(marks)),
                       title="corners")  # fmt: skip
    return path


def rank_correlation(x: Sequence[float | None], y: Sequence[float | None]) -> float | None:
    """Spearman's rank correlation of the pairs where both are defined (ties get their mean
    rank); None with fewer than 3 pairs or a constant side."""
    pairs = [(a, b) for a, b in zip(x, y, strict=True) if a is not None and b is not None]
    if len(pairs) < 3:
        return None
    a, b = (_ranks(np.array(c, dtype=float)) for c in zip(*pairs, strict=True))
    if np.ptp(a) == 0 or np.ptp(b) == 0:
        return None
    return float(np.corrcoef(a, b)[0, 1])


def _ranks(v: np.ndarray) -> np.ndarray:
    """0-based ranks of ``v``, ties sharing their mean rank ``(first + last) / 2``
    (O(n log n): one sort, no pass per distinct value)."""
    order = np.argsort(v, kind="stable")
    s = v[order]
    starts = np.flatnonzero(np.r_[True, s[1:] != s[:-1]])  # first index of each run of ties
    ends = np.r_[starts[1:], len(s)] - 1
    r = np.empty(len(v))
    r[order] = np.repeat((starts + ends) / 2.0, ends - starts + 1)
    return r


def sensitivity_pairs(cols: Columns) -> list[tuple[str, str, float]]:
    """``(input, outcome, ρ)`` for every drawn input and shown outcome, strongest |ρ| first
    (Spearman's ρ over the samples where both are defined; a column defined everywhere is
    ranked once)."""
    arrays = {n: _array(c) for n, c in (*cols.inputs.items(), *cols.outcomes.items())}
    whole = {n: _ranks(a) for n, a in arrays.items() if not np.isnan(a).any()}
    out = []
    for outcome in shown_outcomes(cols):
        for inp in cols.inputs:
            if inp in whole and outcome in whole:
                a, b = whole[inp], whole[outcome]
                rho = None if len(a) < 3 or np.ptp(a) == 0 or np.ptp(b) == 0 else float(
                    np.corrcoef(a, b)[0, 1]
                )  # fmt: skip
            else:
                rho = rank_correlation(cols.inputs[inp], cols.outcomes[outcome])
            if rho is not None:
                out.append((inp, outcome, rho))
    return sorted(out, key=lambda t: (-abs(t[2]), t[0], t[1]))


def _array(col: Sequence[float | None]) -> np.ndarray:
    return np.array([np.nan if v is None else v for v in col], dtype=float)


#: Sensitivity: bars for this many strongest pairs, scatter panels for the first few.
MAX_BARS, MAX_SCATTER = 12, 6


def plot_sensitivity(
    rows: Sequence[Row],
    cols: Columns,
    worst: Sequence[tuple[Row, str]],
    path: Path,
    title: str,
    pairs: Sequence[tuple[str, str, float]] | None = None,
) -> Path | None:
    """The strongest input–outcome pairs first: a bar per pair (Spearman's ρ, the
    :data:`MAX_BARS` strongest) and a scatter of the :data:`MAX_SCATTER` strongest, the
    worst cases circled; ``pairs``: :func:`sensitivity_pairs` if already computed."""
    pairs = sensitivity_pairs(cols) if pairs is None else pairs
    if not pairs:
        return None
    worst_ids = {r["sample"] for r, _ in worst}
    ok = np.array([bool(r.get("success")) for r in rows])
    w = np.array([r["sample"] in worst_ids for r in rows])
    bars, scatter = pairs[:MAX_BARS], pairs[:MAX_SCATTER]
    ncols = min(3, len(scatter))
    nrows = math.ceil(len(scatter) / ncols)
    width = max(9.0, 3.6 * ncols)
    bar_h = 0.32 * len(bars) + 1.0
    height = bar_h + 2.9 * nrows + 1.2
    with figure(path, (width, height), title, layout=None) as fig:
        grid = fig.add_gridspec(
            nrows + 1, ncols, height_ratios=[bar_h] + [2.9] * nrows,
            left=0.28, right=0.97, bottom=0.9 / height, top=1 - 0.6 / height,
            hspace=0.75, wspace=0.35,
        )  # fmt: skip
        ax = fig.add_subplot(grid[0, :])
        names = [f"{o}  ←  {i}" for i, o, _ in bars]
        rhos = [r for _, _, r in bars]
        ax.barh(range(len(bars)), rhos, color=["tab:red" if r < 0 else "tab:blue" for r in rhos])
        ax.set_yticks(range(len(bars)), names, fontsize=8)
        ax.invert_yaxis()
        ax.set_xlim(-1, 1)
        ax.axvline(0, color="0.3", lw=0.8)
        ax.set_xlabel("Spearman rank correlation ρ (outcome ← drawn input)")
        ax.set_title(f"strongest of {len(pairs)} input–outcome pairs", fontsize=10)
        for k, (inp, outcome, rho) in enumerate(scatter):
            ax = fig.add_subplot(grid[1 + k // ncols, k % ncols])
            x = np.array([np.nan if v is None else v for v in cols.inputs[inp]])
            y = np.array([np.nan if v is None else v for v in cols.outcomes[outcome]])
            ax.plot(x[ok], y[ok], ".", ms=4, color="tab:blue", label="success")
            ax.plot(x[~ok], y[~ok], "x", ms=5, color="tab:orange", label="no success")
            ax.plot(x[w], y[w], "o", ms=9, mfc="none", mec="tab:red", mew=1.5,
                    label="worst cases")  # fmt: skip
            ax.set_xlabel(label(inp), fontsize=8)
            ax.set_ylabel(label(outcome), fontsize=8)
            ax.set_title(f"ρ = {rho:+.2f}", fontsize=9)
            ax.tick_params(labelsize=7)
            ax.locator_params(nbins=4)
            if k == 0:
                h, lab = ax.get_legend_handles_labels()
        fig.legend(h, lab, loc="lower center", ncols=3)
    return path


def _table(header: Sequence[str], body: Sequence[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in body]
    return lines


def _fmt(v: float | None) -> str:
    return "–" if v is None else f"{v:.4g}"


def write_report(
    spec: Any,
    rows: Sequence[Row],
    summary: dict[str, Any],
    out: Path,
    rerun: Callable[[Any, Row], str],
    description: str = "",
) -> list[Path]:
    """Write ``histograms.png``, ``sensitivity.png`` and ``report.md`` into ``out``."""
    out = Path(out)
    cols = split_columns(rows)
    worst = worst_cases(rows, cols)
    title = f"{spec.scenario}: {summary['samples_done']} samples"
    pairs = sensitivity_pairs(cols)
    written = []
    for p in (
        plot_outcomes(rows, cols, out / "histograms.png", f"{title}: outcomes"),
        plot_sensitivity(
            rows, cols, worst, out / "sensitivity.png", f"{title}: sensitivity", pairs
        ),
    ):
        if p is not None:
            written.append(p)
    rate = summary["success_rate"]
    counts = ", ".join(f"{n} {k}" for k, n in summary["status_counts"].items())
    md = [
        f"# Campaign `{spec.scenario}`",
        "",
        description,
        "",
        f"**Success: {summary['success']} of {summary['samples_done']}"
        + (f" ({100 * rate:.1f} %)" if rate is not None else "")
        + f"** — {summary['corners']} corners, {summary['random']} random draws; status: "
        f"{counts}. Rule: {summary['success_rule']}.",
        "",
        "## Outcomes",
        "",
    ]
    body = []
    for name, col in cols.outcomes.items():
        finite = np.array([v for v in col if v is not None])
        q = np.quantile(finite, (0.0, 0.5, 0.95, 1.0)) if len(finite) else [None] * 4
        body.append([f"`{name}`", unit_of(name), *(_fmt(x) for x in q),
                     str(sum(v is None for v in col))])  # fmt: skip
    md += _table(["outcome", "unit", "min", "median", "95 %", "max", "undefined"], body)
    flat = [n for n, c in cols.outcomes.items() if n != "success" and round_off(c)]
    if flat:
        md += ["", "Constant up to round-off (no panel): " + ", ".join(f"`{n}`" for n in flat)]
    if pairs:
        md += ["", "## Sensitivity (strongest first)", ""]
        md += _table(
            ["outcome", "drawn input", "Spearman ρ"],
            [[f"`{o}`", f"`{i}`", f"{r:+.2f}"] for i, o, r in pairs[:MAX_BARS]],
        )
    md += ["", "## Drawn inputs", ""]
    md += _table(
        ["input", "unit", "min", "max"],
        [
            [f"`{k}`", unit_of(k), _fmt(min(v for v in c if v is not None)),
             _fmt(max(v for v in c if v is not None))]
            for k, c in cols.inputs.items()
        ],
    ) if cols.inputs else ["(none vary between samples)"]  # fmt: skip
    md += ["", "## Worst cases", ""]
    if worst:
        for r, why in worst:
            what = r["name"] if r["kind"] == "corner" else f"random draw, seed {r['seed']}"
            drawn = ", ".join(
                f"{k} = {_fmt(c[rows.index(r)])}" for k, c in cols.inputs.items()
            )  # fmt: skip
            md += [
                f"- sample {r['sample']} ({what}): {why}" + (f"; {drawn}" if drawn else ""),
                "",
                "  ```sh",
                f"  {rerun(spec, r)}",
                "  ```",
            ]
    else:
        md.append("(no samples)")
    md += ["", "## Figures", ""]
    md += [f"![{p.stem}]({p.name})" for p in written]
    md += [
        "",
        "`results.csv` holds every sample; `summary.json` the quantiles and extremes.",
        "",
    ]
    (out / "report.md").write_text("\n".join(md))
    written.append(out / "report.md")
    return written
