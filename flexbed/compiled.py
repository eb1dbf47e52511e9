"""The compiled closed loop (``backend=compiled``): numba kernels around MuJoCo's C API.

The whole loop of :class:`~flexbed.simulation.ClosedLoop` — controller update, recording,
the step (the same libmujoco calls as :meth:`Plant.step`), memory commit, ``mj_step1`` — runs
in one ``@njit`` function that calls ``libmujoco`` directly, and the joint torque laws run as
a numba ``@cfunc`` installed as ``mjcb_passive``. The kernels repeat the Python code's
floating-point operations in the same order, so both backends give bit-identical trajectories
(``tests/test_compiled.py``).

Supported: joint laws built from :class:`~hysteresis.Polynomial`, :class:`~hysteresis.Stop`,
:class:`~hysteresis.Play` (alone or in a :class:`~hysteresis.Parallel`), and the controllers
:class:`~controllers.SineTorque`, :class:`~controllers.MotorPD`,
:class:`~controllers.VTSController` and :class:`~controllers.arm.ArmController`. Anything else
raises :class:`UnsupportedBackendError` naming the part, before the run starts.

Callbacks are process-global: the compiled callback reads its model's buffers from a
process-wide pointer table, so one compiled plant is active per process at a time (as with
any MuJoCo callback); it is installed and restored like the Python one.
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import mujoco
import numpy as np
from numba import carray, cfunc, njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from controllers import MotorPD, SineTorque, VTSController
from controllers.arm import ArmController
from hysteresis import Parallel, Play, Polynomial, Stop

from .errors import FlexbedError
from .plant import Plant

__all__ = ["CompiledLoop", "UnsupportedBackendError", "compile_loop"]


class UnsupportedBackendError(FlexbedError):
    """A plant or controller part that has no compiled kernel."""


# --- MuJoCo's C functions, callable from nopython code -------------------------------------
_LIB = ctypes.CDLL(str(next(Path(mujoco.__file__).parent.glob("libmujoco.so*"))))
_C_STEP1 = _LIB.mj_step1
_C_STEP2 = _LIB.mj_step2
_C_CHECKACC = _LIB.mj_checkAcc
for _f in (_C_STEP1, _C_STEP2, _C_CHECKACC):
    _f.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    _f.restype = None
_C_FORWARDSKIP = _LIB.mj_forwardSkip
_C_FORWARDSKIP.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_int]
_C_FORWARDSKIP.restype = None
_C_RUNGEKUTTA = _LIB.mj_RungeKutta
_C_RUNGEKUTTA.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int]
_C_RUNGEKUTTA.restype = None
_STAGE_VEL = int(mujoco.mjtStage.mjSTAGE_VEL)


@intrinsic
def _as_ptr(typingctx, address):
    """An integer address as a ``void*`` (for carray and the C calls)."""
    sig = types.voidptr(address)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)

    return sig, codegen


# --- the joint-law program -----------------------------------------------------------------
# cfg layout: [n_joints, per joint: qadr, dadr, mem_start, damping, n_parts,
#              per part: kind, a, b, mem_offset]   kinds: 0 polynomial, 1 stop, 2 play
_POLY, _STOP, _PLAY = 0.0, 1.0, 2.0
_MAX_CFG = 512


def _parts(op) -> list:
    if type(op) is Parallel:
        return [q for p in op.parts for q in _parts(p)]
    if type(op) in (Polynomial, Stop, Play):  # exact types: a subclass may change the maths
        return [op]
    raise UnsupportedBackendError(
        f"backend=compiled has no kernel for {type(op).__name__}; use backend=python"
    )


def law_program(plant: Plant) -> np.ndarray:
    """Encode the plant's joint laws as the flat ``cfg`` array the kernels interpret."""
    if type(plant).passive is not Plant.passive:
        raise UnsupportedBackendError(
            f"backend=compiled cannot run {type(plant).__name__}, whose passive forces are "
            "Python code; use backend=python"
        )
    if plant.actuators:
        raise UnsupportedBackendError(
            "backend=compiled does not support hysteretic actuators yet; use backend=python"
        )
    cfg = [float(len(plant.joints))]
    for cj, (qadr, dadr, mem) in zip(plant.joints, plant.joint_addresses(), strict=True):
        op = cj.law.torsion_map
        parts = _parts(op)
        if isinstance(op, Parallel) and any(isinstance(p, Parallel) for p in op.parts):
            raise UnsupportedBackendError(
                "backend=compiled: nested Parallel laws are not supported"
            )
        if not isinstance(op, Parallel) and len(parts) != 1:
            raise UnsupportedBackendError("backend=compiled: unsupported law structure")
        cfg += [float(qadr), float(dadr), float(mem.start), cj.law.damping, float(len(parts))]
        offset = 0
        for p in parts:
            if isinstance(p, Polynomial):
                cfg += [_POLY, p.k, p.p, float(offset)]
            elif isinstance(p, Stop):
                cfg += [_STOP, p.stiffness, p.limit, float(offset)]
            else:
                cfg += [_PLAY, p.radius, 0.0, float(offset)]
            offset += p.state_size
    if len(cfg) > _MAX_CFG:
        raise UnsupportedBackendError("backend=compiled: too many joints or law parts")
    out = np.zeros(_MAX_CFG)
    out[: len(cfg)] = cfg
    return out


