"""The scalar maths of every hysteresis operator, written once.

Plain functions over floats and float sequences, in the subset of Python that numba compiles
(no objects, no exceptions, no allocation in the hot functions). The operator classes call them
with their parameter vector (:func:`hysteresis.layout.pack`, a tuple) and their memory (a numpy
array); :mod:`flexbed.sim.compiled` jit-compiles the very same functions for ``backend=compiled``,
so both backends execute one formula, operation for operation, and give the same bits.

Conventions: ``p`` is the parameter vector, laid out as the ``*_LAYOUT`` names say (a tuple
field is its length then its values), and read only through the offsets derived from those
layouts (:func:`hysteresis.layout.offsets`: module-level ints, which numba freezes as
constants); ``s`` the memory (``state_size`` entries), laid out as the ``*_MEMORY`` names say
and read and written through their offsets the same way;
``*_output(p, s, x)`` is the pure output for input ``x``; ``*_advance(p, s, x)`` overwrites
``s`` with the memory after the move (callers that must not mutate pass a copy).
"""

from __future__ import annotations

import math
from math import cbrt  # numba: np.cbrt, the same libm function (flexbed.sim.compiled.jit)

from .layout import offset, offsets

#: Inlined into their compiled callers: they take a function argument (see parallel_output).
INLINE = ("parallel_output",)

# Operator kinds, for the compiled joint-law and actuator programs.
POLYNOMIAL = 0
STOP = 1
PLAY = 2
DAHL = 3
BOUC_WEN = 4
PRANDTL_ISHLINSKII = 5
MAXWELL_SLIP = 6
EXTENDED = 7

POLYNOMIAL_LAYOUT = ("k", "p")
STOP_LAYOUT = ("stiffness", "limit")
PLAY_LAYOUT = ("radius",)
DAHL_LAYOUT = ("sigma", "fc", "alpha")
BOUC_WEN_LAYOUT = ("k", "ratio", "A", "beta", "gamma", "n", "max_substep")
PRANDTL_ISHLINSKII_LAYOUT = ("radii[]", "weights[]")
MAXWELL_SLIP_LAYOUT = ("stiffness[]", "limits[]", "linear_stiffness")
#: The fields, then the derived corners (filled by :func:`extended_geometry`).
EXTENDED_LAYOUT = ("m_r", "m_l", "m_t", "m_b", "c_t", "c_r", "c_b", "c_l", "m_s", "m_i")
EXTENDED_DERIVED = ("v1", "v2", "v3", "v4", "u1", "u2", "u3", "u4", "c_s", "c_i", "tol")

# Where each parameter lives in ``p`` (from the layouts; see the module doc).
POLY_K, POLY_P = offsets(POLYNOMIAL_LAYOUT, "k", "p")
STOP_STIFFNESS, STOP_LIMIT = offsets(STOP_LAYOUT, "stiffness", "limit")
PLAY_RADIUS = offset(PLAY_LAYOUT, "radius")
DAHL_SIGMA, DAHL_FC, DAHL_ALPHA = offsets(DAHL_LAYOUT, "sigma", "fc", "alpha")
BW_K, BW_RATIO, BW_A, BW_BETA, BW_GAMMA, BW_N, BW_MAX_SUBSTEP = offsets(
    BOUC_WEN_LAYOUT, "k", "ratio", "A", "beta", "gamma", "n", "max_substep"
)
#: The radii's length; the radii, the weights' length and the weights follow it.
PI_RADII = offset(PRANDTL_ISHLINSKII_LAYOUT, "radii[]")
#: The stiffnesses' length; the stiffnesses, the limits (length first), then k_0 follow it.
MS_STIFFNESS = offset(MAXWELL_SLIP_LAYOUT, "stiffness[]")
EX_M_R, EX_M_L, EX_M_T, EX_M_B, EX_C_T, EX_C_R, EX_C_B, EX_C_L, EX_M_S, EX_M_I = offsets(
    EXTENDED_LAYOUT, "m_r", "m_l", "m_t", "m_b", "c_t", "c_r", "c_b", "c_l", "m_s", "m_i"
)
#: The derived entries follow the fields (ExtendedHysteresis.params_vector).
EX_DERIVED = len(EXTENDED_LAYOUT)
EX_V1, EX_V2, EX_V3, EX_V4, EX_U1, EX_U2, EX_U3, EX_U4, EX_C_S, EX_C_I, EX_TOL = offsets(
    EXTENDED_DERIVED, "v1", "v2", "v3", "v4", "u1", "u2", "u3", "u4", "c_s", "c_i", "tol",
    start=EX_DERIVED,
)  # fmt: skip


