"""A campaign's results as ``results.csv`` and ``summary.json``: the table, the success rule,
quantiles and extremes with the command that reruns each."""

from __future__ import annotations

import csv
import io
import math
import shlex
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from flexbed.scenarios import Metrics
from flexbed.studies.campaign_plan import CampaignSpec, Row, _finite_or_null
from flexbed.traces.rundir import (
    write_atomic,
)

QUANTILES = (0.0, 0.05, 0.5, 0.95, 1.0)
SUCCESS_RULE = (
    "status ok and the scenario's success criterion holds; without a criterion, status ok "
    "and every metric a finite number or null (null: undefined, e.g. never settled)"
)

def _csv_value(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def write_table(rows: list[Row], path: Path) -> None:
    """``results.csv``: one row per sample in id order; ``set.<key>`` columns for the draws."""
    keys: dict[str, None] = {}
    mets: dict[str, None] = {}
    for r in rows:
        keys.update(dict.fromkeys(r["overrides"]))
        mets.update(dict.fromkeys(r["metrics"]))
    head = ["sample", "kind", "name", "seed", "status", "success", "error"]
    f = io.StringIO()
    w = csv.writer(f, lineterminator="\n")
    w.writerow(head + [f"set.{k}" for k in keys] + list(mets))
    for r in rows:
        w.writerow(
            [_csv_value(r[h]) for h in head]
            + [r["overrides"].get(k, "") for k in keys]
            + [_csv_value(r["metrics"].get(m)) for m in mets]
        )
    write_atomic(path, f.getvalue().encode())


def rerun_command(spec: CampaignSpec, row: Row) -> str:
    """The ``flexbed run`` command that reproduces one sample with its trace."""
    parts = ["flexbed", "run", spec.scenario, "--seed", str(row["seed"])]
    for k, v in {**dict(spec.overrides), **row["overrides"]}.items():
        parts += ["--set", f"{k}={v}"]
    if spec.duration is not None:
        parts += ["--duration", repr(spec.duration)]
    return shlex.join(parts)


def summarize(spec: CampaignSpec, rows: list[Row], total: int) -> dict[str, Any]:
    """Counts, success rate, per-metric quantiles and extremes (with seeds and rerun commands)."""
    statuses: dict[str, int] = {}
    for r in rows:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    n_ok = sum(r["success"] for r in rows)

    def ref(r: Row, value: float) -> dict[str, Any]:
        return {
            "value": value,
            "sample": r["sample"],
            "name": r["name"],
            "seed": r["seed"],
            "overrides": r["overrides"],
            "rerun": rerun_command(spec, r),
        }

    metrics: dict[str, Any] = {}
    names: dict[str, None] = {}
    for r in rows:
        names.update(dict.fromkeys(r["metrics"]))
    for m in names:
        vals = [(r, r["metrics"].get(m)) for r in rows if r["status"] == "ok"]
        finite = [(r, float(v)) for r, v in vals if v is not None and math.isfinite(v)]
        entry: dict[str, Any] = {"n": len(finite), "undefined": len(vals) - len(finite)}
        if finite:
            xs = np.array([v for _, v in finite])
            q = np.quantile(xs, QUANTILES)
            entry["quantiles"] = {
                f"{round(p * 100)}%": float(x) for p, x in zip(QUANTILES, q, strict=True)
            }
            entry["mean"] = float(xs.mean())
            entry["min"] = ref(*min(finite, key=lambda t: (t[1], t[0]["sample"])))
            entry["max"] = ref(*max(finite, key=lambda t: (t[1], -t[0]["sample"])))
            entry["worst"] = ref(*max(finite, key=lambda t: (abs(t[1]), -t[0]["sample"])))
        metrics[m] = entry
    failures = [
        {**ref(r, math.nan), "status": r["status"], "error": r["error"]}
        for r in rows
        if r["status"] != "ok"
    ]
    for f in failures:
        del f["value"]
    return {
        "scenario": spec.scenario,
        "complete": len(rows) == total,
        "samples_total": total,
        "samples_done": len(rows),
        "corners": sum(r["kind"] == "corner" for r in rows),
        "random": sum(r["kind"] == "random" for r in rows),
        "status_counts": dict(sorted(statuses.items())),
        "success": n_ok,
        "success_rate": n_ok / len(rows) if rows else None,
        "success_rule": SUCCESS_RULE,
        "worst_rule": "worst = largest |value| (errors, peaks, times); min and max also given",
        "failures": failures,
        "metrics": metrics,
    }


def _scored(row: Row, crit: Callable[[Metrics], bool] | None) -> Row:
    ok = row["status"] == "ok" and bool(row["metrics"])
    if ok and crit is not None:
        ok = bool(crit(row["metrics"]))
    elif ok:
        ok = all(_finite_or_null(v) for v in row["metrics"].values())
    return {**row, "success": ok}
