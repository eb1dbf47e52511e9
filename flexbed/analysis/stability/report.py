"""``flexbed stability``: the analyses at the given H and at the inertia bounds, their Popov plots
and ``stability.json``.

Every figure shows the H it was given: the Popov plots draw that H's curve bold and on top (line
gid ``"given"``), with H_min and H_max as thin reference curves (gids ``"H_min"``, ``"H_max"``;
a bound equal to the given H is drawn once, as the given curve); the right-half-plane plot
marks the given H's leftmost point on the min Re[jωG(jω)]-against-H sweep.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from flexbed.analysis.stability.criteria import StabilityResult, analyze, loop_data, rhp_sweep
from flexbed.analysis.stability.model import K2_FIELDS, LoopName, StabilityParams
from flexbed.overrides import apply_overrides

__all__ = [
    "StabilityReport",
    "build_report",
    "params_from_overrides",
    "popov_figure",
    "report_figures",
    "rhp_figure",
    "run_stability",
]

_INF_WORDS = {"inf", "infinity", "+inf", "∞"}
GIVEN = "given"
DPI = 110


@dataclass(frozen=True, eq=False)
class StabilityReport:
    """What ``run_stability`` writes: the analysis at the given H, at H_min and at H_max, and
    the right-half-plane sweep over [H_min, H_max]."""

    params: StabilityParams
    given: StabilityResult
    H_min: StabilityResult
    H_max: StabilityResult
    sweep: dict[str, Any]

    @property
    def popov_curves(self) -> list[tuple[str, StabilityResult]]:
        """(role, result) to draw: the bounds that differ from the given H, then the given H."""
        bounds = [("H_min", self.H_min), ("H_max", self.H_max)]
        return [(r, res) for r, res in bounds if res.params.H != self.params.H] + [
            (GIVEN, self.given)
        ]

    def to_json(self) -> dict[str, Any]:
        return {
            "result": self.given.to_json(),
            "H_min": self.H_min.to_json(),
            "H_max": self.H_max.to_json(),
            "sG_right_half_plane": self.sweep,
        }


def params_from_overrides(overrides: Mapping[str, str]) -> StabilityParams:
    """StabilityParams with ``--set`` overrides; ``k2_*`` also take ``inf``."""
    plain = dict(overrides)
    k2_inf = {}
    for key in K2_FIELDS:
        if key in plain and plain[key].strip().lower() in _INF_WORDS:
            k2_inf[key] = math.inf
            del plain[key]
    params = apply_overrides(StabilityParams(), plain)
    return replace(params, **k2_inf) if k2_inf else params


def build_report(params: StabilityParams) -> StabilityReport:
    return StabilityReport(
        params=params,
        given=analyze(params),
        H_min=analyze(replace(params, H=params.H_min)),
        H_max=analyze(replace(params, H=params.H_max)),
        sweep=rhp_sweep(params),
    )


def _label(role: str, res: StabilityResult, p: StabilityParams) -> str:
    H = res.params.H
    if role != GIVEN:
        return f"{role} = {H:g}"
    bound = [name for name, v in (("H_min", p.H_min), ("H_max", p.H_max)) if v == H]
    return f"H = {H:g} (given{', = ' + bound[0] if bound else ''})"


def _popov_line(ax: Axes, eps: float, sigma: float, x_max: float, **kw: Any) -> None:
    """The line X − σY + eps = 0 (slope 1/σ through (−eps, 0); vertical if σ = 0)."""
    if sigma > 0:
        xs = np.array([-eps - x_max, x_max])
        ax.plot(xs, (xs + eps) / sigma, **kw)
    else:
        ax.axvline(-eps, **kw)


def zoom_limits(
    main_x: tuple[float, float], main_y: tuple[float, float], half_x: float, half_y: float
) -> tuple[tuple[float, float], tuple[float, float]]:
    """The zoom panel's ranges: ``±half_x`` × ``±half_y`` about the origin, clipped to the
    main panel's ranges and at most a quarter of their span (a zoom never shows more)."""

    def one(main: tuple[float, float], half: float) -> tuple[float, float]:
        half = min(abs(half), 0.25 * (main[1] - main[0])) or 0.25 * (main[1] - main[0])
        return max(main[0], -half), min(main[1], half)

    return one(main_x, half_x), one(main_y, half_y)


