"""The per-step maths of the observer/controller zoo, written once.

Same rules as :mod:`controllers.kernels`: plain functions in the numba-compatible subset of
Python (floats, float64 arrays, integer codes; no Python objects), called by the controller
classes with their flat parameter vector. Kernels that update write into arrays the caller
provides (``new_state``, ``u``, ``w``) and never modify ``state``.

Every torque observer reads the motor-side measurement ``y = [θ, θ̇, u⁻, …]`` (``u⁻`` the
motor-torque sensor: the torque delivered over the last period) and keeps its state in
``state[a:]``; ``state[0]`` is the "started" flag (0 at the first update) and ``state[1]`` the
previous motor velocity θ̇⁻, both shared by the observer and the law.

Parameters are read by name: each class builds its vector from the layout its kernel reads
(:func:`controllers.zoo_layout.values`) and the kernels read it through the module-level offsets
derived from the same tuples below (:func:`hysteresis.layout.offsets`, :func:`~hysteresis.layout
.block`). A controller's vector is its layout, then its observer block (or, for the integral
law, its inner controller's vector).

Observer parameter blocks ``p[o:]`` (first entry: the kind code, ``OBSERVER_HEAD``):

* ``OBS_VTS``: ``kind`` then :data:`controllers.kernels.OBSERVER_LAYOUT` (J, L, T, B) — the VTS
  momentum observer (:func:`controllers.kernels.vts_observe`), state ``[r]``;
* ``OBS_DOB``: ``kind`` then :data:`DOB_LAYOUT` (J, g, T, B) — Ohnishi's disturbance observer,
  state ``[w]``;
* ``OBS_LINEAR``: :data:`LINEAR_HEAD` ``[kind, n, m]`` then ``Φ (n·n), Γ (n), L (n·m),
  C (m·n), c_τ (n), d_τ`` — a current-form linear observer (Kalman, Luenberger, extended state
  observer), state ``x̂`` (n).

The compiled backend runs the same functions (:func:`zoo_control` is its fan-out over the
program kinds ``ZOO_TORSION_PD``, ``ZOO_STATE_FEEDBACK``, ``ZOO_INTEGRAL``).
"""

from __future__ import annotations

from hysteresis.layout import block, offset, offsets

from .kernels import INVERSE_LAYOUT, torsion_invert, vts_observe

OBS_VTS, OBS_DOB, OBS_LINEAR = 1.0, 2.0, 3.0
FEEDBACK_NONE, FEEDBACK_OBSERVER, FEEDBACK_ENCODER = 0.0, 1.0, 2.0
STATE_ENCODER, STATE_OBSERVER = 0.0, 1.0
#: Program kinds of the compiled backend (flexbed.sim.compiled.wiring.control).
ZOO_TORSION_PD, ZOO_STATE_FEEDBACK, ZOO_INTEGRAL = 10, 11, 12


def vec4(name):
    """The layout entries of a 4-tuple field: ``name[0]`` … ``name[3]``."""
    return tuple(f"{name}[{i}]" for i in range(4))


OBSERVER_HEAD = ("kind",)
DOB_LAYOUT = ("J", "g", "T", "B")
LINEAR_HEAD = ("kind", "n", "m")
#: TorsionFeedbackPD (its observer block follows at ``TPD_OBSERVER``).
TORSION_PD_LAYOUT = (
    "kp", "kd", *(f"inverse.{n}" for n in INVERSE_LAYOUT), "feedback", "theta_ref", "u_ff",
)  # fmt: skip
#: StateFeedback (its observer block follows at ``SF_OBSERVER``).
STATE_FEEDBACK_LAYOUT = (
    *vec4("K"), *vec4("x_ref"), "u_ff", "k", "D", "source", *vec4("S"), "c", "epsilon",
)  # fmt: skip
#: IntegralVTS (its inner TorsionFeedbackPD's vector follows at ``PI_INNER``).
INTEGRAL_LAYOUT = ("ki", "period")

(OB_KIND,) = offsets(OBSERVER_HEAD, "kind")
OB_FIELDS = len(OBSERVER_HEAD)  # the observer's own fields start here
DOB_J, DOB_G, DOB_T, DOB_B = offsets(DOB_LAYOUT, "J", "g", "T", "B", start=OB_FIELDS)
LIN_N, LIN_M = offsets(LINEAR_HEAD, "n", "m")
LIN_DATA = len(LINEAR_HEAD)
TPD_KP, TPD_KD, TPD_FEEDBACK, TPD_THETA_REF, TPD_U_FF = offsets(
    TORSION_PD_LAYOUT, "kp", "kd", "feedback", "theta_ref", "u_ff"
)
TPD_INVERSE = block(TORSION_PD_LAYOUT, "inverse", INVERSE_LAYOUT)
TPD_OBSERVER = len(TORSION_PD_LAYOUT)
SF_K, SF_X_REF, SF_S = (offset(STATE_FEEDBACK_LAYOUT, f"{n}[0]") for n in ("K", "x_ref", "S"))
SF_U_FF, SF_K_STIFF, SF_D, SF_SOURCE, SF_C, SF_EPSILON = offsets(
    STATE_FEEDBACK_LAYOUT, "u_ff", "k", "D", "source", "c", "epsilon"
)
SF_OBSERVER = len(STATE_FEEDBACK_LAYOUT)
PI_KI, PI_PERIOD = offsets(INTEGRAL_LAYOUT, "ki", "period")
PI_INNER = len(INTEGRAL_LAYOUT)


