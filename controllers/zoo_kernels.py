"""The per-step maths of the observer/controller zoo, written once.

Same rules as :mod:`controllers.kernels`: plain functions in the numba-compatible subset of
Python (floats, float64 arrays, integer codes; no Python objects), called by the controller
classes with their flat parameter vector. Kernels that update write into arrays the caller
provides (``new_state``, ``u``, ``w``) and never modify ``state``.

Every torque observer reads the motor-side measurement ``y = [θ, θ̇, u⁻, …]`` (``u⁻`` the
motor-torque sensor: the torque delivered over the last period) and keeps its state in
``state[a:]``; ``state[0]`` is the "started" flag (0 at the first update) and ``state[1]`` the
previous motor velocity θ̇⁻, both shared by the observer and the law.

Observer parameter blocks ``p[o:]`` (first entry: the kind code):

* ``OBS_VTS``: ``[kind, J, L, T, B]`` — the VTS momentum observer (:func:`controllers.kernels
  .vts_observe`), state ``[r]``;
* ``OBS_DOB``: ``[kind, J, g, T, B]`` — Ohnishi's disturbance observer, state ``[w]``;
* ``OBS_LINEAR``: ``[kind, n, m, Φ (n·n), Γ (n), L (n·m), C (m·n), c_τ (n), d_τ]`` — a
  current-form linear observer (Kalman, Luenberger, extended state observer), state ``x̂`` (n).
"""

from __future__ import annotations

from .kernels import torsion_invert, vts_observe

OBS_VTS, OBS_DOB, OBS_LINEAR = 1.0, 2.0, 3.0
FEEDBACK_NONE, FEEDBACK_OBSERVER, FEEDBACK_ENCODER = 0.0, 1.0, 2.0
STATE_ENCODER, STATE_OBSERVER = 0.0, 1.0


def observer_size(p, o):
    """Number of state entries the observer block at ``p[o]`` keeps."""
    if p[o] == OBS_LINEAR:
        return int(p[o + 1])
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
    n, m = int(p[o + 1]), int(p[o + 2])
    phi = o + 3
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
    kind = p[o]
    started = state[0] != 0.0
    if kind == OBS_VTS:
        r = state[a]
        if started:
            r = vts_observe(p, o + 1, r, state[1], y[1], y[2])
        new_state[a] = r
        return r
    if kind == OBS_DOB:
        J, g, T, B = p[o + 1], p[o + 2], p[o + 3], p[o + 4]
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

    ``p = [kp, kd, θ_r, u_ff, feedback, (k, p, c, k_stick, kind) inverse, observer block]``;
    ``y = [θ, θ̇, u⁻ (, q)]``; state ``[started, θ̇⁻, observer…, inverse memory…]``;
    internals ``r`` (τ̂), ``x_hat``, ``e``.
    """
    theta, theta_dot = y[0], y[1]
    for i in range(len(state)):
        new_state[i] = state[i]
    r = 0.0
    x_hat = 0.0
    fb = p[4]
    if p[10] != 0.0:  # an observer block is present
        r = observe_torque(p, 10, y, state, new_state, 2)
        x_hat = torsion_invert(p, 5, r, new_state, 2 + observer_size(p, 10))
    if fb == FEEDBACK_ENCODER:
        x_fb = theta - y[3]
    elif fb == FEEDBACK_OBSERVER:
        x_fb = x_hat
    else:
        x_fb = 0.0
    e = p[2] - theta
    u[0] = p[3] + p[0] * (e + x_fb) - p[1] * theta_dot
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

    ``p = [u_ff, c, ε, source, x_ref (4), K (4), S (4), k, D, observer block]``.
    ``source`` encoder: ``y = [θ, θ̇, q, q̇]``; observer: ``y = [θ, θ̇, u⁻]``
    and ``x = x̂[:4]`` of the linear observer block. State ``[started, θ̇⁻, x̂…]``. Internals:
    ``r = k x + D ẋ`` (the linear model's torque), ``x_hat = x = θ − q``,
    ``e`` = q_ref − q, ``s``.
    """
    for i in range(len(state)):
        new_state[i] = state[i]
    x0, x1, x2, x3 = y[0], y[1], 0.0, 0.0
    if p[3] == STATE_OBSERVER:
        observe_torque(p, 18, y, state, new_state, 2)
        x0, x1, x2, x3 = new_state[2], new_state[3], new_state[4], new_state[5]
    else:
        x2, x3 = y[2], y[3]
    d0, d1, d2, d3 = x0 - p[4], x1 - p[5], x2 - p[6], x3 - p[7]
    s = p[12] * d0 + p[13] * d1 + p[14] * d2 + p[15] * d3
    sat = saturate(s / p[2]) if p[1] != 0.0 else 0.0
    u[0] = p[0] - (p[8] * d0 + p[9] * d1 + p[10] * d2 + p[11] * d3) - p[1] * sat
    x = x0 - x2
    new_state[0] = 1.0
    new_state[1] = y[1]
    w[0] = p[16] * x + p[17] * (x1 - x3)
    w[1] = x
    w[2] = p[6] - x2
    w[3] = s


def saturate(z):
    """``sat(z) = clip(z, −1, 1)``; NaN stays NaN."""
    if z > 1.0:
        return 1.0
    if z < -1.0:
        return -1.0
    return z
