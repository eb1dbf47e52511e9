"""Series colours of the trace views: the same channel has the same colour in every run.

A channel's colour is picked from :data:`PALETTE` by a stable hash (CRC-32) of its group and
name, so it does not depend on which other channels a run records; two channels of one plot
that would share a colour are told apart by moving the later one to the next free colour.
"""

from __future__ import annotations

import zlib

__all__ = ["LIMIT_COLOR", "PALETTE", "TARGET_COLOR", "channel_color_index", "series_colors"]

#: Series colours: matplotlib's tab10 (distinct on the viewer's dark background) without its
#: red, kept for the actuator limits (:data:`LIMIT_COLOR`), and its grey, too close to the
#: half-transparent white of the targets (:data:`TARGET_COLOR`).
PALETTE = (
    (31, 119, 180), (255, 127, 14), (44, 160, 44), (148, 103, 189), (140, 86, 75),
    (227, 119, 194), (188, 189, 34), (23, 190, 207),
)  # fmt: skip
#: A target line: white, half transparent, drawn under the signal that follows it.
TARGET_COLOR = (255, 255, 255, 150)
#: An actuator limit: red.
LIMIT_COLOR = (255, 60, 60)


def channel_color_index(group: str, name: str) -> int:
    """The preferred palette index of channel ``name`` of ``group`` (stable across runs)."""
    return zlib.crc32(f"{group}/{name}".encode()) % len(PALETTE)


def series_colors(layout) -> dict[str, list[tuple[int, int, int]]]:
    """Each display entity's series colours (see the module doc); distinct within a plot
    while it holds at most ``len(PALETTE)`` series."""
    out: dict[str, list[tuple[int, int, int]]] = {}
    for plot in layout.plots:
        used: set[int] = set()
        for path in plot.entities:
            group, names, _ = layout.entities[path]
            colors = []
            for name in names:
                k = channel_color_index(group, name)
                for _ in range(len(PALETTE)):
                    if k not in used:
                        break
                    k = (k + 1) % len(PALETTE)
                used.add(k)
                colors.append(PALETTE[k])
            out[path] = colors
    return out