def popov_figure(
    curves: Sequence[tuple[str, StabilityResult]], loop: LoopName, params: StabilityParams
) -> Figure:
    """Popov plot (Re F against ω·Im F) of F = G or sG for each (role, result), with the Popov
    line X − σY + 1/k2 = 0 for an admissible σ (dashed) or, if none exists for k2, the critical
    line at k2_max (dotted). The curve of role ``"given"`` is bold and drawn last. Right panel:
    zoom on the origin, where the lines are decided."""
    fig = Figure(figsize=(13, 5.5))
    axes = fig.subplots(1, 2)
    xs_all, ys_all = [], []
    for role, res in curves:
        lg, ls, _ = loop_data(res.params)
        lp, lr = (lg, res.gamma) if loop == "G" else (ls, res.delta)
        xs_all.append(lp.X)
        ys_all.append(lp.Y)
        x_max = float(np.max(np.abs(lp.X)))
        label = _label(role, res, params)
        k2txt = "∞" if math.isinf(lr.k2) else f"{lr.k2:g}"
        style = {"lw": 2.2, "zorder": 3} if role == GIVEN else {"lw": 1.0, "alpha": 0.7}
        for j, ax in enumerate(axes):
            (line,) = ax.plot(lp.X, lp.Y, label=label, gid=role, **style)
            col = line.get_color()
            y_min = lp.XY(lr.w_min_re)[1] if 0 < lr.w_min_re < math.inf else 0.0
            ax.plot(lr.min_re, y_min, "x", color=col)
            sigma = lr.sigma_plot
            eps = 0.0 if math.isinf(lr.k2) else 1.0 / lr.k2
            if sigma is not None:
                text = f"{label}: admissible σ={sigma:.3g}, k2={k2txt}"
                _popov_line(
                    ax, eps, sigma, x_max, ls="--", color=col, lw=1, label=None if j else text
                )
            elif math.isfinite(lr.k2_max) and lr.sigma_at_k2_max is not None:
                text = (
                    f"{label}: no σ>0 for k2={k2txt}; critical line "
                    f"k2_max={lr.k2_max:.4g}, σ={lr.sigma_at_k2_max:.3g}"
                )
                _popov_line(
                    ax,
                    1.0 / lr.k2_max,
                    lr.sigma_at_k2_max,
                    x_max,
                    ls=":",
                    color=col,
                    lw=1.5,
                    label=None if j else text,
                )
    name = "G(jω)" if loop == "G" else "jω·G(jω)"
    X = np.concatenate(xs_all)
    Y = np.concatenate(ys_all)
    for ax in axes:
        ax.axhline(0, color="k", lw=0.5)
        ax.axvline(0, color="k", lw=0.5)
        ax.set_xlabel(f"Re {name}")
        ax.set_ylabel(f"ω · Im {name}")
        ax.grid(True, alpha=0.3)
    main_x = (1.1 * min(float(X.min()), 0.0) - 0.05 * np.ptp(X), 1.05 * float(X.max()))
    main_y = (float(Y.min()) - 0.05 * np.ptp(Y), float(Y.max()) + 0.05 * np.ptp(Y))
    axes[0].set_xlim(*main_x)
    axes[0].set_ylim(*main_y)
    xneg = float(-X.min()) if X.min() < 0 else 0.05 * float(X.max())
    near = np.abs(X) < 2.5 * xneg
    yr = float(np.max(np.abs(Y[near]))) if np.any(near) else float(np.max(np.abs(Y)))
    zoom_x, zoom_y = zoom_limits(main_x, main_y, 2.5 * xneg, 1.1 * yr)
    axes[1].set_xlim(*zoom_x)
    axes[1].set_ylim(*zoom_y)
    title = "G(s)" if loop == "G" else "G(s)·s"
    axes[0].set_title(f"Popov plot of {title} at H = {params.H:g} (x: min Re)")
    axes[1].set_title("zoom near the origin")
    axes[0].legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig


def rhp_figure(sweep: Mapping[str, Any], given: tuple[float, float] | None = None) -> Figure:
    """min_ω Re[jωG(jω)] against H (the right-half-plane claim); ``given`` = (H, its min Re)
    is marked (gid ``"given"``)."""
    H = [r["H"] for r in sweep["rows"]]
    m = [r["min_re_sG"] for r in sweep["rows"]]
    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    ax.plot(H, m, "o-", ms=3, gid="sweep")
    ax.axhline(0, color="k", lw=0.5)
    for hc in sweep["H_critical"]:
        ax.axvline(hc, color="r", ls="--", label=f"critical H = {hc:.4f}")
    if given is not None:
        ax.plot(*given, "D", ms=8, color="C1", gid=GIVEN, label=f"given H = {given[0]:g}")
    ax.set_xlabel("link inertia H")
    ax.set_ylabel("min_ω Re[jω G(jω)]")
    ax.set_title("Popov plot of G(s)·s: leftmost point vs H")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return fig


def report_figures(report: StabilityReport) -> dict[str, Figure]:
    """The three figures of ``run_stability`` by file name."""
    curves = report.popov_curves
    given = (report.params.H, report.given.delta.min_re)
    return {
        "popov_G.png": popov_figure(curves, "G", report.params),
        "popov_sG.png": popov_figure(curves, "sG", report.params),
        "popov_sG_rhp_vs_H.png": rhp_figure(report.sweep, given),
    }


def run_stability(overrides: Mapping[str, str], out_dir: Path) -> dict:
    """Analyse H (default H_max), H_min and H_max; write ``stability.json`` and the Popov PNGs.

    Raises OverrideError (unknown key / unparsable value) or InvalidParameterError (invalid
    value). Returns the JSON document.
    """
    return write_stability(build_report(params_from_overrides(overrides)), overrides, out_dir)


def write_stability(report: StabilityReport, overrides: Mapping[str, str], out_dir: Path) -> dict:
    """Write ``report``'s Popov PNGs and ``stability.json`` into ``out_dir``; returns the
    JSON document."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    figures = report_figures(report)
    for name, fig in figures.items():
        fig.savefig(out_dir / name, dpi=DPI)
    doc = {"overrides": dict(overrides), **report.to_json(), "figures": list(figures)}
    (out_dir / "stability.json").write_text(json.dumps(doc, indent=2, ensure_ascii=False) + "\n")
    return doc