#: Memory layouts (``s``), read and written only through the offsets below: the input (and
#: output or internal variable) at the last advance. Maxwell-slip's element forces are a run of
#: ``n`` entries from ``forces`` on (a memory has no length entry); PI's memory is its ``n``
#: play outputs, from 0.
STOP_MEMORY = ("x", "y")
PLAY_MEMORY = ("y",)
DAHL_MEMORY = ("x", "f")
BOUC_WEN_MEMORY = ("x", "z")
MAXWELL_SLIP_MEMORY = ("x", "forces")
EXTENDED_MEMORY = ("v", "u")
STOP_MEM_X, STOP_MEM_Y = offsets(STOP_MEMORY, "x", "y")
PLAY_MEM_Y = offset(PLAY_MEMORY, "y")
DAHL_MEM_X, DAHL_MEM_F = offsets(DAHL_MEMORY, "x", "f")
BW_MEM_X, BW_MEM_Z = offsets(BOUC_WEN_MEMORY, "x", "z")
MS_MEM_X, MS_MEM_FORCES = offsets(MAXWELL_SLIP_MEMORY, "x", "forces")
EX_MEM_V, EX_MEM_U = offsets(EXTENDED_MEMORY, "v", "u")


# ----------------------------------------------------------------------------- polynomial
def cubic_inverse(k, p, y):
    """The real root of ``p u³ + k u = y`` (``k > 0, p ≥ 0``), Cardano in cancellation-free
    form: ``q = y/(2p)``, ``r = k/(3p)``, ``a = cbrt(|q| + √(q² + r³))``,
    ``u = 2q / (a² + r + r²/a²)`` (for ``r > 1e100``, where ``r³`` overflows, ``y/k`` refined by
    one Newton step)."""
    if p == 0.0:
        return y / k
    q = y / (2.0 * p)
    r = k / (3.0 * p)
    if r > 1e100:  # r³ would overflow; the cubic term is then negligible: one Newton step
        u = y / k
        return u - (k * u + p * u * u * u - y) / (k + 3.0 * p * u * u)
    a = cbrt(abs(q) + math.sqrt(q * q + r * r * r))
    return 2.0 * q / (a * a + r + (r * r) / (a * a))


def polynomial_output(p, s, x):
    """``k x + p x³``."""
    return p[POLY_K] * x + p[POLY_P] * x * x * x


# ----------------------------------------------------------------------------- stop, play
def stop_output(p, s, x):
    """``clip(y⁻ + k_s (x − x⁻), −c, c)``; ``s = [x⁻, y⁻]``."""
    y = s[STOP_MEM_Y] + p[STOP_STIFFNESS] * (x - s[STOP_MEM_X])
    return min(p[STOP_LIMIT], max(-p[STOP_LIMIT], y))


def stop_advance(p, s, x):
    y = stop_output(p, s, x)
    s[STOP_MEM_X] = x
    s[STOP_MEM_Y] = y


def play_output(p, s, x):
    """``max(x − r, min(x + r, y⁻))``; ``s = [y⁻]``."""
    return max(x - p[PLAY_RADIUS], min(x + p[PLAY_RADIUS], s[PLAY_MEM_Y]))


def play_advance(p, s, x):
    s[PLAY_MEM_Y] = play_output(p, s, x)


# ----------------------------------------------------------------------------- Dahl
def dahl_w(p, w0, d):
    """``w`` after a monotone move of length ``d`` from ``w0`` (closed form, module doc of
    :mod:`hysteresis.dahl`)."""
    a = p[DAHL_SIGMA] / p[DAHL_FC]
    alpha = p[DAHL_ALPHA]
    if alpha == 1.0:
        return w0 * math.exp(-a * d)
    if w0 == 0.0:  # w = 0 is a rest point of dw/dd = −a w^α
        return 0.0
    e = 1.0 - alpha
    base = max(w0**e - e * a * d, 0.0)
    return base ** (1.0 / e)


def dahl_output(p, s, x):
    """``s = [x⁻, F⁻]``; ``F = sgn(d) F_c (1 − w)``."""
    x0, f0 = s[DAHL_MEM_X], s[DAHL_MEM_F]
    d = x - x0
    if d == 0.0:
        return f0
    sg = 1.0 if d > 0 else -1.0
    fc = p[DAHL_FC]
    w0 = max(0.0, 1.0 - sg * f0 / fc)
    return sg * fc * (1.0 - dahl_w(p, w0, abs(d)))


