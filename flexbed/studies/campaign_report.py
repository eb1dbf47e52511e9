"""The report of a finished campaign: what came out, against what was drawn, and how to rerun
the worst cases.

Columns of the result rows are split in two:

* **drawn inputs** – the numeric overrides of a sample (``H``, ``payload_mass``) and the
  metrics that only report a drawn value (``actual_*``);
* **outcomes** – every other metric, plus ``success`` (the campaign's success criterion).

Columns that are the same in every sample say nothing about this campaign and are left out.
Writes ``histograms.png`` (one histogram per outcome over the random samples, its unit on the
axis, the corners as numbered markers listed once in a legend), ``sensitivity.png`` (each
outcome against each drawn input, the worst samples circled in red) and ``report.md`` (success
rate, outcome table, the worst cases with the ``flexbed run`` command that reproduces each).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flexbed.glossary import HIGHER_IS_BETTER, metric, parameter
from flexbed.traces.figures import figure

__all__ = ["Columns", "split_columns", "worst_cases", "write_report"]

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


def _corner_markers(rows: Sequence[Row]) -> dict[str, tuple[str, str]]:
    markers = "v^<>sDph*P"
    names = [r["name"] for r in rows if r["kind"] == "corner"]
    colors = ("tab:red", "tab:purple", "tab:brown", "tab:olive", "tab:cyan")
    return {n: (markers[i % len(markers)], colors[i % len(colors)]) for i, n in enumerate(names)}


def plot_outcomes(rows: Sequence[Row], cols: Columns, path: Path, title: str) -> Path | None:
    """One histogram per outcome over the random samples; corners as markers on the axis."""
    names = [n for n in cols.outcomes if n != "success"] or list(cols.outcomes)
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
                        alpha=0.75)  # fmt: skip
            undefined = len(rnd) - len(finite)
            for r, v in zip(rows, col, strict=True):
                if r["kind"] == "corner" and v is not None:
                    m, c = marks[r["name"]]
                    ax.plot([v], [0], m, color=c, ms=8, clip_on=False, zorder=4,
                            label=r["name"])  # fmt: skip
            ax.set_xlabel(label(name))
            ax.set_ylabel("random samples")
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


def plot_sensitivity(
    rows: Sequence[Row], cols: Columns, worst: Sequence[tuple[Row, str]], path: Path, title: str
) -> Path | None:
    """Each outcome (rows of panels) against each drawn input (columns); worst cases circled."""
    outs = [n for n in cols.outcomes if n != "success"]
    ins = list(cols.inputs)
    if not outs or not ins:
        return None
    worst_ids = {r["sample"] for r, _ in worst}
    ok = np.array([bool(r.get("success")) for r in rows])
    width, height = 2.0 * len(ins) + 1.5, 1.5 * len(outs) + 1.2
    with figure(path, (width, height), title, layout=None) as fig, _small_ticks():
        # fixed margins (inches): room for the row labels, the column labels and the legend
        fig.subplots_adjust(left=1.3 / width, right=1 - 0.15 / width, bottom=0.9 / height,
                            top=1 - 0.55 / height, wspace=0.08, hspace=0.12)  # fmt: skip
        axes = fig.subplots(len(outs), len(ins), squeeze=False, sharex="col", sharey="row")
        for i, out in enumerate(outs):
            for j, inp in enumerate(ins):
                ax = axes[i, j]
                x = np.array([np.nan if v is None else v for v in cols.inputs[inp]])
                y = np.array([np.nan if v is None else v for v in cols.outcomes[out]])
                ax.plot(x[ok], y[ok], ".", ms=4, color="tab:blue", label="success")
                ax.plot(x[~ok], y[~ok], "x", ms=5, color="tab:orange", label="no success")
                w = np.array([r["sample"] in worst_ids for r in rows])
                ax.plot(x[w], y[w], "o", ms=9, mfc="none", mec="tab:red", mew=1.5,
                        label="worst cases")  # fmt: skip
                if i == len(outs) - 1:
                    ax.set_xlabel(label(inp))
                if j == 0:  # the unit on a line of its own: a row is 1.5 in high
                    ax.set_ylabel(label(out).replace(" [", "\n["), fontsize=7)
                ax.label_outer()  # one y scale per outcome row, one x scale per input column
                ax.locator_params(nbins=3)  # panels of 2 in: three ticks read, ten cost seconds
        h, lab = axes[0, 0].get_legend_handles_labels()
        fig.legend(h, lab, loc="lower center", ncols=3)
    return path


@contextmanager
def _small_ticks() -> Iterator[None]:
    import matplotlib.pyplot as plt

    with plt.rc_context({"xtick.labelsize": 7, "ytick.labelsize": 7, "axes.labelsize": 8}):
        yield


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
    written = []
    for p in (
        plot_outcomes(rows, cols, out / "histograms.png", f"{title}: outcomes"),
        plot_sensitivity(rows, cols, worst, out / "sensitivity.png", f"{title}: sensitivity"),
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
