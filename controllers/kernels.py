"""The scalar maths of every controller and observer, written once.

Same rules as :mod:`hysteresis.kernels`: plain functions in the numba-compatible subset of
Python; the controller classes call them with their parameter vector
(:func:`hysteresis.layout.pack`), and :mod:`flexbed.sim.compiled` jit-compiles the same functions.
Every parameter is read through an offset derived from its ``*_LAYOUT`` (module-level ints).
Kernels that update write into arrays the caller provides (``new_state``, ``u``, ``w``) and
never modify ``state``.
"""

from __future__ import annotations

import math

from hysteresis.kernels import LEFT, OUTER_I, OUTER_S, RIGHT, cubic_inverse
from hysteresis.layout import block, offset, offsets

# Controller kinds, for the compiled loop.
SINE = 0
PD = 1
VTS = 2
ARM = 3
SMC = 4
CHIRP = 5

# Literal codes (index in the Literal's choices; tests/test_kernels.py checks them).
SOURCE_NONE, SOURCE_VTS, SOURCE_ENCODER = 0.0, 1.0, 2.0  # TorsionSource
INVERSE_MEMORYLESS, INVERSE_HYSTERETIC = 0.0, 1.0  # InverseKind
PHI_X1COS, PHI_X2SQCOS, PHI_NONE = 0.0, 1.0, 2.0  # PhiKind
FORM_U, FORM_V = 0.0, 1.0  # LineBound.form

SINE_LAYOUT = ("amplitudes[]", "frequencies[]", "offset")
PD_LAYOUT = ("kp", "kd", "theta_ref", "u_ff")
CHIRP_LAYOUT = ("amplitude", "f_start", "f_stop", "sweep_time", "decay", "offset")
OBSERVER_LAYOUT = ("J", "L", "T", "B")
INVERSE_LAYOUT = ("k", "p", "c", "k_stick", "kind")
VTS_LAYOUT = (
    "kp", "kd", *(f"observer.{n}" for n in OBSERVER_LAYOUT),
    *(f"inverse.{n}" for n in INVERSE_LAYOUT), "source", "theta_ref", "u_ff",
)  # fmt: skip
SERVO_LAYOUT = (
    "kp", "kd", *(f"observer.{n}" for n in OBSERVER_LAYOUT),
    *(f"inverse.{n}" for n in INVERSE_LAYOUT), "source", "r0",
)  # fmt: skip
#: Arm parameters: ARM_HEADER_LAYOUT, then per joint ARM_JOINT_LAYOUT (its servo's fields and
#: where its sensors and state start in ``y`` and the controller state).
ARM_HEADER_LAYOUT = ("n_joints", "period", "n_rows")
ARM_JOINT_TAIL = ("sensor_at", "state_at")
ARM_JOINT_LAYOUT = (*SERVO_LAYOUT, *ARM_JOINT_TAIL)
ARM_HEADER = len(ARM_HEADER_LAYOUT)
ARM_STRIDE = len(ARM_JOINT_LAYOUT)
ONE_LINK_LAYOUT = ("a1", "a2", "a3", "phi", "delta_a")
SLIDING_LAYOUT = (*(f"model.{n}" for n in ONE_LINK_LAYOUT), "lam", "epsilon", "eta", "kappa")
CLASSIC_LAYOUT = (*SLIDING_LAYOUT, "gain")
BACKLASH_LAYOUT = (*SLIDING_LAYOUT, "slope", "c_r", "c_l", "rho_m", "rho_cr", "rho_cl")
DEADZONE_LAYOUT = (
    *SLIDING_LAYOUT, "m_r", "m_l", "c_r", "c_l", "rho_mr", "rho_ml", "rho_cr", "rho_cl",
)  # fmt: skip
#: A line of a Theorem 3.1 table: one row per usable line, in the order tried.
LINE_ROW = ("segment", "form", "m", "c", "rho_m", "rho_c", "lo", "hi")
SMC_THEOREM, SMC_CLASSIC, SMC_BACKLASH, SMC_DEADZONE = 0, 1, 2, 3
N_SMC_INTERNALS = 13