def dahl_advance(p, s, x):
    y = dahl_output(p, s, x)
    s[DAHL_MEM_X] = x
    s[DAHL_MEM_F] = y


# ----------------------------------------------------------------------------- Bouc–Wen
def bouc_wen_rhs(p, zeta):
    """``dζ/dd = A − (β sgn ζ + γ) |ζ|^n``."""
    sg = 1.0 if zeta > 0 else (-1.0 if zeta < 0 else 0.0)
    return p[BW_A] - (p[BW_BETA] * sg + p[BW_GAMMA]) * abs(zeta) ** p[BW_N]


def bouc_wen_z(p, s, x):
    """``z`` after the monotone move ``x⁻ → x`` (``s = [x⁻, z⁻]``): exact for ``n = 1``, RK4 with
    ``⌈d/max_substep⌉`` equal sub-steps otherwise."""
    z0, du = s[BW_MEM_Z], x - s[BW_MEM_X]
    if du == 0.0:
        return z0
    sg = 1.0 if du > 0 else -1.0
    zeta, d = sg * z0, abs(du)
    A, bg, lam = p[BW_A], p[BW_BETA] + p[BW_GAMMA], p[BW_BETA] - p[BW_GAMMA]
    if p[BW_N] != 1.0:
        m = max(math.ceil(d / p[BW_MAX_SUBSTEP]), 1.0)
        h = d / m
        for _ in range(int(m)):
            k1 = bouc_wen_rhs(p, zeta)
            k2 = bouc_wen_rhs(p, zeta + 0.5 * h * k1)
            k3 = bouc_wen_rhs(p, zeta + 0.5 * h * k2)
            k4 = bouc_wen_rhs(p, zeta + h * k3)
            zeta = zeta + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return sg * zeta
    if zeta < 0:
        d0 = math.log1p(-zeta * lam / A) / lam if lam > 0 else -zeta / A
        if d < d0:
            z_neg = A / lam + (zeta - A / lam) * math.exp(-lam * d) if lam > 0 else zeta + A * d
            return sg * min(z_neg, 0.0)
        zeta, d = 0.0, d - d0
    z_inf = A / bg
    return sg * (z_inf + (zeta - z_inf) * math.exp(-bg * d))


def bouc_wen_output(p, s, x):
    """``y = ratio k x + (1 − ratio) k z``."""
    z = bouc_wen_z(p, s, x)
    k, ratio = p[BW_K], p[BW_RATIO]
    return ratio * k * x + (1.0 - ratio) * k * z


def bouc_wen_advance(p, s, x):
    z = bouc_wen_z(p, s, x)
    s[BW_MEM_X] = x
    s[BW_MEM_Z] = z


# ----------------------------------------------------------------------------- PI, Maxwell-slip
def prandtl_ishlinskii_output(p, s, x):
    """``Σ w_i max(x − r_i, min(x + r_i, z_i))``; ``p = [n, r…, n, w…]``, ``s = z``."""
    n = int(p[PI_RADII])
    w = PI_RADII + 2 + n  # the first weight
    total = 0.0
    for i in range(n):
        r = p[PI_RADII + 1 + i]
        total += max(x - r, min(x + r, s[i])) * p[w + i]
    return total


def prandtl_ishlinskii_advance(p, s, x):
    n = int(p[PI_RADII])
    for i in range(n):
        r = p[PI_RADII + 1 + i]
        s[i] = max(x - r, min(x + r, s[i]))


def maxwell_slip_force(p, s, x, i):
    """Element ``i``: ``clip(F_i + k_i (x − x⁻), −f_i, f_i)``; ``p = [n, k…, n, f…, k_0]``,
    ``s = [x⁻, F…]``."""
    n = int(p[MS_STIFFNESS])
    f = p[MS_STIFFNESS + 2 + n + i]
    return min(f, max(-f, s[MS_MEM_FORCES + i] + p[MS_STIFFNESS + 1 + i] * (x - s[MS_MEM_X])))


def maxwell_slip_output(p, s, x):
    """``k_0 x + Σ F_i``."""
    n = int(p[MS_STIFFNESS])
    total = 0.0
    for i in range(n):
        total += maxwell_slip_force(p, s, x, i)
    return p[MS_STIFFNESS + 2 + 2 * n] * x + total


def maxwell_slip_advance(p, s, x):
    n = int(p[MS_STIFFNESS])
    for i in range(n):  # every force from the old x⁻, then x⁻ itself
        s[MS_MEM_FORCES + i] = maxwell_slip_force(p, s, x, i)
    s[MS_MEM_X] = x