def observer_size(p, o):
    """Number of state entries the observer block at ``p[o]`` keeps."""
    if p[o + OB_KIND] == OBS_LINEAR:
        return int(p[o + LIN_N])
    return 1


def dob_observe(J, g, T, B, w, theta_dot_prev, theta_dot, u_prev):
    """Disturbance observer (Ohnishi), forward-Euler form at period T: ``(w_n, τ̂_n)``::

        w_n = (1 − gT) w_{n−1} + gT (u_{n−1} − B θ̇_{n−1} + J g θ̇_{n−1}),   τ̂_n = w_n − J g θ̇_n

    (the known friction B θ̇ inside the filter, as in the VTS observer). With
    ``J θ̇_n − J θ̇_{n−1} = T (u − τ − B θ̇_{n−1})`` (torques constant over the period) the
    estimate obeys ``τ̂_n − τ = (1 − gT)(τ̂_{n−1} − τ)`` exactly.
    """
    w_new = (1.0 - g * T) * w + g * T * (u_prev - B * theta_dot_prev + J * g * theta_dot_prev)
    return w_new, w_new - J * g * theta_dot


def linear_observe(p, o, y, state, new_state, a, started, u_prev):
    """Current-form linear observer: ``x̂⁻ = Φ x̂ + Γ u⁻``, ``x̂ = x̂⁻ + L (y − C x̂⁻)`` with
    ``y = [y_0 (, y_1)]`` (m ≤ 2 outputs); returns ``τ̂ = c_τ·x̂ + d_τ θ̇``. Writes ``x̂`` to
    ``new_state[a:a+n]``; at the first update ``x̂`` stays the initial state."""
    n, m = int(p[o + LIN_N]), int(p[o + LIN_M])
    phi = o + LIN_DATA
    gam = phi + n * n
    gain = gam + n
    cm = gain + n * m
    ct = cm + m * n
    if not started:
        for i in range(n):
            new_state[a + i] = state[a + i]
    else:
        for i in range(n):
            acc = p[gam + i] * u_prev
            for j in range(n):
                acc += p[phi + i * n + j] * state[a + j]
            new_state[a + i] = acc
        innov0 = y[0]
        innov1 = y[1] if m > 1 else 0.0
        for j in range(n):
            innov0 -= p[cm + j] * new_state[a + j]
            if m > 1:
                innov1 -= p[cm + n + j] * new_state[a + j]
        for i in range(n):
            acc = new_state[a + i] + p[gain + i * m] * innov0
            if m > 1:
                acc += p[gain + i * m + 1] * innov1
            new_state[a + i] = acc
    tau = p[ct + n] * y[1]
    for i in range(n):
        tau += p[ct + i] * new_state[a + i]
    return tau


def observe_torque(p, o, y, state, new_state, a):
    """Joint-torque estimate τ̂ of the observer block at ``p[o]``; writes its state."""
    kind = p[o + OB_KIND]
    started = state[0] != 0.0
    if kind == OBS_VTS:
        r = state[a]
        if started:
            r = vts_observe(p, o + OB_FIELDS, r, state[1], y[1], y[2])
        new_state[a] = r
        return r
    if kind == OBS_DOB:
        J, g, T, B = p[o + DOB_J], p[o + DOB_G], p[o + DOB_T], p[o + DOB_B]
        if started:
            w, tau = dob_observe(J, g, T, B, state[a], state[1], y[1], y[2])
        else:
            w = J * g * y[1]  # τ̂_0 = 0
            tau = 0.0
        new_state[a] = w
        return tau
    return linear_observe(p, o, y, state, new_state, a, started, y[2])