# Where each parameter lives in ``p`` (from the layouts above).
#: The amplitudes' length; the amplitudes, the frequencies (length first), then the offset.
SINE_AMPLITUDES = offset(SINE_LAYOUT, "amplitudes[]")
CH_AMPLITUDE, CH_F_START, CH_F_STOP, CH_SWEEP_TIME, CH_DECAY, CH_OFFSET = offsets(
    CHIRP_LAYOUT, "amplitude", "f_start", "f_stop", "sweep_time", "decay", "offset"
)
PD_KP, PD_KD, PD_THETA_REF, PD_U_FF = offsets(PD_LAYOUT, "kp", "kd", "theta_ref", "u_ff")
# within an observer / inverse block
OBS_J, OBS_L, OBS_T, OBS_B = offsets(OBSERVER_LAYOUT, "J", "L", "T", "B")
INV_K, INV_P, INV_C, INV_K_STICK, INV_KIND = offsets(
    INVERSE_LAYOUT, "k", "p", "c", "k_stick", "kind"
)
VTS_KP, VTS_KD, VTS_SOURCE, VTS_THETA_REF, VTS_U_FF = offsets(
    VTS_LAYOUT, "kp", "kd", "source", "theta_ref", "u_ff"
)
VTS_OBSERVER = block(VTS_LAYOUT, "observer", OBSERVER_LAYOUT)
VTS_INVERSE = block(VTS_LAYOUT, "inverse", INVERSE_LAYOUT)
ARM_N_JOINTS, ARM_PERIOD, ARM_N_ROWS = offsets(ARM_HEADER_LAYOUT, "n_joints", "period", "n_rows")
# within a joint's block of the arm
SV_KP, SV_KD, SV_SOURCE, SV_SENSOR_AT, SV_STATE_AT = offsets(
    ARM_JOINT_LAYOUT, "kp", "kd", "source", "sensor_at", "state_at"
)
SV_OBSERVER = block(ARM_JOINT_LAYOUT, "observer", OBSERVER_LAYOUT)
SV_INVERSE = block(ARM_JOINT_LAYOUT, "inverse", INVERSE_LAYOUT)
SL_MODEL = block(SLIDING_LAYOUT, "model", ONE_LINK_LAYOUT)
# within the one-link model's block
OL_A1, OL_A2, OL_A3, OL_PHI, OL_DELTA_A = offsets(
    ONE_LINK_LAYOUT, "a1", "a2", "a3", "phi", "delta_a"
)
SL_LAM, SL_EPSILON, SL_ETA, SL_KAPPA = offsets(SLIDING_LAYOUT, "lam", "epsilon", "eta", "kappa")
CL_GAIN = offset(CLASSIC_LAYOUT, "gain")
BL_SLOPE, BL_C_R, BL_C_L, BL_RHO_M, BL_RHO_CR, BL_RHO_CL = offsets(
    BACKLASH_LAYOUT, "slope", "c_r", "c_l", "rho_m", "rho_cr", "rho_cl"
)
DZ_M_R, DZ_M_L, DZ_C_R, DZ_C_L, DZ_RHO_MR, DZ_RHO_ML, DZ_RHO_CR, DZ_RHO_CL = offsets(
    DEADZONE_LAYOUT, "m_r", "m_l", "c_r", "c_l", "rho_mr", "rho_ml", "rho_cr", "rho_cl"
)
LN_SEGMENT, LN_FORM, LN_M, LN_C, LN_RHO_M, LN_RHO_C, LN_LO, LN_HI = offsets(
    LINE_ROW, "segment", "form", "m", "c", "rho_m", "rho_c", "lo", "hi"
)


# ----------------------------------------------------------------------------- open loop, PD
def sine_torque(p, t):
    """``offset + Σ a_i sin(2π f_i t)``; ``p = [n, a…, n, f…, offset]``."""
    n = int(p[SINE_AMPLITUDES])
    a, f = SINE_AMPLITUDES + 1, SINE_AMPLITUDES + 2 + n  # the first amplitude, frequency
    acc = 0.0
    for i in range(n):
        acc += p[a + i] * math.sin(2.0 * math.pi * p[f + i] * t)
    return p[f + n] + acc


