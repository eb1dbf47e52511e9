"""The SMC paper's "extended" piecewise-linear hysteresis (Section 2.1, Fig. 2).

Command ``v`` → delivered input ``u``. Four lines bound a quadrilateral ``A`` in the (v, u) plane::

    top     u = m_t v + c_t          bottom  u = m_b v + c_b
    right   u = m_r (v − c_r)        left    u = m_l (v − c_l)

with corners (``P_k = (v_k, u_k)``)::

    P1 = left ∩ top      v1 = (m_l c_l + c_t) / (m_l − m_t)      upper-left
    P2 = right ∩ bottom  v2 = (m_r c_r + c_b) / (m_r − m_b)      lower-right
    P3 = right ∩ top     v3 = (m_r c_r + c_t) / (m_r − m_t)      upper-right
    P4 = left ∩ bottom   v4 = (m_l c_l + c_b) / (m_l − m_b)      lower-left

Outside ``[v4, v3]`` the characteristic is single valued: the outer half-lines
``s: u = m_s v + c_s`` (v ≥ v3) and ``i: u = m_i v + c_i`` (v ≤ v4), with ``c_s = u3 − m_s v3``,
``c_i = u4 − m_i v4`` (continuous at P3, P4). They are reversible: an input reversal on ``s``
runs back along ``s`` to P3, then along the top.

Motion (eqs. 3–6). From ``(v_k, u_k) ∈ A``:

* rising input: along ``u = m_b v + c_u`` (``c_u = u_k − m_b v_k``) until it meets the right line
  at ``v_u = (m_r c_r + c_u)/(m_r − m_b)``; if ``v_u > v3`` the line has left ``A`` through the top
  first (possible only when ``m_b > m_t``), at ``v_h = (c_t − c_u)/(m_b − m_t)``. Then along that
  boundary to P3, then along ``s``.
* falling input: along ``u = m_t v + c_d`` (``c_d = u_k − m_t v_k``) until the left line at
  ``v_d = (m_l c_l + c_d)/(m_l − m_t)``; if ``v_d < v4`` it meets the bottom first (possible only
  when ``m_t > m_b``, e.g. the default reading), at ``v_b = (c_b − c_d)/(m_t − m_b)``. Then along
  that boundary to P4, then along ``i``.

Why those are the only cases: along the rising line ``r_b = u − m_b v − c_b`` is constant (it
never crosses the bottom, and meets the right line at or above P2), ``r_r = u − m_r(v − c_r)``
decreases (``m_r > m_b``) so the right line is always reached, and ``r_t = u − m_t v − c_t`` grows
only if ``m_b > m_t``. The falling case is the mirror image. Hence ``A ∪ s ∪ i`` is invariant.

Rising inputs therefore ride the lower/right boundary (i → bottom → right → s) and falling inputs
the upper/left one (s → top → left → i): the loop is **counter-clockwise** in (v, u), so
``∮ u dv = −area(A)`` over a major cycle. Minor loops do not close unless ``m_t = m_b`` (a
rise–fall–rise inside ``A`` shifts ``u`` by ``(m_b − m_t)·(fall length)``): the model has no
wiping-out property.

Each step ``v_k → v`` is taken as monotone and evaluated in closed form, however many segments
it crosses, so one big step equals many small ones. State: ``[v, u]``.

Remark 2.1 special cases: :meth:`ExtendedHysteresis.backlash` (``m_t = m_b = 0``, ``m_r = m_l``,
``|c_t|, |c_b|`` large) and :meth:`ExtendedHysteresis.dead_zone` (``c_t = c_b = m_t = m_b = 0``;
the quadrilateral degenerates to the segment ``[c_l, c_r]`` of the v axis).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from . import kernels as K
from .base import HysteresisOperator, require
from .layout import pack, record

__all__ = ["FALLING_BOUNDARY", "RISING_BOUNDARY", "ExtendedHysteresis", "Segment", "SegmentLine"]


class Segment(enum.IntEnum):
    """Part of the characteristic a state lies on (or will move along)."""

    INTERIOR = 0
    BOTTOM = 1
    RIGHT = 2
    TOP = 3
    LEFT = 4
    OUTER_S = 5
    OUTER_I = 6


RISING_BOUNDARY = (Segment.OUTER_I, Segment.BOTTOM, Segment.RIGHT, Segment.OUTER_S)
FALLING_BOUNDARY = (Segment.OUTER_S, Segment.TOP, Segment.LEFT, Segment.OUTER_I)


@dataclass(frozen=True)
class SegmentLine:
    """A boundary segment written as ``u = slope·v + intercept`` for ``v ∈ [v_min, v_max]``.

    ``paper_m``, ``paper_c`` are the paper's parameters ``(m_j, c_j)`` of the same line: for
    t, b, s, i ``u = m_j v + c_j``; for r, l ``u = m_k (v − c_k)`` (``c_k`` is a v-intercept).
    """

    segment: Segment
    slope: float
    intercept: float
    v_min: float
    v_max: float
    paper_m: float
    paper_c: float

    def u_at(self, v: float | np.ndarray) -> float | np.ndarray:
        """Output on the (extended) line at input ``v``."""
        return self.slope * v + self.intercept

    def v_at(self, u: float | np.ndarray) -> float | np.ndarray:
        """Input at which the (extended) line delivers ``u``; NaN on a flat line.

        This is the paper's equivalent-control input for ``u = −w/r``:
        ``v_e^(j) = −(c_j + w/r)/m_j`` (t, b, s, i) and ``v_e^(k) = c_k − w/(r m_k)`` (r, l).
        """
        if self.slope == 0.0:
            return np.full_like(np.asarray(u, dtype=float), np.nan)[()]
        return (u - self.intercept) / self.slope

    def contains(self, v: float) -> bool:
        """``v_min ≤ v ≤ v_max``."""
        return self.v_min <= v <= self.v_max


@dataclass(frozen=True)
class ExtendedHysteresis(HysteresisOperator):
    """Extended hysteresis ``u = Φ_H[v]``; defaults are the reference sheet's reading of the paper.

    Parameters are the paper's: slopes ``m_t, m_b ≥ 0`` (top, bottom), ``m_r, m_l`` (right, left,
    each above both ``m_t`` and ``m_b``), intercepts ``c_t, c_b`` (u-intercepts) and ``c_r, c_l``
    (v-intercepts), outer slopes ``m_s, m_i > 0``. ``m_s = None`` (the default) means "equal to
    ``m_r``" and stays so under ``dataclasses.replace`` (``replace(h, m_r=6)`` moves ``m_s`` with
    it); likewise ``m_i`` and ``m_l``. :attr:`slope_s`, :attr:`slope_i` are the slopes in effect.
    State ``[v, u]``.
    """

    m_r: float = 5.0
    m_l: float = 8.0
    m_t: float = 0.7
    m_b: float = 0.5
    c_t: float = 1.0
    c_r: float = 1.0
    c_b: float = -1.0
    c_l: float = -1.0
    m_s: float | None = None
    m_i: float | None = None

    def __post_init__(self) -> None:
        name = "ExtendedHysteresis"
        values = {
            "m_r": self.m_r,
            "m_l": self.m_l,
            "m_t": self.m_t,
            "m_b": self.m_b,
            "c_t": self.c_t,
            "c_r": self.c_r,
            "c_b": self.c_b,
            "c_l": self.c_l,
            "m_s": self.m_r if self.m_s is None else self.m_s,
            "m_i": self.m_l if self.m_i is None else self.m_i,
        }
        for key, value in values.items():
            require(
                isinstance(value, (int, float)) and math.isfinite(value),
                f"{name}: {key} must be a finite number, got {key}={value!r}",
            )
        m_t, m_b = self.m_t, self.m_b
        require(
            m_t >= 0 and m_b >= 0,
            f"{name}: need top/bottom slopes m_t >= 0 and m_b >= 0, got m_t={m_t}, m_b={m_b}",
        )
        for key in ("m_r", "m_l"):
            m = values[key]
            require(
                m > m_t and m > m_b,
                f"{name}: side slope {key} must exceed m_t and m_b, got {key}={m}, "
                f"m_t={m_t}, m_b={m_b}",
            )
        for key in ("m_s", "m_i"):
            require(
                values[key] > 0,
                f"{name}: outer slope {key} must be > 0, got {key}={values[key]}",
            )
        fields = pack(self, {"m_s": values["m_s"], "m_i": values["m_i"]})
        geometry = [0.0] * len(K.EXTENDED_DERIVED)
        K.extended_geometry(fields, geometry)
        derived = dict(zip(K.EXTENDED_DERIVED, geometry, strict=True))
        v1, v2, v3, v4 = derived["v1"], derived["v2"], derived["v3"], derived["v4"]
        corners = f"v1={v1:.6g}, v2={v2:.6g}, v3={v3:.6g}, v4={v4:.6g}"
        failures = [
            msg
            for ok, msg in (
                (v1 < v3, "top must run left to right from P1 to P3: need v1 < v3"),
                (v4 < v2, "bottom must run left to right from P4 to P2: need v4 < v2"),
                (v4 <= v1, "P4 must not lie above P1 on the left line: need v4 <= v1"),
                (v2 <= v3, "P2 must not lie above P3 on the right line: need v2 <= v3"),
            )
            if not ok
        ]
        require(
            not failures,
            f"{name}: lines do not form a quadrilateral (corners out of order): "
            + "; ".join(failures)
            + f"; got {corners}",
        )
        bad = {k: v for k, v in derived.items() if not math.isfinite(v)}
        require(
            not bad,
            f"{name}: derived corners/intercepts overflow float64 "
            f"({', '.join(f'{k}={v}' for k, v in bad.items())}); scale the slopes and "
            "intercepts down",
        )
        for key, value in derived.items():
            object.__setattr__(self, "_" + key, value)
        object.__setattr__(self, "params_vector", (*fields, *geometry))

    @property
    def slope_s(self) -> float:
        """Slope of the outer half-line s in effect (``m_s``, or ``m_r`` when ``m_s`` is None)."""
        return float(self.m_r if self.m_s is None else self.m_s)

    @property
    def slope_i(self) -> float:
        """Slope of the outer half-line i in effect (``m_i``, or ``m_l`` when ``m_i`` is None)."""
        return float(self.m_l if self.m_i is None else self.m_i)

    # ----------------------------------------------------------------------------- constructors
    @classmethod
    def backlash(
        cls, slope: float = 1.0, c_r: float = 0.5, c_l: float = -0.5, u_max: float = 1e6
    ) -> ExtendedHysteresis:
        """Backlash (Remark 2.1): ``m_t = m_b = 0``, ``m_r = m_l = m_s = m_i = slope``.

        While ``|u| < u_max`` (top ``u = u_max``, bottom ``u = −u_max``) it is exactly
        ``u⁺ = max(slope (v − c_r), min(slope (v − c_l), u⁻))``.
        """
        return cls(
            m_r=slope,
            m_l=slope,
            m_t=0.0,
            m_b=0.0,
            c_t=u_max,
            c_r=c_r,
            c_b=-u_max,
            c_l=c_l,
            m_s=slope,
            m_i=slope,
        )

    @classmethod
    def dead_zone(
        cls, m_s: float = 1.0, m_i: float = 1.0, c_r: float = 0.5, c_l: float = -0.5
    ) -> ExtendedHysteresis:
        """Dead zone (Remark 2.1): ``c_t = c_b = m_t = m_b = 0``; memoryless::

        u = m_s (v − c_r) for v ≥ c_r,   0 for c_l ≤ v ≤ c_r,   m_i (v − c_l) for v ≤ c_l.
        """
        return cls(
            m_r=m_s, m_l=m_i, m_t=0.0, m_b=0.0, c_t=0.0, c_r=c_r, c_b=0.0, c_l=c_l, m_s=m_s, m_i=m_i
        )

    # ----------------------------------------------------------------------------- geometry
    @property
    def corners(self) -> dict[str, tuple[float, float]]:
        """``{"P1": (v1, u1), ..., "P4": (v4, u4)}``."""
        return {
            "P1": (self._v1, self._u1),
            "P2": (self._v2, self._u2),
            "P3": (self._v3, self._u3),
            "P4": (self._v4, self._u4),
        }

    @property
    def c_s(self) -> float:
        """Intercept of the outer half-line s: ``u3 − m_s v3``."""
        return self._c_s

    @property
    def c_i(self) -> float:
        """Intercept of the outer half-line i: ``u4 − m_i v4``."""
        return self._c_i

    @property
    def area(self) -> float:
        """Area of the quadrilateral (shoelace over P4, P2, P3, P1)."""
        p = [self.corners[k] for k in ("P4", "P2", "P3", "P1")]
        s = sum(p[j][0] * p[(j + 1) % 4][1] - p[(j + 1) % 4][0] * p[j][1] for j in range(4))
        return 0.5 * s

    def line(self, segment: Segment) -> SegmentLine:
        """Slope/intercept (``u = m v + c``), v-range and paper parameters of a boundary segment."""
        seg = Segment(segment)
        inf = math.inf
        table = {
            Segment.TOP: (self.m_t, self.c_t, self._v1, self._v3, self.m_t, self.c_t),
            Segment.BOTTOM: (self.m_b, self.c_b, self._v4, self._v2, self.m_b, self.c_b),
            Segment.RIGHT: (self.m_r, -self.m_r * self.c_r, self._v2, self._v3, self.m_r, self.c_r),
            Segment.LEFT: (self.m_l, -self.m_l * self.c_l, self._v4, self._v1, self.m_l, self.c_l),
            Segment.OUTER_S: (self.slope_s, self._c_s, self._v3, inf, self.slope_s, self._c_s),
            Segment.OUTER_I: (self.slope_i, self._c_i, -inf, self._v4, self.slope_i, self._c_i),
        }
        if seg not in table:
            raise ValueError("ExtendedHysteresis.line: the interior is not a line")
        m, c, lo, hi, pm, pc = table[seg]
        return SegmentLine(seg, float(m), float(c), float(lo), float(hi), float(pm), float(pc))

    def lines(self) -> dict[Segment, SegmentLine]:
        """:meth:`line` for every boundary segment."""
        return {s: self.line(s) for s in Segment if s is not Segment.INTERIOR}

    def boundary_inverse(self, u: float, branch: str = "rising") -> float:
        """Input ``v`` at which the rising (i → b → r → s) or falling (s → t → l → i) boundary
        delivers ``u``: the first such ``v`` met when moving along the branch (smallest for
        rising, largest for falling, which matters only on a flat segment)."""
        if branch == "rising":
            if u <= self._u4:
                return self._v4 + (u - self._u4) / self.slope_i
            if u <= self._u2 and self.m_b > 0:
                return (u - self.c_b) / self.m_b
            if u <= self._u3:
                return self.c_r + u / self.m_r
            return self._v3 + (u - self._u3) / self.slope_s
        if branch == "falling":
            if u >= self._u3:
                return self._v3 + (u - self._u3) / self.slope_s
            if u >= self._u1 and self.m_t > 0:
                return (u - self.c_t) / self.m_t
            if u >= self._u4:
                return self.c_l + u / self.m_l
            return self._v4 + (u - self._u4) / self.slope_i
        raise ValueError(f"boundary_inverse: branch must be 'rising' or 'falling', got {branch!r}")

    def inverse(self, u: float, segment: Segment) -> float:
        """Input ``v`` delivering ``u`` on ``segment``; raises if it falls outside its v-range."""
        ln = self.line(segment)
        v = float(ln.v_at(u))
        tol = self._tol / max(1.0, ln.slope)
        if not (ln.v_min - tol <= v <= ln.v_max + tol):
            raise ValueError(
                f"ExtendedHysteresis.inverse: u={u} is reached on {Segment(segment).name} at "
                f"v={v}, outside its range [{ln.v_min}, {ln.v_max}]"
            )
        return v

    def boundary_polyline(self, v_lo: float, v_hi: float) -> tuple[np.ndarray, np.ndarray]:
        """The closed major loop from ``v_lo ≤ v4`` to ``v_hi ≥ v3`` and back (for plots)."""
        v = np.array([v_lo, self._v4, self._v2, self._v3, v_hi, self._v3, self._v1, self._v4, v_lo])
        u = np.array(
            [
                self.slope_i * v_lo + self._c_i,
                self._u4,
                self._u2,
                self._u3,
                self.slope_s * v_hi + self._c_s,
                self._u3,
                self._u1,
                self._u4,
                self.slope_i * v_lo + self._c_i,
            ]
        )
        return v, u

    # ----------------------------------------------------------------------------- state queries
    def state(self, v: float, u: float) -> np.ndarray:
        """A memory ``[v, u]``; raises :class:`InvalidParameterError` if it is not admissible."""
        s = np.array(record(K.EXTENDED_MEMORY, v=v, u=u))
        require(self.is_admissible(s), f"ExtendedHysteresis: state (v={v}, u={u}) not admissible")
        return s

    def is_admissible(self, state: np.ndarray, tol: float | None = None) -> bool:
        """Whether ``(v, u)`` lies in ``closure(A) ∪ s ∪ i`` (within ``tol``)."""
        v, u = float(state[K.EX_MEM_V]), float(state[K.EX_MEM_U])
        tol = self._tol * max(1.0, abs(v)) if tol is None else tol
        if v > self._v3:
            return abs(u - (self.slope_s * v + self._c_s)) <= tol
        if v < self._v4:
            return abs(u - (self.slope_i * v + self._c_i)) <= tol
        return (
            u <= self.m_t * v + self.c_t + tol
            and u >= self.m_b * v + self.c_b - tol
            and u >= self.m_r * (v - self.c_r) - tol
            and u <= self.m_l * (v - self.c_l) + tol
        )

    def segment(self, state: np.ndarray) -> Segment:
        """Segment the state lies on (geometric, within a small tolerance).

        A corner is reported as the segment that follows it along the boundary: P2 → RIGHT,
        P3 → OUTER_S, P1 → LEFT, P4 → OUTER_I.
        """
        memory = np.asarray(state, dtype=float)[None, : self.state_size]
        return Segment(int(self.segments(memory)[0]))

    def segment_after(self, v: float, state: np.ndarray) -> Segment:
        """Segment the state moves along on arriving at ``v`` (pure).

        Pieces are half-open in the direction of motion, so a point reached exactly at a
        breakpoint is reported on the piece that follows it: rising to ``v_u`` → RIGHT, to ``v3``
        → OUTER_S. With ``v`` equal to the memory's input this is :meth:`segment`.
        """
        v0, u0 = float(state[K.EX_MEM_V]), float(state[K.EX_MEM_U])
        if v == v0:
            return self.segment(state)
        if v > v0:
            return self._rise(v0, u0, float(v))[1]
        return self._fall(v0, u0, float(v))[1]

    # ----------------------------------------------------------------------------- interface
    @property
    def state_size(self) -> int:
        return len(K.EXTENDED_MEMORY)

    @property
    def memory_names(self) -> tuple[str, ...]:
        return K.EXTENDED_MEMORY

    def initial_state(self, u0: float = 0.0) -> np.ndarray:
        """Virgin memory at input ``v = u0``: on s or i outside ``[v4, v3]``, else the midpoint of
        A's vertical extent at ``v`` (``(0, 0)`` for the default parameters)."""
        v = float(u0)
        if v >= self._v3:
            u = self.slope_s * v + self._c_s
        elif v <= self._v4:
            u = self.slope_i * v + self._c_i
        else:
            lo = max(self.m_b * v + self.c_b, self.m_r * (v - self.c_r))
            hi = min(self.m_t * v + self.c_t, self.m_l * (v - self.c_l))
            u = 0.5 * (lo + hi)
        return np.array(record(K.EXTENDED_MEMORY, v=v, u=u))

    def output(self, u: float, state: np.ndarray) -> float:
        return K.extended_output(self.params_vector, state, u)

    def advance(self, u: float, state: np.ndarray) -> np.ndarray:
        out = np.array(state, dtype=float)
        K.extended_advance(self.params_vector, out, u)
        return out

    def step_knots(self, u: float, state: np.ndarray) -> np.ndarray:
        """Inputs strictly between the memory's input and ``u`` where the path changes segment,
        in the order they are met."""
        v0, u0, v = float(state[K.EX_MEM_V]), float(state[K.EX_MEM_U]), float(u)
        if v == v0:
            return np.zeros(0)
        knots = self._rise_knots(v0, u0) if v > v0 else self._fall_knots(v0, u0)
        lo, hi = min(v0, v), max(v0, v)
        return np.array(sorted((k for k in knots if lo < k < hi), reverse=v < v0))

    # ----------------------------------------------------------------------------- closed form
    def _rise_start(self, v0: float, u0: float) -> tuple[float, float, Segment]:
        c_u, v_hit, boundary = K.extended_rise_start(self.params_vector, v0, u0)
        return c_u, v_hit, Segment(boundary)

    def _fall_start(self, v0: float, u0: float) -> tuple[float, float, Segment]:
        c_d, v_hit, boundary = K.extended_fall_start(self.params_vector, v0, u0)
        return c_d, v_hit, Segment(boundary)

    def _rise_knots(self, v0: float, u0: float) -> list[float]:
        if v0 >= self._v3:
            return []
        _, v_hit, _ = self._rise_start(v0, u0)
        return [self._v4, v_hit, self._v3] if v0 < self._v4 else [v_hit, self._v3]

    def _fall_knots(self, v0: float, u0: float) -> list[float]:
        if v0 <= self._v4:
            return []
        _, v_hit, _ = self._fall_start(v0, u0)
        return [self._v3, v_hit, self._v4] if v0 > self._v3 else [v_hit, self._v4]

    def _rise(self, v0: float, u0: float, v: float) -> tuple[float, Segment]:
        """Closed-form rising move ``v0 → v ≥ v0``: output and the piece containing ``v``."""
        y, seg = K.extended_rise(self.params_vector, v0, u0, v)
        return y, Segment(seg)

    def _fall(self, v0: float, u0: float, v: float) -> tuple[float, Segment]:
        """Closed-form falling move ``v0 → v ≤ v0``: output and the piece containing ``v``."""
        y, seg = K.extended_fall(self.params_vector, v0, u0, v)
        return y, Segment(seg)

    def segments(self, states: np.ndarray) -> np.ndarray:
        """:meth:`segment` of each row of ``states`` (an int array of :class:`Segment` values).

        The first test that holds wins: on s (``v ≥ v3``), on i (``v ≤ v4``), on the right,
        left, bottom, top line (each within ``tol·max(1, |v|)``, side lines scaled by their
        slope), else the interior.
        """
        states = np.asarray(states, dtype=float).reshape(-1, self.state_size)
        v, u = states[:, K.EX_MEM_V], states[:, K.EX_MEM_U]
        tol = self._tol * np.maximum(1.0, np.abs(v))
        tests = [
            (v >= self._v3 - tol) & (np.abs(u - self._u3 - self.slope_s * (v - self._v3)) <= tol),
            (v <= self._v4 + tol) & (np.abs(u - self._u4 - self.slope_i * (v - self._v4)) <= tol),
            np.abs(u - self.m_r * (v - self.c_r)) <= tol * self.m_r,
            np.abs(u - self.m_l * (v - self.c_l)) <= tol * self.m_l,
            np.abs(u - self.m_b * v - self.c_b) <= tol,
            np.abs(u - self.m_t * v - self.c_t) <= tol,
        ]
        order = [Segment.OUTER_S, Segment.OUTER_I, Segment.RIGHT, Segment.LEFT, Segment.BOTTOM,
                 Segment.TOP]  # fmt: skip
        return np.select(tests, [int(g) for g in order], int(Segment.INTERIOR)).astype(int)

    def describe(self) -> dict[str, float | str]:
        out = super().describe()
        out.update({"v1": self._v1, "v2": self._v2, "v3": self._v3, "v4": self._v4})
        out.update({"c_s": self._c_s, "c_i": self._c_i})
        out.update({"m_s": self.slope_s, "m_i": self.slope_i})
        return out