@njit(cache=True)
def _law_output(x, cfg, base, mem, mem_start):
    """``torsion_map.output(x, memory)`` of the joint whose record starts at ``base``."""
    n_parts = int(cfg[base + 4])
    off = base + 5
    if n_parts == 1:  # a bare operator: no Parallel sum
        kind, a, b, mo = cfg[off], cfg[off + 1], cfg[off + 2], mem_start + int(cfg[off + 3])
        if kind == 0.0:
            return a * x + b * x * x * x
        if kind == 1.0:
            return min(b, max(-b, mem[mo + 1] + a * (x - mem[mo])))
        return max(x - a, min(x + a, mem[mo]))
    total = 0.0
    for _ in range(n_parts):
        kind, a, b, mo = cfg[off], cfg[off + 1], cfg[off + 2], mem_start + int(cfg[off + 3])
        if kind == 0.0:
            y = a * x + b * x * x * x
        elif kind == 1.0:
            y = min(b, max(-b, mem[mo + 1] + a * (x - mem[mo])))
        else:
            y = max(x - a, min(x + a, mem[mo]))
        total += y
        off += 4
    return total


@njit(cache=True)
def _passive_kernel(cfg, qpos, qvel, qfrc, mem):
    n = int(cfg[0])
    base = 1
    for _ in range(n):
        qadr, dadr, mstart = int(cfg[base]), int(cfg[base + 1]), int(cfg[base + 2])
        tau = _law_output(qpos[qadr], cfg, base, mem, mstart) + cfg[base + 3] * qvel[dadr]
        qfrc[dadr] -= tau
        base += 5 + 4 * int(cfg[base + 4])


@njit(cache=True)
def _commit_kernel(cfg, qpos, mem):
    n = int(cfg[0])
    base = 1
    for _ in range(n):
        qadr, mstart, n_parts = int(cfg[base]), int(cfg[base + 2]), int(cfg[base + 4])
        x = qpos[qadr]
        off = base + 5
        for _ in range(n_parts):
            kind, a, b, mo = cfg[off], cfg[off + 1], cfg[off + 2], mstart + int(cfg[off + 3])
            if kind == 1.0:
                y = min(b, max(-b, mem[mo + 1] + a * (x - mem[mo])))
                mem[mo] = x
                mem[mo + 1] = y
            elif kind == 2.0:
                mem[mo] = max(x - a, min(x + a, mem[mo]))
            off += 4
        base += 5 + 4 * n_parts


# Process-wide pointer table read by the passive cfunc:
# [qpos, qvel, qfrc_passive, userdata, cfg, nq, nv, nuserdata, mjData address]
_TABLE = np.zeros(9, dtype=np.int64)
_TABLE_ADDR = _TABLE.ctypes.data


@intrinsic
def _as_int(typingctx, pointer):
    """A ``void*`` as its integer address."""
    sig = types.int64(pointer)

    def codegen(context, builder, signature, args):
        return builder.ptrtoint(args[0], context.get_value_type(types.int64))

    return sig, codegen