def chirp_torque(p, t):
    """``offset + a e^{−t/T_d} sin(2π (f_0 t + (f_1 − f_0) t²/(2 T_s)))``."""
    f0, f1 = p[CH_F_START], p[CH_F_STOP]
    phase = f0 * t + 0.5 * (f1 - f0) * t * t / p[CH_SWEEP_TIME]
    envelope = math.exp(-t / p[CH_DECAY])
    return p[CH_OFFSET] + p[CH_AMPLITUDE] * envelope * math.sin(2.0 * math.pi * phase)


def chirp_step(p, t, y, u, w):
    """ChirpTorque update: the torque, and the torsion ``θ − q`` and its rate as internals
    (``y = [θ, q, θ̇, q̇]``)."""
    u[0] = chirp_torque(p, t)
    w[0] = y[0] - y[1]
    w[1] = y[2] - y[3]


def motor_pd(p, theta, theta_dot):
    """``(u, e)``: ``e = θ_r − θ``, ``u = u_ff + Kp e − Kd θ̇``."""
    e = p[PD_THETA_REF] - theta
    return p[PD_U_FF] + p[PD_KP] * e - p[PD_KD] * theta_dot, e


# ----------------------------------------------------------------------------- VTS
def vts_observe(p, o, r, theta_dot_prev, theta_dot, u_prev):
    """Observer step (eq. 10 at period T), the block ``p[o:]`` laid out as OBSERVER_LAYOUT::

    τ̄ = u_{n−1} − B θ̇_{n−1} − J (θ̇_n − θ̇_{n−1})/T,   r_n = e^{−LT} r_{n−1} + (1 − e^{−LT}) τ̄
    """
    friction = p[o + OBS_B] * theta_dot_prev
    J, L, T = p[o + OBS_J], p[o + OBS_L], p[o + OBS_T]
    return observer_step(J, L, T, r, friction, theta_dot_prev, theta_dot, u_prev)


def observer_step(J, L, T, r, friction_prev, theta_dot_prev, theta_dot, u_prev):
    """The observer step with the friction torque ``f(θ̇_{n−1})`` given."""
    a = math.exp(-L * T)
    tau_mean = u_prev - friction_prev - J * (theta_dot - theta_dot_prev) / T
    return a * r + (1.0 - a) * tau_mean


def torsion_invert(p, o, r, s, a):
    """``x̃ = h⁻¹(r)``, the block ``p[o:]`` laid out as INVERSE_LAYOUT; the hysteretic kind keeps its
    stop memory ``(x̃⁻, F⁻)`` in ``s[a:a+2]`` (updated in place). Elastic branch
    ``(k + k_s) x + p x³ = r − F⁻ + k_s x⁻``, sliding branch ``k x + p x³ = r ∓ c``."""
    k, pp, c, ks = p[o + INV_K], p[o + INV_P], p[o + INV_C], p[o + INV_K_STICK]
    if p[o + INV_KIND] == INVERSE_MEMORYLESS or c == 0.0:
        return cubic_inverse(k, pp, r)
    x_prev, f_prev = s[a], s[a + 1]
    x = cubic_inverse(k + ks, pp, r - f_prev + ks * x_prev)
    f = f_prev + ks * (x - x_prev)
    if abs(f) > c:
        f = math.copysign(c, f)
        x = cubic_inverse(k, pp, r - f)
    s[a] = x
    s[a + 1] = f
    return x


def vts_step(p, y, state, new_state, u, w):
    """VTSController update (eqs. 4, 12): ``y = [θ, θ̇, u⁻ (, q)]``, state
    ``[r, θ̇⁻, started, inverse memory…]``; internals ``r, x̂, e``."""
    r = state[0]
    if state[2] != 0.0:
        r = vts_observe(p, VTS_OBSERVER, r, state[1], y[1], y[2])
    vts_law(p, y, r, state, new_state, u, w)


