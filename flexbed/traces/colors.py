"""Series colours of the trace views."""

from __future__ import annotations

__all__ = ["PALETTE", "series_colors"]

#: Series colours (matplotlib's tab10, distinct on the viewer's dark background).
PALETTE = (
    (31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
    (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207),
)  # fmt: skip


def series_colors(layout) -> dict[str, list[tuple[int, int, int]]]:
    """Each display entity's series colours: one running palette index over the plots, so
    that the series of one plot (at most ``MAX_SERIES`` < 10) and of neighbouring plots shown
    together in a paper figure differ."""
    out: dict[str, list[tuple[int, int, int]]] = {}
    k = 0
    for plot in layout.plots:
        for path in plot.entities:
            n = len(layout.entities[path][1])
            out[path] = [PALETTE[(k + i) % len(PALETTE)] for i in range(n)]
            k += n
    return out
