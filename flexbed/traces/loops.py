"""Loops (one channel against another) drawn with real axes in a 2D view.

Rerun has no x–y plot view: a loop is a static ``LineStrips2D`` mapped into a fixed box
(:class:`LoopFrame`), with a frame, grid, ticks and labels in the data's units, and its
current point on the timelines so that the time cursor moves it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexbed.traces.channels import axis_label
from flexbed.traces.recording import Loop2D
from flexbed.traces.rrd import rr, time_indexes

__all__ = ["LOOP_BOUNDS", "LOOP_H", "LOOP_W", "LoopFrame", "log_loops", "nice_ticks"]

#: A loop is drawn in a box of this size (2D view units; y grows downwards in Rerun).
LOOP_W, LOOP_H = 1.6, 1.0
#: The current point of a loop is logged at most this many times over a run.
LOOP_CURSOR_POINTS = 4000


def nice_ticks(lo: float, hi: float, n: int = 5) -> tuple[np.ndarray, int]:
    """About ``n`` (at least 3) round tick values in ``[lo, hi]`` and the decimals that print
    them (steps 1, 2, 2.5 or 5 times a power of ten)."""
    mag = 10.0 ** np.floor(np.log10((hi - lo) / max(1, n)))
    best: tuple[float, np.ndarray, float] | None = None
    for step in mag * np.array([0.5, 1.0, 2.0, 2.5, 5.0, 10.0]):
        ticks = np.arange(np.ceil(lo / step - 1e-9) * step, hi + step * 1e-9, step)
        score = abs(len(ticks) - n) + (10 if len(ticks) < 3 else 0)
        if best is None or score < best[0]:
            best = (score, ticks, step)
    assert best is not None
    _, ticks, step = best
    ticks = np.where(np.abs(ticks) < 1e-9 * step, 0.0, ticks)  # no "-0"
    decimals = max(0, int(-np.floor(np.log10(step) + 1e-9)))
    if step * 10.0**decimals % 1 > 1e-6:  # 2.5 × 10^k needs one more decimal
        decimals += 1
    return ticks, decimals


#: The narrowest span a loop's axis is drawn over: relative to its values, and absolute (a span
#: of subnormal numbers would make tick steps that have no decimal representation).
MIN_SPAN_REL, MIN_SPAN_ABS = 1e-9, 1e-30


def _padded(v: np.ndarray) -> tuple[float, float]:
    """``[min, max]`` of ``v`` widened by 5 % of its span; a span narrower than
    ``max(MIN_SPAN_REL · |v|max, MIN_SPAN_ABS)`` (a constant signal) is drawn as its middle
    ± ``max(5 % of |v|max, 1e-9)``."""
    lo, hi = float(np.min(v)), float(np.max(v))
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return -1.0, 1.0
    size = max(abs(lo), abs(hi))
    narrowest = max(MIN_SPAN_REL * size, MIN_SPAN_ABS)
    if hi - lo < narrowest:  # constant or nearly: centred, ±5 % of the value (or the floor)
        mid = 0.5 * (lo + hi)
        half = max(0.05 * size, 1e-9)
        return mid - half, mid + half
    pad = 0.05 * (hi - lo)
    return lo - pad, hi + pad


@dataclass(frozen=True)
class LoopFrame:
    """Maps data ``(x, y)`` into the loop's box: x ∈ [x0, x1] → [0, LOOP_W], y ∈ [y0, y1] →
    [0, −LOOP_H] (negated: Rerun's 2D y axis points down)."""

    x0: float
    x1: float
    y0: float
    y1: float

    @classmethod
    def around(cls, x: np.ndarray, y: np.ndarray) -> LoopFrame:
        return cls(*_padded(x), *_padded(y))

    def map(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        px = (np.asarray(x) - self.x0) / (self.x1 - self.x0) * LOOP_W
        py = -(np.asarray(y) - self.y0) / (self.y1 - self.y0) * LOOP_H
        return np.column_stack([px, py])


LOOP_BOUNDS = ((-0.42, LOOP_W + 0.12), (-LOOP_H - 0.2, 0.24))


def log_loops(rec, loops: tuple[Loop2D, ...], traj) -> list[str]:
    """Each :class:`Loop2D` of ``traj`` as a static strip in a box with ticked, labelled axes
    (real units), and its current point on the timelines; returns the names logged."""
    logged = []
    for lp in loops:
        if len(traj) < lp.start + 2:
            continue
        stride = max(1, len(traj) // 20_000)  # enough points for a loop on screen
        x = np.asarray(traj.channel(*lp.x)[lp.start :: stride])
        y = np.asarray(traj.channel(*lp.y)[lp.start :: stride])
        frame = LoopFrame.around(x, y)
        entity = f"loops/{lp.name}"
        rec.log(
            entity,
            rr.LineStrips2D([frame.map(x, y)], radii=[0.004], colors=[[240, 190, 60]]),
            static=True,
        )
        _log_axes(rec, entity, frame, axis_label(*lp.x), axis_label(*lp.y))
        every = max(1, len(traj) // LOOP_CURSOR_POINTS)
        rows = np.arange(lp.start, len(traj), every)
        cx = np.asarray(traj.channel(*lp.x))[rows]
        cy = np.asarray(traj.channel(*lp.y))[rows]
        rec.send_columns(
            f"{entity}/current",
            indexes=time_indexes(np.asarray(traj.time)[rows], np.asarray(traj.step)[rows]),
            columns=rr.Points2D.columns(positions=frame.map(cx, cy)),
        )
        rec.log(
            f"{entity}/current",
            rr.Points2D.from_fields(radii=[0.025], colors=[[230, 60, 60]]),
            static=True,
        )
        logged.append(lp.name)
    return logged


def _log_axes(rec, entity: str, frame: LoopFrame, xlabel: str, ylabel: str) -> None:
    grey, dim = [150, 150, 150], [70, 70, 70]
    box = [[0, 0], [LOOP_W, 0], [LOOP_W, -LOOP_H], [0, -LOOP_H], [0, 0]]
    rec.log(
        f"{entity}/axes/frame",
        rr.LineStrips2D([box], radii=[0.003], colors=[grey]),
        static=True,
    )
    xt, xd = nice_ticks(frame.x0, frame.x1)
    yt, yd = nice_ticks(frame.y0, frame.y1)
    px = frame.map(xt, np.full_like(xt, frame.y0))[:, 0]
    py = frame.map(np.full_like(yt, frame.x0), yt)[:, 1]
    grid = [[[X, 0], [X, -LOOP_H]] for X in px] + [[[0, Y], [LOOP_W, Y]] for Y in py]
    rec.log(
        f"{entity}/axes/grid", rr.LineStrips2D(grid, radii=[0.0015], colors=[dim]), static=True
    )
    ticks = [[[X, 0], [X, 0.025]] for X in px] + [[[0, Y], [-0.025, Y]] for Y in py]
    rec.log(
        f"{entity}/axes/ticks",
        rr.LineStrips2D(ticks, radii=[0.003], colors=[grey]),
        static=True,
    )
    rec.log(
        f"{entity}/axes/x_ticks",
        rr.Points2D(
            np.column_stack([px, np.full_like(px, 0.07)]),
            radii=[0.0],
            labels=[f"{v:.{xd}f}" for v in xt],
            show_labels=True,
            colors=[grey],
        ),
        static=True,
    )
    rec.log(
        f"{entity}/axes/y_ticks",
        rr.Points2D(
            np.column_stack([np.full_like(py, -0.2), py]),
            radii=[0.0],
            labels=[f"{v:.{yd}f}" for v in yt],
            show_labels=True,
            colors=[grey],
        ),
        static=True,
    )
    rec.log(
        f"{entity}/axes/labels",
        rr.Points2D(
            [[LOOP_W / 2, 0.16], [0.25, -LOOP_H - 0.1]],
            radii=[0.0],
            labels=[f"{xlabel} →", f"↑ {ylabel}"],
            show_labels=True,
            colors=[[220, 220, 220]],
        ),
        static=True,
    )
