"""``DIR/identified.json`` and ``DIR/fit.png`` of an identification.

The JSON holds, per parameter, its value, standard error and unit (``fixed`` ones without an
error), the correlation matrix of the free ones, RMS and normalised residual on the fitting and
validation parts, the method, the data it came from, and, where a scenario takes the law, the
overrides as a ready-to-use ``--set`` line (read back by ``flexbed run --params-from``).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from flexbed.analysis.identify.core import Result

__all__ = [
    "FORMAT",
    "channel_label",
    "parameter_lines",
    "set_line",
    "to_document",
    "write_figure",
    "write_report",
]

FORMAT = "flexbed.identified/1"


def _unit(unit: str, units: tuple[str, str]) -> str:
    """Parameter unit with ``in``/``out`` replaced by the data's units."""
    if not unit:
        return ""
    names = {"in": units[0] or "in", "out": units[1] or "out"}
    text = re.sub(r"\b(in|out)\b", lambda m: names[m.group(1)], unit)
    return re.sub(r"/1$", "", text)  # a dimensionless input divides nothing


def set_line(overrides: dict[str, str]) -> str:
    return " ".join(f"--set {k}={v}" for k, v in overrides.items())


def _number(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def to_document(res: Result, units: tuple[str, str]) -> dict[str, Any]:
    pb, f, law = res.problem, res.fit, res.law
    units = units if any(units) else law.units
    params: dict[str, Any] = {}
    by_name = {p.name: p for p in law.params(pb.structure)}
    for i, p in enumerate(pb.free):
        params[p.name] = {
            "value": float(f.theta[i]),
            "stderr": float(f.stderr[i]),
            "relative_stderr": _number(f.stderr[i] / abs(f.theta[i])) if f.theta[i] else None,
            "unit": _unit(p.unit, units),
            "meaning": p.meaning,
            "fixed": False,
        }
    for name, value in pb.fixed.items():
        p = by_name.get(name)
        params[name] = {
            "value": float(value),
            "stderr": None,
            "unit": _unit(p.unit, units) if p else "",
            "meaning": p.meaning if p else law.held.get(name, (0, ""))[1],
            "fixed": True,
        }
    overrides = law.scenario(res.values) if law.scenario else None
    req = res.request
    return {
        "format": FORMAT,
        "law": law.name,
        "description": law.description,
        "method": f.method,
        "parameters": params,
        "structure": {k: list(v) if isinstance(v, tuple) else v for k, v in pb.structure.items()},
        "correlation": {
            "names": [p.name for p in pb.free],
            "matrix": [[round(float(c), 6) for c in row] for row in f.correlation],
        },
        "fit": res.part_stats("fit"),
        "validation": res.part_stats("validation"),
        "residual_definition": "rms = sqrt(mean((y - y_model)^2)); normalised = rms / std(y) "
        "over the part; the model runs through the whole record from a virgin memory",
        "data": {
            "path": str(req.data),
            "input": req.input,
            "output": req.output,
            "velocity": res.series.velocity,
            "delay_rows": res.series.delay,
            "initial_input": req.initial_input,
            "samples": len(res.series),
            "validate_fraction": req.validate,
            "units": list(units),
        },
        "notes": list(res.notes),
        "initial_guess": pb.init,
        "starts": f.starts,
        "scenario": (
            {"kind": law.scenario_kind, "overrides": overrides, "set": set_line(overrides)}
            if overrides
            else None
        ),
    }


def channel_label(path: str, unit: str) -> str:
    """A data column as a physical label: a trace channel ``group/name`` by its description
    (``plant/joint_torque/torsion`` → ``joint torque τ``), a lab file's column as named;
    with ``[unit]`` when known."""
    from flexbed.traces.channels import describe

    group, _, name = path.rpartition("/")
    label = path
    if group:
        ch = describe(group, name)
        if ch.label != name:
            label = ch.label
            unit = unit or (ch.unit or "")
    return f"{label} [{unit}]" if unit else label


def parameter_lines(doc: dict[str, Any]) -> list[str]:
    """``name = value ± σ unit`` per parameter (``(fixed)`` for the held ones), then the
    relative residual RMS/std(y) of the fit and validation parts."""
    lines = []
    for name, p in doc["parameters"].items():
        unit = f" {p['unit']}" if p["unit"] else ""
        if p["fixed"]:
            lines.append(f"{name} = {p['value']:.4g}{unit} (fixed)")
        else:
            lines.append(f"{name} = {p['value']:.4g} ± {p['stderr']:.2g}{unit}")
    for part in ("fit", "validation"):
        stats = doc.get(part)
        if stats and stats.get("normalised") is not None:
            lines.append(f"{part}: RMS/std(y) = {stats['normalised']:.3g}")
    return lines


def write_figure(res: Result, path: Path, units: tuple[str, str]) -> Path:
    """Measured against fitted loop (fit and validation parts, the data drawn over the fit),
    the parameters ± σ and relative residuals, and the residual over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    units = units if any(units) else res.law.units
    s, yhat, n = res.series, res.prediction, res.n_fit
    xlabel, ylabel = channel_label(s.input, units[0]), channel_label(s.output, units[1])
    y_unit = ylabel[ylabel.rfind(" [") :] if ylabel.endswith("]") else ""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12.5, 4.8), dpi=100)
    stride = max(1, len(s) // 20000)
    ax.plot(s.u[:n:stride], yhat[:n:stride], lw=2.2, color="tab:blue", alpha=0.45,
            label="fitted (fit part)", zorder=2)  # fmt: skip
    if n < len(s):
        ax.plot(
            s.u[n::stride], yhat[n::stride], lw=2.2, color="tab:orange", alpha=0.45,
            label="fitted (validation part)", zorder=2,
        )  # fmt: skip
    ax.plot(s.u[::stride], s.y[::stride], ".", ms=1.2, color="black", label="measured",
            zorder=3)  # fmt: skip
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(f"{res.law.name}: measured loop over the fitted one")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    doc = to_document(res, units)
    box = {"boxstyle": "round", "fc": "white", "ec": "0.7", "alpha": 0.9}
    ax.text(0.98, 0.02, "\n".join(parameter_lines(doc)), transform=ax.transAxes, ha="right",
            va="bottom", fontsize=7.5, family="monospace", bbox=box, zorder=4)  # fmt: skip
    r = s.y - yhat
    bx.plot(s.t[:n:stride], r[:n:stride], lw=0.6, color="tab:blue", label="fit part")
    if n < len(s):
        bx.plot(s.t[n::stride], r[n::stride], lw=0.6, color="tab:orange", label="validation")
        bx.axvline(s.t[n], color="0.3", lw=0.8, ls="--")
    bx.set_xlabel("time t [s]")
    bx.set_ylabel(f"residual y − y_model{y_unit}")
    fit = res.part_stats("fit") or {}
    rel = fit.get("normalised")
    rel_text = f", {100 * rel:.2g} % of std(y)" if rel is not None else ""
    bx.set_title(f"residual (fit RMS {fit.get('rms', float('nan')):.3g}{rel_text})")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def write_report(res: Result, out_dir: Path, units: tuple[str, str] = ("", "")) -> Path:
    """Write ``identified.json`` and ``fit.png`` into ``out_dir``; returns the JSON path."""
    doc = to_document(res, units)
    path = out_dir / "identified.json"
    path.write_text(json.dumps(doc, indent=2, allow_nan=False, default=_default) + "\n")
    write_figure(res, out_dir / "fit.png", units)
    return path


def _default(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")
