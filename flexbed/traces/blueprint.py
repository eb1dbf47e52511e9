"""The layout the viewer opens with: tabs of views, as plain data and as a Rerun blueprint.

:func:`blueprint_spec` describes the layout as plain data (``timeline`` and ``tabs`` =
``[(tab, [view, ...])]``, each view ``{"kind", "name", "entities", "range"}``); it is stored in
the trace (``run/blueprint``) for tools and tests, and :func:`build_blueprint` turns exactly
that description into the ``rerun.blueprint`` objects embedded in the file.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from flexbed.traces.channels import Layout, paper_views
from flexbed.traces.loops import LOOP_BOUNDS
from flexbed.traces.rrd import (
    METADATA_ENTITY,
    STATUS_ENTITY,
    SUMMARY_ENTITY,
    VERDICT_ENTITY,
    rr,
)

__all__ = [
    "BlueprintInputs",
    "blueprint_spec",
    "build_blueprint",
    "packed",
    "rows_of",
    "transient_end",
]


@dataclass(frozen=True)
class BlueprintInputs:
    """What the layout depends on: the channel layout, the scenario (its paper figures),
    the loops and figures logged, extra series entities, whether there are bodies, the end
    of the run [s] (None while unknown); ``overlays[entity]``: target and limit entities drawn
    in every view of that entity; ``verdict``: whether the verdict panel is logged."""

    layout: Layout
    scenario: str = ""
    loops: tuple[str, ...] = ()
    figures: tuple[str, ...] = ()
    extra_series: tuple[str, ...] = ()
    has_bodies: bool = False
    t_end: float | None = None
    overlays: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    verdict: bool = False


def transient_end(t_end: float | None) -> float | None:
    """End of the zoomed 'transient' tab [s]: the first second, or half a shorter run."""
    return None if not t_end else min(1.0, 0.5 * t_end)


def blueprint_spec(inp: BlueprintInputs) -> dict[str, Any]:
    """The layout as plain data: ``timeline`` and ``tabs`` = ``[(tab, [view, ...])]`` with
    each view ``{"kind", "name", "entities", "range"}``; what :func:`build_blueprint` builds."""
    plots = [p for p in inp.layout.plots if p.tab == "signals"]
    state = [p for p in inp.layout.plots if p.tab == "state"]

    def series(title: str, entities, rng=None) -> dict[str, Any]:
        shown: list[str] = []  # targets and limits first: drawn under the signals
        for e in entities:
            shown += [o for o in inp.overlays.get(e, ()) if o not in shown]
        shown += list(entities)
        return {"kind": "timeseries", "name": title, "entities": tuple(shown), "range": rng}

    def text(entity: str, title: str) -> dict[str, Any]:
        return {"kind": "text", "name": title, "entities": (entity,), "range": None}

    def loop(name: str, title: str | None = None) -> dict[str, Any]:
        return {
            "kind": "loop",
            "name": title or name,
            "entities": (f"loops/{name}",),
            "range": None,
        }

    whole = (0.0, inp.t_end)
    tabs: list[tuple[str, list[dict[str, Any]]]] = []
    left = []
    if inp.has_bodies:
        left.append({"kind": "3d", "name": "bodies", "entities": ("world",), "range": None})
    overview = left + [loop(lp) for lp in inp.loops]
    if inp.verdict:
        overview.append(text(VERDICT_ENTITY, "verdict"))
    overview += [series(p.title, p.entities, whole) for p in plots]
    overview += [
        series(f"{e.rsplit('/', 1)[-1]}: external force [N], torque [N·m]", (e,), whole)
        for e in inp.extra_series
    ]
    tabs.append(("overview", overview))
    paper = []
    for fv in paper_views(inp.scenario):
        if fv.loop is not None:
            if fv.loop in inp.loops:
                paper.append(loop(fv.loop, fv.title))
            continue
        try:
            ents = dict.fromkeys(inp.layout.entity_of(g, n) for g, n in fv.channels)
        except KeyError:
            continue
        paper.append(series(fv.title, ents, whole))
    if paper:
        tabs.append(("paper figures", paper))
    t_tr = transient_end(inp.t_end)
    if t_tr:
        tabs.append(
            (
                f"transient (first {t_tr:g} s)",
                [series(p.title, p.entities, (0.0, t_tr)) for p in plots],
            )
        )
    if inp.loops:
        tabs.append(("loops", [loop(lp) for lp in inp.loops]))
    if inp.figures:
        tabs.append(
            (
                "figures",
                [
                    {"kind": "image", "name": f, "entities": (f"figures/{f}",), "range": None}
                    for f in inp.figures
                ],
            )
        )
    if state:
        tabs.append(("MuJoCo state", [series(p.title, p.entities, whole) for p in state]))
    if inp.verdict:
        tabs.append(("run", [text(VERDICT_ENTITY, "verdict"), text(SUMMARY_ENTITY, "run")]))
    else:  # a run still going (or a writer used without an outcome): the raw records
        tabs.append(("run", [text(METADATA_ENTITY, "run"), text(STATUS_ENTITY, "status")]))
    return {"timeline": "sim_time", "tabs": tabs}


def build_blueprint(spec: dict[str, Any], camera=None):
    """The Rerun blueprint of ``spec`` (:func:`blueprint_spec`); ``camera`` frames the 3D view."""
    import rerun.blueprint as rrb

    shared: dict[Any, Any] = {}  # the same range, axis and legend objects in every view

    def timing(lo: float, hi: float | None):
        """The visible time ranges and the time axis of a plot of [lo, hi] (built once per
        range: converting them is most of the cost of a blueprint)."""
        if (lo, hi) not in shared:
            end = (
                rrb.TimeRangeBoundary.absolute(seconds=hi)
                if hi
                else (rrb.TimeRangeBoundary.infinite())
            )
            shared[lo, hi] = (
                rrb.archetypes.VisibleTimeRanges(
                    [
                        rrb.VisibleTimeRange(
                            "sim_time",
                            start=rrb.TimeRangeBoundary.absolute(seconds=lo),
                            end=end,
                        ),
                        rrb.VisibleTimeRange(
                            "step",
                            start=rrb.TimeRangeBoundary.infinite(),
                            end=rrb.TimeRangeBoundary.infinite(),
                        ),
                    ]
                ),
                rrb.TimeAxis(
                    view_range=rr.TimeRange(
                        start=rrb.TimeRangeBoundary.absolute(seconds=lo), end=end
                    )
                ),
            )
        return shared[lo, hi]

    legend = rrb.PlotLegend(corner="RightBottom")

    def view(v: dict[str, Any]):
        kind, name, ents = v["kind"], v["name"], v["entities"]
        if kind == "timeseries":
            ranges, axis = timing(*v["range"])
            return rrb.TimeSeriesView(
                name=name,
                origin="/",
                contents=[f"+ /{e}" for e in ents],
                time_ranges=ranges,
                axis_x=axis,
                plot_legend=legend,
            )
        if kind == "loop":
            (x, y) = LOOP_BOUNDS
            return rrb.Spatial2DView(
                name=name,
                origin=f"/{ents[0]}",
                visual_bounds=rrb.VisualBounds2D(x_range=x, y_range=y),
            )
        if kind == "3d":
            return rrb.Spatial3DView(
                name=name,
                origin="/world",
                eye_controls=camera,
                line_grid=rrb.LineGrid3D(visible=True, spacing=0.1),
            )
        if kind == "image":
            return rrb.Spatial2DView(name=name, origin=f"/{ents[0]}")
        return rrb.TextDocumentView(name=name, origin=f"/{ents[0]}")

    tabs = []
    for title, views in spec["tabs"]:
        if title == "overview":
            side = [view(v) for v in views if v["kind"] in ("3d", "loop")]
            plots = [view(v) for v in views if v["kind"] == "timeseries"]
            texts = [view(v) for v in views if v["kind"] == "text"]
            lefts = [side[0]] if side and views[0]["kind"] == "3d" else []
            loops = side[len(lefts) :]
            if loops:
                lefts.append(rrb.Tabs(*loops))
            shares = [2.0] * len(lefts) + [3.0] * len(texts)  # the verdict reads at a glance
            lefts += texts
            body = packed(rrb, plots, 3 if len(plots) > 4 else 2)
            left = rrb.Vertical(*lefts, row_shares=shares)
            tabs.append(
                rrb.Horizontal(left, body, column_shares=[2, 5], name=title)
                if lefts
                else rrb.Vertical(body, name=title)
            )
        else:
            built = [view(v) for v in views]
            # the transient's time axis needs width for its tick labels: at most 2 columns
            cols = 2 if title.startswith("transient") else (3 if len(built) > 4 else 2)
            tabs.append(packed(rrb, built, cols, name=title))
    return rrb.Blueprint(
        rrb.Tabs(*tabs, active_tab=0),
        rrb.TimePanel(state="collapsed", timeline=spec["timeline"], play_state="following"),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )


def rows_of(n: int, cols: int) -> list[int]:
    """How many views each row holds: ``n`` views in rows of at most ``cols``, as even as
    possible (5 in 3 columns: 3 + 2), so that no grid cell is left empty."""
    if n <= 0:
        return []
    k = -(-n // max(1, cols))
    return [n // k + (1 if i < n % k else 0) for i in range(k)]


def packed(rrb, views: list, cols: int, name: str | None = None):
    """``views`` in full rows (:func:`rows_of`): one Grid when every row is full, else a
    Horizontal per row, stacked (as few containers as possible: a blueprint is sent whole)."""
    widths = rows_of(len(views), cols)
    named = {"name": name} if name is not None else {}
    if len(views) == 1:
        return rrb.Vertical(views[0], **named) if name is not None else views[0]
    if len(set(widths)) == 1:
        return rrb.Grid(*views, grid_columns=widths[0], **named)
    rows, i = [], 0
    for width in widths:
        rows.append(rrb.Horizontal(*views[i : i + width]) if width > 1 else views[i])
        i += width
    return rrb.Vertical(*rows, **named)
