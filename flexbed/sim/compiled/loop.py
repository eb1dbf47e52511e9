"""The compiled closed loop (``backend=compiled``) and the hybrid loop (``backend=hybrid``).

The compiled loop runs :meth:`ClosedLoop.run` — controller update, recording, the step (the
libmujoco calls of :meth:`Plant.step`), memory commit, ``mj_step1``, the divergence check — in one
``njit`` function that calls ``libmujoco`` directly; the plant's laws run in the compiled
callbacks (:mod:`flexbed.sim.compiled.callbacks`). The hybrid loop is the Python loop and controller
with those compiled callbacks and commit. Both call the shared kernels only.
"""

from __future__ import annotations

import ctypes
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path

import mujoco
import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from flexbed.sim.compiled.callbacks import _as_ptr, installed
from flexbed.sim.compiled.kernels import control, plant_commit
from flexbed.sim.compiled.programs import controller_program, plant_program
from flexbed.sim.plant import BAD_WARNINGS

__all__ = ["CompiledLoop", "HybridLoop"]

# --- MuJoCo's C functions, called from nopython code through their addresses (passed as
# arguments, so that the compiled loop holds no process-specific constant and can be cached)
_LIB = ctypes.CDLL(str(next(Path(mujoco.__file__).parent.glob("libmujoco.so*"))))
_ADDR = {
    name: ctypes.cast(getattr(_LIB, name), ctypes.c_void_p).value
    for name in ("mj_step1", "mj_step2", "mj_checkAcc", "mj_forwardSkip", "mj_RungeKutta")
}
_FNS = np.array(
    [_ADDR[n] for n in ("mj_step1", "mj_step2", "mj_checkAcc", "mj_forwardSkip", "mj_RungeKutta")],
    dtype=np.int64,
)


@intrinsic
def _call_md(typingctx, fn, m, d):
    """``fn(m, d)`` for a C function ``void fn(const mjModel*, mjData*)`` at address ``fn``."""
    sig = types.void(types.int64, types.voidptr, types.voidptr)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.VoidType(), [cgutils.voidptr_t, cgutils.voidptr_t])
        builder.call(builder.inttoptr(args[0], fnty.as_pointer()), [args[1], args[2]])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _call_mdi(typingctx, fn, m, d, i):
    """``fn(m, d, i)`` for ``void fn(const mjModel*, mjData*, int)``."""
    sig = types.void(types.int64, types.voidptr, types.voidptr, types.int32)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(
            ir.VoidType(), [cgutils.voidptr_t, cgutils.voidptr_t, ir.IntType(32)]
        )
        builder.call(builder.inttoptr(args[0], fnty.as_pointer()), list(args[1:]))
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _call_mdii(typingctx, fn, m, d, i, j):
    """``fn(m, d, i, j)`` for ``void fn(const mjModel*, mjData*, int, int)``."""
    sig = types.void(types.int64, types.voidptr, types.voidptr, types.int32, types.int32)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(
            ir.VoidType(),
            [cgutils.voidptr_t, cgutils.voidptr_t, ir.IntType(32), ir.IntType(32)],
        )
        builder.call(builder.inttoptr(args[0], fnty.as_pointer()), list(args[1:]))
        return context.get_dummy_value()

    return sig, codegen


_STAGE_VEL = int(mujoco.mjtStage.mjSTAGE_VEL)
_BAD0, _BAD1, _BAD2 = (int(w) for w in BAD_WARNINGS)


@njit(cache=True)
def _run(
    fns, n_rows, k0, every, m_addr, d_addr, rk4, dt, t0,
    sensordata, gather, ctrl, act, qpos, qvel, qfrc, tau_idx, mem, mem_n, xpos, xquat, warn,
    cfg, par, ckind, csub, cpar, ctab, crise, cfall, cstate, u, w,
    out_t, out_k, out_sens, out_qpos, out_qvel, out_tau, out_cmd, out_pose, out_mem, out_int,
    last,
):  # fmt: skip
    """Record ``n_rows`` rows; step after every row except, if ``last``, the final one.

    Returns ``(rows written, time, status)``; status 1: MuJoCo flagged a bad state
    (:data:`flexbed.sim.plant.BAD_WARNINGS`, the rule of :meth:`Plant.step`).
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
            control(ckind, csub, cpar, ctab, crise, cfall, t, y, cstate, new_state, new_u, new_w)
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
            _call_mdii(fns[3], m, d, np.int32(_STAGE_VEL), np.int32(0))
            _call_md(fns[2], m, d)
            _call_mdi(fns[4], m, d, np.int32(4))
        else:
            _call_md(fns[1], m, d)
        t = t + dt
        plant_commit(cfg, par, qpos, ctrl, mem)
        _call_md(fns[0], m, d)
        if warn[_BAD0] or warn[_BAD1] or warn[_BAD2]:
            return i + 1, t, 1
    return n_rows, t, 0


class _CompiledPlant:
    """Shared by both loops: the plant's program and the compiled callbacks."""

    def __init__(self, loop) -> None:
        self.loop = loop
        self.plant_program = plant_program(loop.plant)

    def start(self) -> None:
        self.loop.start()

    def snapshot(self):
        return self.loop.snapshot()

    def restore(self, snap) -> None:
        self.loop.restore(snap)

    def channel_groups(self):
        return self.loop.channel_groups()


