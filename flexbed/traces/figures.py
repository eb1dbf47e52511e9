"""The static PNG figures of a run, laid out like the papers' figures so that they compare side
by side: VTS Fig. 7 (motor and link position) and Fig. 8 (torsion phase portrait), the
torque–torsion loop and the observer; SMC Figs. 3 and 4 ((a) states, (b) command v,
(c) delivered u, (d) the actuator's operating points on its characteristic).

Axis labels come from :mod:`flexbed.traces.channels` (one name per signal, with its unit). Every
figure is drawn with one style (:func:`figure`): readable fonts, constrained layout (no
overlapping titles or labels), a title saying which case it shows.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from flexbed.traces.channels import (
    ACTUATOR_OPERATING_POINT,
    COMMAND_GROUP,
    axis_label,
    describe,
)
from flexbed.traces.recording import Trajectory

__all__ = ["figure", "smc_overview", "vts_figures"]

STYLE = {
    "font.size": 10,
    "axes.titlesize": 11,
    "axes.labelsize": 10,
    "legend.fontsize": 9,
    "figure.titlesize": 12,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.2,
}
DPI = 110


@contextmanager
def figure(
    path: Path,
    size: tuple[float, float],
    title: str | None = None,
    layout: str | None = "constrained",
) -> Iterator:
    """A matplotlib figure in the flexbed style, saved to ``path`` and closed on exit
    (``layout=None``: the caller places the axes; constrained layout costs seconds for a grid of
    a hundred panels)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=size, layout=layout)
        try:
            yield fig
            if title and layout is None:  # above the caller's axes
                fig.suptitle(title, y=1 - 0.12 / size[1], va="top")
            elif title:
                fig.suptitle(title)
            fig.savefig(path, dpi=DPI)
        finally:
            plt.close(fig)


def _mark_ends(ax, x: np.ndarray, y: np.ndarray) -> None:
    ax.plot(x[:1], y[:1], "o", color="tab:green", ms=5, label="start", zorder=3)
    ax.plot(x[-1:], y[-1:], "s", color="tab:red", ms=5, label="end", zorder=3)


_S = "plant/sensors"


def vts_figures(traj: Trajectory, out_dir: Path, case: str) -> list[Path]:
    """Fig. 7 (``positions.png``), Fig. 8 (``torsion_phase.png``), the τ–x loop
    (``torque_torsion.png``) and the observer's torque r against τ (``observer.png``)."""
    out_dir = Path(out_dir)
    t = traj.time
    theta, q = traj.channel(_S, "motor_angle"), traj.channel(_S, "link_angle")
    x, xd = traj.channel(_S, "torsion"), traj.channel(_S, "torsion_velocity")
    tau = traj.channel("plant/joint_torque", "torsion")
    r = traj.channel("controller/internals", "r")
    paths = [out_dir / f"{n}.png" for n in ("positions", "torsion_phase", "torque_torsion")]
    paths.append(out_dir / "observer.png")

    with figure(paths[0], (6.4, 4.0), f"Fig. 7: motor and link position\n{case}") as fig:
        ax = fig.add_subplot()
        ax.plot(t, theta, label=describe(_S, "motor_angle").label)
        ax.plot(t, q, label=describe(_S, "link_angle").label)
        ax.axhline(0.0, color="k", lw=0.8, ls=":", label="reference θ_r = 0")
        ax.set_xlabel("time t [s]")
        ax.set_ylabel("position [rad]")
        ax.legend(loc="lower right")
    with figure(paths[1], (6.4, 4.4), f"Fig. 8: joint torsion phase portrait\n{case}") as fig:
        ax = fig.add_subplot()
        ax.plot(x, xd, color="tab:blue")
        _mark_ends(ax, x, xd)
        ax.set_xlabel(axis_label(_S, "torsion"))
        ax.set_ylabel(axis_label(_S, "torsion_velocity"))
        ax.legend(loc="upper right")
    with figure(paths[2], (6.4, 4.4), f"Torque–torsion loop τ(x)\n{case}") as fig:
        ax = fig.add_subplot()
        ax.plot(x, tau, color="tab:purple")
        _mark_ends(ax, x, tau)
        ax.set_xlabel(axis_label(_S, "torsion"))
        ax.set_ylabel(axis_label("plant/joint_torque", "torsion"))
        ax.legend(loc="upper left")
    observer = f"Virtual torsion sensor: observer r against τ\n{case}"
    with figure(paths[3], (6.4, 4.0), observer) as fig:
        ax = fig.add_subplot()
        ax.plot(t, tau, label=describe("plant/joint_torque", "torsion").label)
        ax.plot(t, r, ls="--", label=describe("controller/internals", "r").label)
        ax.set_xlabel("time t [s]")
        ax.set_ylabel("torque [N·m]")
        ax.legend(loc="lower right")
    return paths


