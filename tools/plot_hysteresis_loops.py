"""Regenerate the loop plots of ``docs/hysteresis/`` (matplotlib, Agg backend).

    .venv/bin/python tools/plot_hysteresis_loops.py [--out docs/hysteresis]

Every operator is driven through a decaying sequence of reversal points and traced with
:func:`hysteresis.analysis.trace` (exact polylines for the piecewise-linear models).
"""

from __future__ import annotations

import argparse
import itertools
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hysteresis import (
    BoucWen,
    Dahl,
    ExtendedHysteresis,
    HysteresisOperator,
    MaxwellSlip,
    Parallel,
    Play,
    Polynomial,
    PrandtlIshlinskii,
    Segment,
    Stop,
)
from hysteresis.analysis import analyse_loop, trace

DPI = 80


def reversals(amplitude: float, n: int = 6, decay: float = 0.75) -> np.ndarray:
    """0, +A, −A d, +A d², … : nested minor loops."""
    return np.array([0.0] + [amplitude * decay**k * (-1) ** k for k in range(n)])


def loop(ax: plt.Axes, op: HysteresisOperator, u: np.ndarray, label: str, **kw: object) -> None:
    x, y = trace(op, u, subdivisions=200)
    ax.plot(x, y, label=label, lw=1.3, **kw)


def finish(fig: plt.Figure, ax: plt.Axes, path: Path, xlabel: str, ylabel: str) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def plot_extended(out: Path) -> None:
    h = ExtendedHysteresis()
    fig, axes = plt.subplots(1, 3, figsize=(12, 4))
    ax = axes[0]
    v, u = h.boundary_polyline(-2.0, 2.2)
    ax.plot(v, u, color="0.6", lw=3, alpha=0.5, label="boundary (A ∪ s ∪ i)")
    path = np.array([0.0, 1.0, 0.2, 1.8, -0.6, -0.2, -1.8, 0.5])
    s = h.initial_state(0.0)
    colours = {seg: f"C{int(seg)}" for seg in Segment}
    for a, b in itertools.pairwise(path):
        xs = np.linspace(a, b, 200)
        ys = np.array([h.output(float(w), s) for w in xs])
        segs = [h.segment_after(float(w), s) for w in xs]
        ax.scatter(xs, ys, c=[colours[g] for g in segs], s=2)
        s = h.advance(float(b), s)
    for seg in Segment:
        ax.plot([], [], "o", color=colours[seg], label=seg.name, ms=4)
    for name, (pv, pu) in h.corners.items():
        ax.annotate(name, (pv, pu), textcoords="offset points", xytext=(4, -10), fontsize=8)
    ax.set_title("default reading, path 0→1→0.2→1.8→−0.6→−0.2→−1.8→0.5", fontsize=8)
    ax.set_xlim(-2.0, 2.2)
    ax.set_ylim(-4.0, 4.0)
    finish_axes(ax, "v (command)", "u (delivered)")
    loop(axes[1], ExtendedHysteresis.backlash(1.0, 0.5, -0.5, 1e3), reversals(2.0), "backlash")
    axes[1].set_title("backlash: m_t = m_b = 0, m_r = m_l = 1, c_r = −c_l = 0.5", fontsize=8)
    finish_axes(axes[1], "v", "u")
    loop(axes[2], ExtendedHysteresis.dead_zone(2.0, 1.0, 0.5, -0.5), reversals(2.0), "dead zone")
    axes[2].set_title("dead zone: m_s = 2, m_i = 1, c_r = −c_l = 0.5", fontsize=8)
    finish_axes(axes[2], "v", "u")
    fig.tight_layout()
    fig.savefig(out / "extended.png", dpi=DPI)
    plt.close(fig)


def finish_axes(ax: plt.Axes, xlabel: str, ylabel: str) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")


def plot_elementary(out: Path) -> None:
    fig, ax = plt.subplots(figsize=(6, 4))
    u = reversals(1.0)
    loop(ax, Play(0.3), u, "play, r = 0.3")
    loop(ax, Stop(2.0, 0.3), u, "stop, k = 2, limit 0.3")
    loop(ax, Parallel((Polynomial(0.5, 0.3), Stop(20.0, 0.3))), u, "0.5x + 0.3x³ ‖ stop(20, 0.3)")
    finish(fig, ax, out / "elementary.png", "input", "output")


def plot_pi(out: Path) -> None:
    op = PrandtlIshlinskii.uniform(8, 0.8, w0=0.5, total=1.0)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    loop(axes[0], op, reversals(1.5), "PI, 8 plays, r ≤ 0.8")
    r = np.linspace(0, 1.5, 50)
    axes[0].plot(r, op.loading_curve(r), "k--", lw=1, label="initial loading curve φ")
    finish_axes(axes[0], "u", "y")
    inv = op.inverse_operator()
    loop(axes[1], inv, reversals(op.loading_curve(1.5)), "inverse PI")
    finish_axes(axes[1], "y", "u")
    fig.tight_layout()
    fig.savefig(out / "prandtl_ishlinskii.png", dpi=DPI)
    plt.close(fig)


def plot_maxwell(out: Path) -> None:
    op = MaxwellSlip.from_breakaway((4.0, 3.0, 2.0, 1.0), (0.05, 0.1, 0.2, 0.4), k0=0.5)
    fig, ax = plt.subplots(figsize=(6, 4))
    u = reversals(0.8)
    loop(ax, op, u, "4 elements + k0 = 0.5")
    x, y = trace(op, np.array([-0.8, 0.8, -0.8]), op.advance(-0.8, op.initial_state(0.0)))
    res = analyse_loop(x, y)
    ax.set_title(f"major loop ΔE = {res.energy:.3f}, α = {res.lost_motion_band:.3f}", fontsize=9)
    finish(fig, ax, out / "maxwell_slip.png", "torsion x", "torque")


def plot_dahl(out: Path) -> None:
    fig, ax = plt.subplots(figsize=(6, 4))
    for alpha in (0.5, 1.0, 2.0):
        loop(ax, Dahl(sigma=8.0, fc=1.0, alpha=alpha), reversals(1.0), f"α = {alpha}")
    finish(fig, ax, out / "dahl.png", "x", "F / F_c (σ = 8, F_c = 1)")


def plot_bouc_wen(out: Path) -> None:
    fig, ax = plt.subplots(figsize=(6, 4))
    for n in (0.5, 1.0, 3.0):
        op = BoucWen(k=1.0, ratio=0.1, A=1.0, beta=0.5, gamma=0.5, n=n)
        loop(ax, op, reversals(3.0), f"n = {n}")
    finish(fig, ax, out / "bouc_wen.png", "u", "y (k = 1, α = 0.1, A = 1, β = γ = 0.5)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/hysteresis"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for fn in (plot_extended, plot_elementary, plot_pi, plot_maxwell, plot_dahl, plot_bouc_wen):
        fn(args.out)
    print(f"wrote loop plots to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