@cfunc(types.void(types.voidptr, types.voidptr))
def _passive_cfunc(m, d):  # pragma: no cover - runs inside MuJoCo
    t = carray(_as_ptr(_TABLE_ADDR), 9, np.int64)
    if _as_int(d) != t[8]:  # another model's data: not this plant's joints
        return
    qpos = carray(_as_ptr(t[0]), t[5], np.float64)
    qvel = carray(_as_ptr(t[1]), t[6], np.float64)
    qfrc = carray(_as_ptr(t[2]), t[6], np.float64)
    mem = carray(_as_ptr(t[3]), t[7], np.float64)
    cfg = carray(_as_ptr(t[4]), _MAX_CFG, np.float64)
    _passive_kernel(cfg, qpos, qvel, qfrc, mem)


# --- controller kernels --------------------------------------------------------------------
# kinds: 0 sine, 1 motor PD, 2 VTS, 3 decentralised arm PD + VTS with a reference table
_SINE, _PD, _VTS, _ARM = 0, 1, 2, 3
_MAX_PAR = 64
_ARM_STRIDE = 16
_NO_TABLE = np.zeros((1, 1))


def _inverse_program(inv) -> list[float]:
    hyst = 1.0 if (inv.kind == "hysteretic" and inv.c != 0.0) else 0.0
    return [inv.k, inv.p, inv.c, inv.k_stick, hyst]


def _arm_program(ctl: ArmController) -> tuple[int, np.ndarray, np.ndarray]:
    nj = len(ctl.joints)
    par = np.zeros(3 + _ARM_STRIDE * nj)
    tab = ctl.table
    par[:3] = [nj, tab.period, len(tab.u_ff)]
    for j, (s, iy, ix) in enumerate(zip(ctl.joints, ctl._y_at, ctl._state_at, strict=True)):
        ob = s.observer
        source = {"none": 0.0, "vts": 1.0, "encoder": 2.0}[s.source]
        row = [s.kp, s.kd, source, ob.J, ob.T, ob.B, math.exp(-ob.L * ob.T)]
        row += [*_inverse_program(s.inverse), float(iy), float(ix)]
        par[3 + _ARM_STRIDE * j : 3 + _ARM_STRIDE * j + len(row)] = row
    table = np.column_stack(
        [np.column_stack([tab.u_ff[:, j], tab.theta_ref[:, j], tab.theta_dot_ref[:, j],
                          tab.x_ff[:, j]]) for j in range(nj)]
    )  # fmt: skip
    return _ARM, par, np.ascontiguousarray(table)


def controller_program(ctl) -> tuple[int, np.ndarray, np.ndarray]:
    """``(kind, parameters, table)`` of a supported controller."""
    if type(ctl) is ArmController:  # exact types: a subclass may change the law
        return _arm_program(ctl)
    kind, par = _simple_program(ctl)
    return kind, par, _NO_TABLE


def _simple_program(ctl) -> tuple[int, np.ndarray]:
    par = np.zeros(_MAX_PAR)
    if type(ctl) is SineTorque:
        n = len(ctl.amplitudes)
        if 2 * n + 2 > _MAX_PAR:
            raise UnsupportedBackendError("backend=compiled: too many sine components")
        par[0], par[1] = n, ctl.offset
        par[2 : 2 + n] = ctl.amplitudes
        par[2 + n : 2 + 2 * n] = ctl.frequencies
        return _SINE, par
    if type(ctl) is MotorPD:
        par[:4] = [ctl.kp, ctl.kd, ctl.theta_ref, ctl.u_ff]
        return _PD, par
    if type(ctl) is VTSController:
        ob, inv = ctl.observer, ctl.inverse
        source = {"none": 0.0, "vts": 1.0, "encoder": 2.0}[ctl.source]
        par[:14] = [
            ctl.kp, ctl.kd, ctl.theta_ref, ctl.u_ff, source,
            ob.J, ob.T, ob.B, math.exp(-ob.L * ob.T), *_inverse_program(inv),
        ]  # fmt: skip
        return _VTS, par
    raise UnsupportedBackendError(
        f"backend=compiled has no kernel for controller {type(ctl).__name__}; use backend=python"
    )