def vts_law(p, y, r, state, new_state, u, w):
    """:func:`vts_step` after the observer: inverse, torsion feedback, PD (eq. 4, 12)."""
    theta, theta_dot = y[0], y[1]
    for i in range(3, len(state)):
        new_state[i] = state[i]
    x_hat = torsion_invert(p, VTS_INVERSE, r, new_state, 3)
    src = p[VTS_SOURCE]
    if src == SOURCE_ENCODER:
        x_fb = theta - y[3]
    elif src == SOURCE_VTS:
        x_fb = x_hat
    else:
        x_fb = 0.0
    e = p[VTS_THETA_REF] - theta
    u[0] = p[VTS_U_FF] + p[VTS_KP] * (e + x_fb) - p[VTS_KD] * theta_dot
    new_state[0] = r
    new_state[1] = theta_dot
    new_state[2] = 1.0
    w[0] = r
    w[1] = x_hat
    w[2] = e


# ----------------------------------------------------------------------------- arm
def table_row(period, n_rows, t):
    """Row of a reference table at time ``t`` (the last row holds past the end)."""
    return min(max(round(t / period), 0), n_rows - 1)


def arm_step(p, tab, t, y, state, new_state, u, w):
    """ArmController update: per joint j the VTS law with the table's feed-forward
    ``tab[n, 4j : 4j+4] = (u_ff, θ_r, θ̇_r, x_ff)``::

        u_j = u_ff + Kp (θ_r − θ + s_j (x̂ − x_ff)) + Kd (θ̇_r − θ̇)
    """
    nj = int(p[ARM_N_JOINTS])
    n = table_row(p[ARM_PERIOD], int(p[ARM_N_ROWS]), t)
    started = state[0] != 0.0
    for i in range(len(state)):
        new_state[i] = state[i]
    new_state[0] = 1.0
    for j in range(nj):
        b = ARM_HEADER + ARM_STRIDE * j
        kp, kd, src = p[b + SV_KP], p[b + SV_KD], p[b + SV_SOURCE]
        iy, ix = int(p[b + SV_SENSOR_AT]), int(p[b + SV_STATE_AT])
        theta, theta_dot, u_prev = y[iy], y[iy + 1], y[iy + 2]
        r = state[ix]
        if started:
            r = vts_observe(p, b + SV_OBSERVER, r, state[ix + 1], theta_dot, u_prev)
        x_hat = torsion_invert(p, b + SV_INVERSE, r, new_state, ix + 2)
        x_ff = tab[n, 4 * j + 3]
        if src == SOURCE_VTS:
            x_fb = x_hat - x_ff
        elif src == SOURCE_ENCODER:
            x_fb = theta - y[iy + 3] - x_ff
        else:
            x_fb = 0.0
        e = tab[n, 4 * j + 1] - theta
        u[j] = tab[n, 4 * j] + kp * (e + x_fb) + kd * (tab[n, 4 * j + 2] - theta_dot)
        new_state[ix] = r
        new_state[ix + 1] = theta_dot
        w[3 * j] = r
        w[3 * j + 1] = x_hat
        w[3 * j + 2] = e


# ----------------------------------------------------------------------------- SMC
def phi_term(code, x1, x2):
    """The one-link model's middle term ``φ``: ``x1 cos x1``, ``x2² cos x1`` or 0."""
    if code == PHI_X1COS:
        return x1 * math.cos(x1)
    if code == PHI_X2SQCOS:
        return x2 * x2 * math.cos(x1)
    return 0.0


def one_link_drift(p, o, x1, x2):
    """``(h, ρ)``: nominal ``ẋ2`` without input ``h = −a1 x2 + a2 φ − a3 sin x1`` and the bound
    ``ρ = δ_a (a1 |x2| + a2 |φ| + a3 |sin x1|)``; the block ``p[o:]`` laid out as
    ONE_LINK_LAYOUT."""
    a1, a2, a3, delta_a = p[o + OL_A1], p[o + OL_A2], p[o + OL_A3], p[o + OL_DELTA_A]
    ph = phi_term(p[o + OL_PHI], x1, x2)
    sn = math.sin(x1)
    h = -a1 * x2 + a2 * ph - a3 * sn
    rho = delta_a * (a1 * abs(x2) + a2 * abs(ph) + a3 * abs(sn))
    return h, rho


