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

__all__ = ["FORMAT", "set_line", "to_document", "write_figure", "write_report"]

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


def write_figure(res: Result, path: Path, units: tuple[str, str]) -> Path:
    """Measured against fitted loop (fit and validation parts) and the residual over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    units = units if any(units) else res.law.units
    u_unit, y_unit = (f" [{u}]" if u else "" for u in units)
    s, yhat, n = res.series, res.prediction, res.n_fit
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.6), dpi=100)
    stride = max(1, len(s) // 20000)
    ax.plot(s.u[::stride], s.y[::stride], ".", ms=1.5, color="0.6", label="measured")
    ax.plot(s.u[:n:stride], yhat[:n:stride], lw=0.9, color="tab:blue", label="fitted (fit part)")
    if n < len(s):
        ax.plot(
            s.u[n::stride], yhat[n::stride], lw=0.9, color="tab:orange",
            label="fitted (validation part)",
        )  # fmt: skip
    ax.set_xlabel(f"input {s.input}{u_unit}")
    ax.set_ylabel(f"output {s.output}{y_unit}")
    ax.set_title(f"{res.law.name}: measured and fitted loop")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    r = s.y - yhat
    bx.plot(s.t[:n:stride], r[:n:stride], lw=0.6, color="tab:blue", label="fit part")
    if n < len(s):
        bx.plot(s.t[n::stride], r[n::stride], lw=0.6, color="tab:orange", label="validation")
        bx.axvline(s.t[n], color="0.3", lw=0.8, ls="--")
    bx.set_xlabel("t [s]")
    bx.set_ylabel(f"residual y − y_model{y_unit}")
    fit_rms = res.part_stats("fit")["rms"]  # type: ignore[index]
    bx.set_title(f"residual (fit RMS {fit_rms:.3g})")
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