def smc_overview(
    traj: Trajectory,
    out_dir: Path,
    characteristics: Sequence[tuple[object, str, str]],
    reached: np.ndarray,
    segments: Sequence[tuple[int, str, str]],
    title: str,
) -> list[Path]:
    """SMC Fig. 3/4 panels in ``smc_overview.png``: (a) states, (b) command v, (c) delivered u
    against time, (d) the operating points (v, u) coloured by the segment they lie on, over
    the ``characteristics`` ``(hysteresis, style, label)``; ``segments`` = ``(code, name,
    colour)``, ``reached`` the segment code of each applied command (rows 1..n)."""
    t = traj.time
    v = traj.channel(COMMAND_GROUP, "actuator")
    u = traj.channel(_S, "u")
    vv = traj.channel("hysteresis/memory", ACTUATOR_OPERATING_POINT[0])[1:]
    uu = traj.channel("hysteresis/memory", ACTUATOR_OPERATING_POINT[1])[1:]
    path = Path(out_dir) / "smc_overview.png"
    with figure(path, (11.5, 8.0), title) as fig:
        grid = fig.add_gridspec(3, 2, width_ratios=[1.15, 1])
        ax = fig.add_subplot(grid[0, 0])
        ax.plot(t, traj.channel(_S, "angle"), label=axis_label(_S, "angle"))
        ax.plot(t, traj.channel(_S, "velocity"), label=axis_label(_S, "velocity"))
        ax.set_title("(a) states")
        ax.set_ylabel("x1 [rad], x2 [rad/s]")
        ax.legend(loc="lower right")
        top = ax
        ax = fig.add_subplot(grid[1, 0], sharex=top)
        ax.plot(t[:-1], v[:-1], lw=0.8, color="tab:orange")
        ax.set_title("(b) command v")
        ax.set_ylabel("v [N·m]")
        ax = fig.add_subplot(grid[2, 0], sharex=top)
        ax.plot(t[1:], u[1:], lw=0.8, color="tab:green")
        ax.set_title("(c) delivered u = f(v)")
        ax.set_ylabel("u [N·m]")
        ax.set_xlabel("time t [s]")
        ax = fig.add_subplot(grid[:, 1])
        corners = [c.corners for c, _, _ in characteristics]
        lo = min(float(vv.min()), *(c["P4"][0] for c in corners)) - 0.3
        hi = max(float(vv.max()), *(c["P3"][0] for c in corners)) + 0.3
        for h, style, label in characteristics:
            pv, pu = h.boundary_polyline(lo, hi)
            ax.plot(pv, pu, style, color="0.45", lw=1, label=label)
        for code, name, color in segments:
            sel = reached == code
            if sel.any():
                ax.plot(
                    vv[sel], uu[sel], ".", ms=3, color=color, label=f"{name} ({sel.mean():.0%})"
                )
        ax.set_title("(d) operating points (v, u) of the actuator")
        ax.set_xlabel("actuator input v [N·m]")
        ax.set_ylabel("actuator output u [N·m]")
        ax.legend(loc="upper left", markerscale=3, title="segment (share of steps)")
    return [path]