# ----------------------------------------------------------------------------- PD + torsion
def torsion_pd_step(p, y, state, new_state, u, w):
    """PD + torsion feedback from an observer or the encoder (VTS paper eqs. 4, 12)::

        u = u_ff + Kp (θ_r − θ + x̃) − Kd θ̇,   x̃ = h⁻¹(τ̂) (observer), θ − q (encoder), 0

    ``p``: :data:`TORSION_PD_LAYOUT`, then the observer block (``[0]``: none);
    ``y = [θ, θ̇, u⁻ (, q)]``; state ``[started, θ̇⁻, observer…, inverse memory…]``;
    internals ``r`` (τ̂), ``x_hat``, ``e``.
    """
    theta, theta_dot = y[0], y[1]
    for i in range(len(state)):
        new_state[i] = state[i]
    r = 0.0
    x_hat = 0.0
    fb = p[TPD_FEEDBACK]
    if p[TPD_OBSERVER + OB_KIND] != 0.0:  # an observer block is present
        r = observe_torque(p, TPD_OBSERVER, y, state, new_state, 2)
        x_hat = torsion_invert(p, TPD_INVERSE, r, new_state, 2 + observer_size(p, TPD_OBSERVER))
    if fb == FEEDBACK_ENCODER:
        x_fb = theta - y[3]
    elif fb == FEEDBACK_OBSERVER:
        x_fb = x_hat
    else:
        x_fb = 0.0
    e = p[TPD_THETA_REF] - theta
    u[0] = p[TPD_U_FF] + p[TPD_KP] * (e + x_fb) - p[TPD_KD] * theta_dot
    new_state[0] = 1.0
    new_state[1] = theta_dot
    w[0] = r
    w[1] = x_hat
    w[2] = e


def integral_step(ki, period, theta_ref, theta, x_hat, z, u):
    """The integral of the estimated link error: ``u ← u + Ki z``; returns
    ``z + T (θ_r − θ + x̃)``."""
    u[0] = u[0] + ki * z
    return z + period * (theta_ref - theta + x_hat)


# ----------------------------------------------------------------------------- full state
def state_feedback_step(p, y, state, new_state, u, w):
    """Full-state feedback on the two-mass state ``x = [θ, θ̇, q, q̇]`` (LQR, singular
    perturbation, sliding mode)::

        x̃ = x − x_ref,   s = S·x̃,   u = u_ff − K·x̃ − c sat(s/ε)

    ``p``: :data:`STATE_FEEDBACK_LAYOUT`, then the observer block (``[0]``: none).
    ``source`` encoder: ``y = [θ, θ̇, q, q̇]``; observer: ``y = [θ, θ̇, u⁻]``
    and ``x = x̂[:4]`` of the linear observer block. State ``[started, θ̇⁻, x̂…]``. Internals:
    ``r = k x + D ẋ`` (the linear model's torque), ``x_hat = x = θ − q``,
    ``e`` = q_ref − q, ``s``.
    """
    for i in range(len(state)):
        new_state[i] = state[i]
    x0, x1, x2, x3 = y[0], y[1], 0.0, 0.0
    if p[SF_SOURCE] == STATE_OBSERVER:
        observe_torque(p, SF_OBSERVER, y, state, new_state, 2)
        x0, x1, x2, x3 = new_state[2], new_state[3], new_state[4], new_state[5]
    else:
        x2, x3 = y[2], y[3]
    r, k, S = SF_X_REF, SF_K, SF_S
    d0, d1, d2, d3 = x0 - p[r], x1 - p[r + 1], x2 - p[r + 2], x3 - p[r + 3]
    s = p[S] * d0 + p[S + 1] * d1 + p[S + 2] * d2 + p[S + 3] * d3
    c = p[SF_C]
    sat = saturate(s / p[SF_EPSILON]) if c != 0.0 else 0.0
    u[0] = p[SF_U_FF] - (p[k] * d0 + p[k + 1] * d1 + p[k + 2] * d2 + p[k + 3] * d3) - c * sat
    x = x0 - x2
    new_state[0] = 1.0
    new_state[1] = y[1]
    w[0] = p[SF_K_STIFF] * x + p[SF_D] * (x1 - x3)
    w[1] = x
    w[2] = p[r + 2] - x2
    w[3] = s


def saturate(z):
    """``sat(z) = clip(z, −1, 1)``; NaN stays NaN."""
    if z > 1.0:
        return 1.0
    if z < -1.0:
        return -1.0
    return z


# ----------------------------------------------------------------------------- integral, fan-out
def integral_pd_step(p, y, state, new_state, u, w):
    """IntegralVTS over a TorsionFeedbackPD: the inner step on ``state[:-1]``, then
    :func:`integral_step` on ``z = state[-1]``. ``p``: :data:`INTEGRAL_LAYOUT`, then the inner
    vector; internals ``r``, ``x_hat``, ``e`` (inner) and ``z``."""
    n = len(state) - 1
    inner = p[PI_INNER:]
    torsion_pd_step(inner, y, state[:n], new_state[:n], u, w)
    z = state[n]
    new_state[n] = integral_step(p[PI_KI], p[PI_PERIOD], inner[TPD_THETA_REF], y[0], w[1], z, u)
    w[3] = z


def zoo_control(kind, p, y, state, new_state, u, w):
    """One update of the zoo controller of program kind ``kind``."""
    if kind == ZOO_TORSION_PD:
        torsion_pd_step(p, y, state, new_state, u, w)
    elif kind == ZOO_STATE_FEEDBACK:
        state_feedback_step(p, y, state, new_state, u, w)
    else:
        integral_pd_step(p, y, state, new_state, u, w)
