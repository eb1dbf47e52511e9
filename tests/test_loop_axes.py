"""The loop plots' axes: round ticks inside the frame, and a frame that any finite signal can be
drawn in (constant, subnormal, huge)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexbed.traces.loops import MIN_SPAN_ABS, LoopFrame, nice_ticks


@pytest.mark.parametrize(
    "values",
    [
        np.array([0.0, 1.0]),
        np.array([-3.2, 7.5]),
        np.array([2.0, 2.0]),  # constant
        np.array([0.0, 0.0]),
        np.array([1e-308, 1e-308 + 5e-324]),  # a span of one subnormal step
        np.array([0.0, 4e-320]),
        np.array([1e300, 1.5e300]),
        np.array([1e-12, 1.0000001e-12]),
    ],
)
def test_every_finite_signal_gets_a_frame_with_round_ticks(values):
    frame = LoopFrame.around(values, values)
    lo, hi = frame.x0, frame.x1
    assert lo <= values.min() and values.max() <= hi and hi - lo >= MIN_SPAN_ABS
    ticks, decimals = nice_ticks(lo, hi)
    step = ticks[1] - ticks[0]
    slack = 1e-6 * step  # a tick on an edge, to rounding
    assert 3 <= len(ticks) <= 11 and np.all((ticks >= lo - slack) & (ticks <= hi + slack))
    assert math.isfinite(step) and step > 0 and decimals >= 0
    assert f"{ticks[1]:.{decimals}f}" != f"{ticks[2]:.{decimals}f}"  # the labels differ


def test_a_signal_with_a_real_span_is_padded_by_five_percent():
    frame = LoopFrame.around(np.array([1.0, 3.0]), np.array([0.0, 1.0]))
    assert (frame.x0, frame.x1) == pytest.approx((0.9, 3.1))
    assert (frame.y0, frame.y1) == pytest.approx((-0.05, 1.05))