# ----------------------------------------------------------------------------- extended
# Segment codes (hysteresis.extended.Segment).
INTERIOR, BOTTOM, RIGHT, TOP, LEFT, OUTER_S, OUTER_I = 0, 1, 2, 3, 4, 5, 6


def extended_geometry(p, out):
    """Corners, outer intercepts and tolerance of the quadrilateral into ``out`` (in
    ``EXTENDED_DERIVED`` order) from the ten parameters ``p``::

        v1 = (m_l c_l + c_t)/(m_l − m_t)   v2 = (m_r c_r + c_b)/(m_r − m_b)
        v3 = (m_r c_r + c_t)/(m_r − m_t)   v4 = (m_l c_l + c_b)/(m_l − m_b)
        c_s = u3 − m_s v3,   c_i = u4 − m_i v4
    """
    m_r, m_l, m_t, m_b, c_t, c_r, c_b, c_l, m_s, m_i = (
        p[EX_M_R], p[EX_M_L], p[EX_M_T], p[EX_M_B], p[EX_C_T], p[EX_C_R], p[EX_C_B], p[EX_C_L],
        p[EX_M_S], p[EX_M_I],
    )  # fmt: skip
    v1 = (m_l * c_l + c_t) / (m_l - m_t)
    v2 = (m_r * c_r + c_b) / (m_r - m_b)
    v3 = (m_r * c_r + c_t) / (m_r - m_t)
    v4 = (m_l * c_l + c_b) / (m_l - m_b)
    u1, u2, u3, u4 = m_t * v1 + c_t, m_b * v2 + c_b, m_t * v3 + c_t, m_b * v4 + c_b
    o = EX_DERIVED  # out[i] is p[EX_DERIVED + i]
    out[EX_V1 - o], out[EX_V2 - o], out[EX_V3 - o], out[EX_V4 - o] = v1, v2, v3, v4
    out[EX_U1 - o], out[EX_U2 - o], out[EX_U3 - o], out[EX_U4 - o] = u1, u2, u3, u4
    out[EX_C_S - o] = u3 - m_s * v3
    out[EX_C_I - o] = u4 - m_i * v4
    out[EX_TOL - o] = 1e-9 * max(1.0, abs(c_t), abs(c_b), abs(u1), abs(u2), abs(u3), abs(u4))


def extended_rise_start(p, v0, u0):
    """``(c_u, v_hit, boundary)`` of a rising move from ``(v0, u0)``: the m_b line's intercept,
    where it leaves A and onto which boundary (RIGHT or TOP)."""
    m_r, m_t, m_b, c_t, c_r = p[EX_M_R], p[EX_M_T], p[EX_M_B], p[EX_C_T], p[EX_C_R]
    v3, v4, u4 = p[EX_V3], p[EX_V4], p[EX_U4]
    if v0 < v4:
        v0, u0 = v4, u4
    c_u = u0 - m_b * v0
    v_u = (m_r * c_r + c_u) / (m_r - m_b)
    if v_u <= v3:
        return c_u, max(v_u, v0), RIGHT
    v_h = (c_t - c_u) / (m_b - m_t) if m_b > m_t else v0
    return c_u, min(max(v_h, v0), v3), TOP


def extended_fall_start(p, v0, u0):
    """``(c_d, v_hit, boundary)`` of a falling move (LEFT or BOTTOM)."""
    m_l, m_t, m_b, c_b, c_l = p[EX_M_L], p[EX_M_T], p[EX_M_B], p[EX_C_B], p[EX_C_L]
    v3, v4, u3 = p[EX_V3], p[EX_V4], p[EX_U3]
    if v0 > v3:
        v0, u0 = v3, u3
    c_d = u0 - m_t * v0
    v_d = (m_l * c_l + c_d) / (m_l - m_t)
    if v_d >= v4:
        return c_d, min(v_d, v0), LEFT
    v_b = (c_b - c_d) / (m_t - m_b) if m_t > m_b else v0
    return c_d, max(min(v_b, v0), v4), BOTTOM