def sliding_surface(p, x1, x2):
    """``(s, w, r, ρ̄)``: ``s = x2 + λ x1``, ``w = λ x2 + h``, ``r = 1``, ``ρ̄ = ρ + η``."""
    h, rho = one_link_drift(p, SL_MODEL, x1, x2)
    lam = p[SL_LAM]
    return x2 + lam * x1, lam * x2 + h, 1.0, rho + p[SL_ETA]


def line_v_e(form, m, c, u):
    """Nominal input delivering ``u`` on ``u = m v + c`` (form u) or ``u = m (v − c)``."""
    if form == FORM_U:
        return (u - c) / m
    return c + u / m


def line_margin(form, m, c, rho_m, rho_c, v_e, rho, r):
    """Margin ``f`` such that ``v_e ± Θ f`` (Θ ≥ 1) gives ``±(r u + w) ≥ ρ`` for every line with
    ``|Δm| ≤ ρ_m``, ``|Δc| ≤ ρ_c`` (docs/smc-claims.md)."""
    den = r * (m - rho_m)
    if form == FORM_U:
        return (rho + r * rho_c + r * rho_m * abs(v_e)) / den
    return rho_c + (rho + r * rho_m * abs(v_e - c)) / den


def smc_choose(tab, rise, w, r, rho, kappa):
    """Θ rule over the table's lines (controllers.smc module doc): smallest admissible ``v``
    (rise) / largest (fall). Returns ``(v, segment, Θ, v_e, f)``; NaN if none is admissible."""
    found = False
    bv, bs, bt, be, bf = math.nan, -1.0, math.nan, math.nan, math.nan
    u_eq = -w / r
    for i in range(len(tab)):
        row = tab[i]
        form, m, c, rho_m = row[LN_FORM], row[LN_M], row[LN_C], row[LN_RHO_M]
        rho_c, lo, hi = row[LN_RHO_C], row[LN_LO], row[LN_HI]
        ve = line_v_e(form, m, c, u_eq)
        f = line_margin(form, m, c, rho_m, rho_c, ve, rho, r)
        # ``a if a > b else b`` is max(b, a), spelled out: this loop is the hot spot of the
        # Python backend's SMC step, and a builtin call costs more than the comparison
        if rise:
            q = (lo - ve) / f if lo != -math.inf else kappa
            theta = q if q > kappa else kappa
            v = ve + theta * f
            a = abs(hi)
            ok = v <= hi + 1e-12 * (a if a > 1.0 else 1.0)
            better = (not found) or v < bv
        else:
            q = (ve - hi) / f if hi != math.inf else kappa
            theta = q if q > kappa else kappa
            v = ve - theta * f
            a = abs(lo)
            ok = v >= lo - 1e-12 * (a if a > 1.0 else 1.0)
            better = (not found) or v > bv
        if ok and better:
            found = True
            bv, bs, bt, be, bf = v, row[LN_SEGMENT], theta, ve, f
    return bv, bs, bt, be, bf


def classic_side(p, rise, w, r, rho):
    """Linear-actuator baseline ``v = (−w ± κ ρ̄)/(r gain)``."""
    kappa = p[SL_KAPPA]
    k = r * p[CL_GAIN]
    if rise:
        return (-w + kappa * rho) / k, -1.0, kappa, -w / k, rho / k
    return (-w - kappa * rho) / k, -1.0, kappa, -w / k, rho / k


def backlash_side(p, rise, w, r, rho):
    """Backlash law: ``v = c_k − w/(r m) ± κ f_k``,
    ``f_k = ρ_ck + (ρ̄ + ρ_m |w|/m)/(r (m − ρ_m))``."""
    kappa, m, c_r, c_l, rho_m = p[SL_KAPPA], p[BL_SLOPE], p[BL_C_R], p[BL_C_L], p[BL_RHO_M]
    if rise:
        ve = c_r - w / (r * m)
        f = p[BL_RHO_CR] + (rho + r * rho_m * abs(w / (r * m))) / (r * (m - rho_m))
        return ve + kappa * f, float(RIGHT), kappa, ve, f
    ve = c_l - w / (r * m)
    f = p[BL_RHO_CL] + (rho + r * rho_m * abs(w / (r * m))) / (r * (m - rho_m))
    return ve - kappa * f, float(LEFT), kappa, ve, f