class HybridLoop(_CompiledPlant):
    """The Python loop and controller with the compiled plant callbacks and commit."""

    @contextmanager
    def callback_installed(self) -> Iterator[None]:
        plant, prog = self.loop.plant, self.plant_program
        d = plant.data

        def commit() -> None:
            plant_commit(prog.cfg, prog.par, d.qpos, d.ctrl, d.userdata)

        with ExitStack() as stack:
            stack.enter_context(installed(plant, prog))
            stack.enter_context(plant.commit_replaced(commit))
            yield

    def run(self, n_steps: int, recorder=None, progress=None):
        return self.loop.run(n_steps, recorder, progress)


class CompiledLoop(_CompiledPlant):
    """Runs a :class:`~flexbed.sim.simulation.ClosedLoop` through the compiled kernels.

    Same interface as the Python loop (``start``, ``run``, ``snapshot``, ``restore``); the
    wrapped loop's controller state is kept in step.
    """

    def __init__(self, loop) -> None:
        super().__init__(loop)
        self.controller_program = controller_program(loop.controller)

    def callback_installed(self):
        """Install the compiled callbacks for this plant (see :func:`installed`)."""
        return installed(self.loop.plant, self.plant_program)

    def run(self, n_steps: int, recorder=None, progress=None):
        """Advance ``n_steps`` physics steps (see :meth:`ClosedLoop.run`)."""
        from flexbed import signals
        from flexbed.errors import DivergenceError
        from flexbed.sim.simulation import LoopResult, LoopState

        loop = self.loop
        start = loop.loop_state()
        plant = loop.plant
        m, d = plant.model, plant.data
        plant.refresh()
        ctl = loop.controller
        cp, pp = self.controller_program, self.plant_program
        chunk = recorder.chunk_size if recorder is not None else 10_000
        groups = loop.channel_groups()
        n_int = len(ctl.internal_names)
        cstate = np.array(start.controller, dtype=float)
        u = np.array(start.command, dtype=float)
        w = np.array(start.internals, dtype=float)
        rk4 = m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
        mem_n = plant.memory_size
        rows_total = n_steps + 1
        k0, done, status, rows = start.step, 0, 0, 0
        width = {g: len(v) for g, v in groups.items()}
        out_t = np.empty(0)
        next_k = k0  # the loop's step index after the rows done so far
        warn = d.warning.number
        release = None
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
                out_int = np.empty((n, max(n_int, 1)))
                out_t = np.empty(n)
                out_k = np.empty(n, dtype=np.int64)
                # A signal must not land between the chunk's physics and its recording: the
                # loop state would count rows the trace does not hold.
                release = signals.hold()
                rows, _, status = _run(
                    _FNS, n, k0 + done, loop.control_every, m._address, d._address, rk4,
                    m.opt.timestep, d.time, d.sensordata, loop.sensor_index, d.ctrl,
                    loop.actuator_index, d.qpos, d.qvel, d.qfrc_passive,
                    loop.torque_dofs, d.userdata, mem_n, d.xpos[1:], d.xquat[1:], warn,
                    pp.cfg, pp.par, cp.kind, cp.sub, cp.par, cp.table, cp.rise, cp.fall,
                    cstate, u, w if n_int else np.zeros(1),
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
                release()
                if progress is not None:
                    progress(done - 1)
                if status:
                    break
        finally:
            loop.set_loop_state(LoopState(cstate, u, w[:n_int], next_k))
            if recorder is not None:
                recorder.flush()
            if release is not None:
                release()  # idempotent; raises a signal deferred by an exception's path
        if status:
            raise DivergenceError.in_step(float(out_t[rows - 1]), next_k, plant.last_warning())
        return LoopResult(steps=done - 1, time=float(d.time))