@njit(cache=True)
def _cubic_inverse(k, p, y):
    """Same operations as :func:`hysteresis.elementary.cubic_inverse`."""
    if p == 0.0:
        return y / k
    q = y / (2.0 * p)
    r = k / (3.0 * p)
    a = np.cbrt(abs(q) + math.sqrt(q * q + r * r * r))
    return 2.0 * q / (a * a + r + (r * r) / (a * a))


@njit(cache=True)
def _observe(r, started, theta_dot_prev, theta_dot, u_prev, J, T, B, a):
    """VTSObserver.update, same operations."""
    if started:
        tau_mean = u_prev - B * theta_dot_prev - J * (theta_dot - theta_dot_prev) / T
        r = a * r + (1.0 - a) * tau_mean
    return r


@njit(cache=True)
def _invert(r, k, p, c, ks, hyst, state, at):
    """TorsionInverse.invert, same operations; the hysteretic memory is state[at : at + 2]."""
    if hyst == 0.0:
        return _cubic_inverse(k, p, r)
    x_prev, f_prev = state[at], state[at + 1]
    x_hat = _cubic_inverse(k + ks, p, r - f_prev + ks * x_prev)
    f = f_prev + ks * (x_hat - x_prev)
    if abs(f) > c:
        f = math.copysign(c, f)
        x_hat = _cubic_inverse(k, p, r - f)
    state[at] = x_hat
    state[at + 1] = f
    return x_hat


@njit(cache=True)
def _control(kind, par, tab, t, y, state, u, w):
    """One controller update, writing ``u``, ``w`` and ``state`` in place."""
    if kind == 0:
        n = int(par[0])
        acc = 0.0
        for i in range(n):
            acc += par[2 + i] * math.sin(2.0 * math.pi * par[2 + n + i] * t)
        u[0] = par[1] + acc
    elif kind == 1:
        e = par[2] - y[0]
        u[0] = par[3] + par[0] * e - par[1] * y[1]
        w[0] = e
    elif kind == 2:
        theta, theta_dot, u_prev = y[0], y[1], y[2]
        r = _observe(state[0], state[2] != 0.0, state[1], theta_dot, u_prev,
                     par[5], par[6], par[7], par[8])  # fmt: skip
        x_hat = _invert(r, par[9], par[10], par[11], par[12], par[13], state, 3)
        if par[4] == 2.0:
            x_fb = theta - y[3]
        elif par[4] == 1.0:
            x_fb = x_hat
        else:
            x_fb = 0.0
        e = par[2] - theta
        u[0] = par[3] + par[0] * (e + x_fb) - par[1] * theta_dot
        state[0], state[1], state[2] = r, theta_dot, 1.0
        w[0], w[1], w[2] = r, x_hat, e
    else:  # ArmController.step
        nj = int(par[0])
        n = min(max(round(t / par[1]), 0), int(par[2]) - 1)
        started = state[0] != 0.0
        for j in range(nj):
            b = 3 + 16 * j
            kp, kd, src = par[b], par[b + 1], par[b + 2]
            iy, ix = int(par[b + 12]), int(par[b + 13])
            theta, theta_dot, u_prev = y[iy], y[iy + 1], y[iy + 2]
            r = _observe(state[ix], started, state[ix + 1], theta_dot, u_prev,
                         par[b + 3], par[b + 4], par[b + 5], par[b + 6])  # fmt: skip
            x_hat = _invert(r, par[b + 7], par[b + 8], par[b + 9], par[b + 10], par[b + 11],
                            state, ix + 2)  # fmt: skip
            x_ff = tab[n, 4 * j + 3]
            if src == 1.0:
                x_fb = x_hat - x_ff
            elif src == 2.0:
                x_fb = theta - y[iy + 3] - x_ff
            else:
                x_fb = 0.0
            e = tab[n, 4 * j + 1] - theta
            u[j] = tab[n, 4 * j] + kp * (e + x_fb) + kd * (tab[n, 4 * j + 2] - theta_dot)
            state[ix] = r
            state[ix + 1] = theta_dot
            w[3 * j], w[3 * j + 1], w[3 * j + 2] = r, x_hat, e
        state[0] = 1.0


