"""The figures of a parameter sweep: ``sweep_<key>.png`` per swept key.

One panel per chosen metric against that key, one line per combination of the other keys (mean
over seeds) with a band from the minimum to the maximum over the seeds. Axes carry the
quantity and unit of the parameter and of the metric (:mod:`flexbed.glossary`); a geometric
grid (positive values, each a constant factor ≥ 2 apart, or spanning a factor ≥ 10) gets a log
axis; a metric with no finite value in any run gets a panel that says why instead of an empty
axis.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["axis_label", "geometric", "plot_sweep"]


def _numbers(values: Sequence[str]) -> list[float] | None:
    try:
        return [float(v) for v in values]
    except ValueError:
        return None


def geometric(xs: Sequence[float] | None) -> bool:
    """Whether grid values are best shown on a log axis: all positive and either spanning a
    factor of 10 or more, or (3 values or more) a constant ratio of at least 2."""
    if not xs or len(xs) < 2 or min(xs) <= 0:
        return False
    s = sorted(xs)
    if s[-1] / s[0] >= 10:
        return True
    ratios = [b / a for a, b in itertools.pairwise(s)]
    return len(s) >= 3 and min(ratios) >= 2 and max(ratios) / min(ratios) < 1.01


def axis_label(name: str, kind: str, owner: str | None = None) -> str:
    """``name [unit]`` for a parameter (``kind="parameter"``) or a metric, from the glossary."""
    from flexbed.glossary import metric, parameter

    term = parameter(name, owner) if kind == "parameter" else metric(name)
    if term is None or not term.unit:
        return name
    unit = "fraction" if term.unit == "1" else term.unit
    return f"{name} [{unit}]"


def _why_empty(metric: str, rows: list[dict[str, Any]]) -> str:
    values = [r["metrics"].get(metric) for r in rows]
    if all(v is None for v in values):
        if "settling" in metric or metric == "time_to_band":
            return (
                f"{metric} is None in every run:\nnever settled inside the run\n"
                "(lengthen --duration or see the runs' notes)"
            )
        return f"{metric} is None in every run:\nits inputs are not recorded"
    return f"{metric} has no finite value\n(NaN or ±inf in every run)"


def plot_sweep(
    spec, rows: list[dict[str, Any]], out: Path, names: Sequence[str]
) -> list[Path]:
    """``sweep_<key>.png`` per swept key of ``spec`` (a :class:`~flexbed.studies.sweep.SweepSpec`)
    with a panel per metric of ``names``; returns the paths written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from flexbed import scenarios

    owner = type(scenarios.get(spec.scenario).defaults).__name__
    ok = [r for r in rows if r["status"] == "ok"]
    grid = dict(spec.grid)
    paths = []
    for key, values in spec.grid:
        xs_num = _numbers(values)
        xs = xs_num if xs_num is not None else list(range(len(values)))
        others = [k for k in grid if k != key]
        combos = list(itertools.product(*(grid[k] for k in others)))
        cols = min(3, len(names)) or 1
        nrows = math.ceil(len(names) / cols) or 1
        fig, axes = plt.subplots(
            nrows, cols, figsize=(4.4 * cols, 3.1 * nrows), dpi=90, squeeze=False
        )
        for ax, metric in zip(axes.flat, names, strict=False):
            drawn = False
            for combo in combos:
                fixed = dict(zip(others, combo, strict=True))
                mean, lo, hi = [], [], []
                for v in values:
                    ys = [
                        float(r["metrics"][metric])
                        for r in ok
                        if r["overrides"].get(key) == v
                        and all(r["overrides"].get(k) == c for k, c in fixed.items())
                        and isinstance(r["metrics"].get(metric), (int, float))
                    ]
                    ys = [y for y in ys if math.isfinite(y)]
                    mean.append(float(np.mean(ys)) if ys else math.nan)
                    lo.append(min(ys) if ys else math.nan)
                    hi.append(max(ys) if ys else math.nan)
                drawn |= any(math.isfinite(m) for m in mean)
                label = ", ".join(f"{k}={c}" for k, c in fixed.items()) or None
                (line,) = ax.plot(xs, mean, marker="o", ms=3, lw=1, label=label)
                if spec.seeds > 1:
                    ax.fill_between(xs, lo, hi, color=line.get_color(), alpha=0.2, lw=0)
            if not drawn:
                ax.text(0.5, 0.5, _why_empty(metric, ok), ha="center", va="center",
                        transform=ax.transAxes, fontsize=8, color="0.35")  # fmt: skip
                ax.set_yticks([])
            if not drawn:
                ax.set_xticks([])  # nothing drawn: no axis to read
            elif geometric(xs_num):
                ax.set_xscale("log")
                ax.set_xticks(xs_num, values)
                ax.minorticks_off()
            elif xs_num is None:
                ax.set_xticks(xs, values)
            ax.set_title(metric, fontsize=8)
            ax.set_ylabel(axis_label(metric, "metric"), fontsize=8)
            ax.set_xlabel(axis_label(key, "parameter", owner), fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
        for ax in list(axes.flat)[len(names) :]:
            ax.set_visible(False)
        handles, labels = axes.flat[0].get_legend_handles_labels()
        if labels:
            fig.legend(handles, labels, loc="lower center", ncol=min(4, len(labels)), fontsize=7)
        band = f"; band: min–max over {spec.seeds} seeds" if spec.seeds > 1 else ""
        fig.suptitle(f"{spec.scenario}: metrics against {key} (mean{band})", fontsize=9)
        fig.tight_layout(rect=(0, 0.06 if labels else 0, 1, 1))
        path = out / f"sweep_{key}.png"
        fig.savefig(path)
        plt.close(fig)
        paths.append(path)
    return paths