def extended_rise(p, v0, u0, v):
    """Closed-form rising move ``v0 → v ≥ v0``: ``(output, segment containing v)``."""
    m_r, m_t, m_b, c_t, c_r = p[EX_M_R], p[EX_M_T], p[EX_M_B], p[EX_C_T], p[EX_C_R]
    c_b, m_s, m_i = p[EX_C_B], p[EX_M_S], p[EX_M_I]
    v3, v4, c_s, c_i, tol = p[EX_V3], p[EX_V4], p[EX_C_S], p[EX_C_I], p[EX_TOL]
    if v0 >= v3:
        return m_s * v + c_s, OUTER_S
    if v0 < v4 and v < v4:
        return m_i * v + c_i, OUTER_I
    c_u, v_hit, boundary = extended_rise_start(p, v0, u0)
    if v < v_hit:
        inner = BOTTOM if abs(c_u - c_b) <= tol else INTERIOR
        return m_b * v + c_u, inner
    if v < v3:
        if boundary == RIGHT:
            return m_r * (v - c_r), RIGHT
        return m_t * v + c_t, TOP
    return m_s * v + c_s, OUTER_S


def extended_fall(p, v0, u0, v):
    """Closed-form falling move ``v0 → v ≤ v0``: ``(output, segment containing v)``."""
    m_l, m_t, m_b, c_t, c_b = p[EX_M_L], p[EX_M_T], p[EX_M_B], p[EX_C_T], p[EX_C_B]
    c_l, m_s, m_i = p[EX_C_L], p[EX_M_S], p[EX_M_I]
    v3, v4, c_s, c_i, tol = p[EX_V3], p[EX_V4], p[EX_C_S], p[EX_C_I], p[EX_TOL]
    if v0 <= v4:
        return m_i * v + c_i, OUTER_I
    if v0 > v3 and v > v3:
        return m_s * v + c_s, OUTER_S
    c_d, v_hit, boundary = extended_fall_start(p, v0, u0)
    if v > v_hit:
        inner = TOP if abs(c_d - c_t) <= tol else INTERIOR
        return m_t * v + c_d, inner
    if v > v4:
        if boundary == LEFT:
            return m_l * (v - c_l), LEFT
        return m_b * v + c_b, BOTTOM
    return m_i * v + c_i, OUTER_I


def extended_output(p, s, x):
    """``s = [v⁻, u⁻]``."""
    if x >= s[EX_MEM_V]:
        return extended_rise(p, s[EX_MEM_V], s[EX_MEM_U], x)[0]
    return extended_fall(p, s[EX_MEM_V], s[EX_MEM_U], x)[0]


def extended_advance(p, s, x):
    y = extended_output(p, s, x)
    s[EX_MEM_V] = x
    s[EX_MEM_U] = y


# ----------------------------------------------------------------------------- dispatch
def operator_output(kind, p, s, x):
    """``output`` of the operator of ``kind``."""
    if kind == POLYNOMIAL:
        return polynomial_output(p, s, x)
    if kind == STOP:
        return stop_output(p, s, x)
    if kind == PLAY:
        return play_output(p, s, x)
    if kind == DAHL:
        return dahl_output(p, s, x)
    if kind == BOUC_WEN:
        return bouc_wen_output(p, s, x)
    if kind == PRANDTL_ISHLINSKII:
        return prandtl_ishlinskii_output(p, s, x)
    if kind == MAXWELL_SLIP:
        return maxwell_slip_output(p, s, x)
    return extended_output(p, s, x)


def operator_advance(kind, p, s, x):
    """``advance`` of the operator of ``kind``, in place (memoryless kinds: nothing)."""
    if kind == STOP:
        stop_advance(p, s, x)
    elif kind == PLAY:
        play_advance(p, s, x)
    elif kind == DAHL:
        dahl_advance(p, s, x)
    elif kind == BOUC_WEN:
        bouc_wen_advance(p, s, x)
    elif kind == PRANDTL_ISHLINSKII:
        prandtl_ishlinskii_advance(p, s, x)
    elif kind == MAXWELL_SLIP:
        maxwell_slip_advance(p, s, x)
    elif kind == EXTENDED:
        extended_advance(p, s, x)


# ----------------------------------------------------------------------------- parallel
def parallel_output(part_output, parts, n, x):
    """``Σ_i H_i[x]`` of a parallel law: the ``n`` parts' outputs summed in part order from 0.0.

    ``part_output(parts, i, x)`` is part ``i``'s output: an operator object's ``output`` (or
    ``output_batch``) in :class:`hysteresis.Parallel`, a part record's kernel in the compiled
    joint program (``flexbed/sim/compiled/wiring.py``), so both backends take this one sum."""
    total = 0.0
    for i in range(n):
        total += part_output(parts, i, x)
    return total


def joint_torque(h, damping, xdot):
    """``τ = h[x] + D ẋ`` (eq. 3)."""
    return h + damping * xdot