# --- the loop ------------------------------------------------------------------------------
@njit
def _run(
    n_rows, k0, every, m_addr, d_addr, rk4, dt, t0,
    sensordata, gather, ctrl, act, qpos, qvel, qacc, qfrc, tau_idx, mem, mem_n, xpos, xquat,
    cfg, ckind, cpar, ctab, cstate, u, w,
    out_t, out_k, out_sens, out_qpos, out_qvel, out_tau, out_cmd, out_pose, out_mem, out_int,
    last,
):  # fmt: skip
    """Record ``n_rows`` rows; step after every row except, if ``last``, the final one.

    Returns ``(rows written, time, status)``; status 1 means a non-finite or huge state.
    """
    m = _as_ptr(m_addr)
    d = _as_ptr(d_addr)
    t = t0
    y = np.empty(len(gather))
    nb = xpos.shape[0]
    new_state = cstate.copy()
    new_u = u.copy()
    new_w = w.copy()
    for i in range(n_rows):
        k = k0 + i
        new_state[:] = cstate
        new_u[:] = u
        new_w[:] = w
        if k % every == 0:
            for j in range(len(gather)):
                y[j] = sensordata[gather[j]]
            _control(ckind, cpar, ctab, t, y, new_state, new_u, new_w)
        out_t[i] = t
        out_k[i] = k
        out_sens[i, :] = sensordata
        out_qpos[i, :] = qpos
        out_qvel[i, :] = qvel
        for j in range(len(tau_idx)):
            out_tau[i, j] = -qfrc[tau_idx[j]]
        out_cmd[i, :] = new_u
        for b in range(nb):
            for c in range(3):
                out_pose[i, 7 * b + c] = xpos[b, c]
            for c in range(4):
                out_pose[i, 7 * b + 3 + c] = xquat[b, c]
        for j in range(mem_n):
            out_mem[i, j] = mem[j]
        out_int[i, :] = new_w
        if last and i == n_rows - 1:
            return i + 1, t, 0
        for j in range(len(act)):
            ctrl[act[j]] = new_u[j]
        cstate[:] = new_state
        u[:] = new_u
        w[:] = new_w
        if rk4:  # the same sequence as Plant.step
            _C_FORWARDSKIP(m, d, _STAGE_VEL, 0)
            _C_CHECKACC(m, d)
            _C_RUNGEKUTTA(m, d, 4)
        else:
            _C_STEP2(m, d)
        t = t + dt
        _commit_kernel(cfg, qpos, mem)
        _C_STEP1(m, d)
        for j in range(len(qacc)):
            if not (abs(qacc[j]) < 1e10 and abs(qvel[j]) < 1e10):
                return i + 1, t, 1
        for j in range(len(qpos)):
            if not abs(qpos[j]) < 1e10:
                return i + 1, t, 1
    return n_rows, t, 0