def deadzone_branch(m, c, rho_m, rho_c, w, r, rho):
    """``(v_e, f)`` of one dead-zone branch ``u = m (v − c)``."""
    ve = c - w / (r * m)
    return ve, rho_c + (rho + r * rho_m * abs(ve - c)) / (r * (m - rho_m))


def deadzone_side(p, rise, w, r, rho):
    """Dead-zone law (controllers.smc.DeadZoneSMC)."""
    k = p[SL_KAPPA]
    m_r, m_l, c_r, c_l, rho_mr, rho_ml, rho_cr, rho_cl = (
        p[DZ_M_R], p[DZ_M_L], p[DZ_C_R], p[DZ_C_L], p[DZ_RHO_MR], p[DZ_RHO_ML], p[DZ_RHO_CR],
        p[DZ_RHO_CL],
    )  # fmt: skip
    if rise:
        ve_l, f_l = deadzone_branch(m_l, c_l, rho_ml, rho_cl, w, r, rho)
        if ve_l + k * f_l <= c_l - rho_cl:
            return ve_l + k * f_l, float(OUTER_I), k, ve_l, f_l
        ve, f = deadzone_branch(m_r, c_r, rho_mr, rho_cr, w, r, rho)
        theta = max(k, (c_r + rho_cr - ve) / f)
        return ve + theta * f, float(OUTER_S), theta, ve, f
    ve_r, f_r = deadzone_branch(m_r, c_r, rho_mr, rho_cr, w, r, rho)
    if ve_r - k * f_r >= c_r + rho_cr:
        return ve_r - k * f_r, float(OUTER_S), k, ve_r, f_r
    ve, f = deadzone_branch(m_l, c_l, rho_ml, rho_cl, w, r, rho)
    theta = max(k, (ve - c_l + rho_cl) / f)
    return ve - theta * f, float(OUTER_I), theta, ve, f


def smc_side(kind, p, tab, rise, w, r, rho):
    """One-sided command ``(v, segment, Θ, v_e, f)`` for ``s < 0`` (rise) or ``s > 0``."""
    if kind == SMC_THEOREM:
        return smc_choose(tab, rise, w, r, rho, p[SL_KAPPA])
    if kind == SMC_CLASSIC:
        return classic_side(p, rise, w, r, rho)
    if kind == SMC_BACKLASH:
        return backlash_side(p, rise, w, r, rho)
    return deadzone_side(p, rise, w, r, rho)


def sign(z):
    """``np.sign`` of a float (NaN stays NaN)."""
    if z > 0.0:
        return 1.0
    if z < 0.0:
        return -1.0
    return z * 0.0


def smc_step(kind, p, rise_tab, fall_tab, x1, x2, w_out):
    """Sliding-mode update: the two one-sided laws blended across the boundary layer,
    ``v = ½(1 − σ) v⁺ + ½(1 + σ) v⁻``, ``σ = sat(s/ε)`` (``sign s`` for ε = 0). Writes the
    internals (controllers.smc.INTERNALS) into ``w_out`` and returns ``v``."""
    s, w, r, rho = sliding_surface(p, x1, x2)
    eps = p[SL_EPSILON]
    if eps > 0:
        z = s / eps
        sigma = -1.0 if z < -1.0 else (1.0 if z > 1.0 else z)
    else:
        sigma = sign(s)
    up = smc_side(kind, p, rise_tab, True, w, r, rho)
    down = smc_side(kind, p, fall_tab, False, w, r, rho)
    v = 0.5 * (1.0 - sigma) * up[0] + 0.5 * (1.0 + sigma) * down[0]
    aim = up if s < 0 else down
    w_out[0], w_out[1], w_out[2], w_out[3], w_out[4] = s, w, rho, sigma, v
    w_out[5], w_out[6], w_out[7], w_out[8] = up[0], down[0], up[1], down[1]
    w_out[9], w_out[10], w_out[11], w_out[12] = aim[1], aim[2], aim[3], aim[4]
    return v