class CompiledLoop:
    """Runs a :class:`~flexbed.simulation.ClosedLoop` through the compiled kernels.

    Same interface as the Python loop (``start``, ``run``, ``snapshot``, ``restore``); the
    wrapped loop's controller state is kept in step.
    """

    def __init__(self, loop) -> None:
        self.loop = loop
        plant = loop.plant
        self.cfg = law_program(plant)
        self.ckind, self.cpar, self.ctab = controller_program(loop.controller)

    @contextmanager
    def callback_installed(self) -> Iterator[None]:
        """Install the compiled passive callback for this plant, capture MuJoCo's warnings;
        both are restored on exit."""
        from .callbacks import captured_warnings

        plant = self.loop.plant
        d = plant.data
        previous = mujoco.get_mjcb_passive()
        saved = _TABLE.copy()
        _TABLE[:] = [
            d.qpos.ctypes.data, d.qvel.ctypes.data, d.qfrc_passive.ctypes.data,
            d.userdata.ctypes.data, self.cfg.ctypes.data,
            plant.model.nq, plant.model.nv, max(plant.model.nuserdata, 1), d._address,
        ]  # fmt: skip
        mujoco.set_mjcb_passive(_passive_cfunc.ctypes)
        try:
            with captured_warnings(plant.warnings):
                yield
        finally:
            mujoco.set_mjcb_passive(previous)
            _TABLE[:] = saved

    def start(self) -> None:
        self.loop.start()

    def snapshot(self):
        return self.loop.snapshot()

    def restore(self, snap) -> None:
        self.loop.restore(snap)

    def run(self, n_steps: int, recorder=None, progress=None):
        """Advance ``n_steps`` physics steps (see :meth:`ClosedLoop.run`)."""
        from .errors import DivergenceError
        from .simulation import LoopResult, LoopState

        loop = self.loop
        start = loop.loop_state()
        plant = loop.plant
        m, d = plant.model, plant.data
        plant.refresh()
        ctl = loop.controller
        chunk = recorder.chunk_size if recorder is not None else 10_000
        groups = loop.channel_groups()
        n_int = len(ctl.internal_names)
        cstate = np.zeros(max(len(start.controller), 5))  # room for the VTS inverse memory
        cstate[: len(start.controller)] = start.controller
        u = np.array(start.command, dtype=float)
        w = np.zeros(max(n_int, 3))
        w[:n_int] = start.internals
        rk4 = m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
        mem_n = plant.memory_size
        rows_total = n_steps + 1
        k0, done, status, rows = start.step, 0, 0, 0
        width = {g: len(v) for g, v in groups.items()}
        out_t = np.empty(0)
        next_k = k0  # the loop's step index after the rows done so far
        try:
            while done < rows_total:
                n = min(chunk, rows_total - done)
                final = done + n == rows_total
                out = {
                    g: np.empty((n, width[g]))
                    for g in ("plant/sensors", "plant/qpos", "plant/qvel", "plant/joint_torque",
                              "controller/command", "plant/body_pose")
                }  # fmt: skip
                out_mem = np.empty((n, max(mem_n, 1)))
                out_int = np.empty((n, max(n_int, 3)))
                out_t = np.empty(n)
                out_k = np.empty(n, dtype=np.int64)
                rows, _, status = _run(
                    n, k0 + done, loop.control_every, m._address, d._address, rk4,
                    m.opt.timestep, d.time, d.sensordata, loop.sensor_index, d.ctrl,
                    loop.actuator_index, d.qpos, d.qvel, d.qacc, d.qfrc_passive,
                    loop.torque_dofs, d.userdata, mem_n, d.xpos[1:], d.xquat[1:],
                    self.cfg, self.ckind, self.cpar, self.ctab, cstate, u, w,
                    out_t, out_k, out["plant/sensors"], out["plant/qpos"], out["plant/qvel"],
                    out["plant/joint_torque"], out["controller/command"], out["plant/body_pose"],
                    out_mem, out_int, final,
                )  # fmt: skip
                done += rows
                # Every row was followed by a step except the final row of the run and a row
                # whose step diverged: those leave the index on themselves, as the Python loop.
                next_k = k0 + done - 1 if (final or status) else k0 + done
                if recorder is not None:
                    values = {g: v[:rows] for g, v in out.items()}
                    if mem_n:
                        values["hysteresis/memory"] = out_mem[:rows, :mem_n]
                    if n_int:
                        values["controller/internals"] = out_int[:rows, :n_int]
                    recorder.extend(out_t[:rows], out_k[:rows], values)
                if progress is not None:
                    progress(done - 1)
                if status:
                    break
        finally:
            loop.set_loop_state(LoopState(cstate[: len(start.controller)], u, w[:n_int], next_k))
            if recorder is not None:
                recorder.flush()
        if status:
            raise DivergenceError.in_step(float(out_t[rows - 1]), next_k, plant.last_warning())
        return LoopResult(steps=done - 1, time=float(d.time))


def compile_loop(loop) -> CompiledLoop:
    """The compiled form of ``loop``; raises :class:`UnsupportedBackendError` if impossible."""
    return CompiledLoop(loop)
