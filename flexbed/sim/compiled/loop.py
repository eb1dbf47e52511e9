"""The compiled closed loop (``backend=compiled``) and the hybrid loop (``backend=hybrid``).

Both loops record and step through the same two compiled functions, which call ``libmujoco``
directly and reach every buffer through one integer table of addresses (:class:`_Wiring`):

* :func:`_record` writes row ``i`` of the chunk being recorded (what :meth:`ClosedLoop.run`
  records: sensors, qpos, qvel, joint torques, command, body poses, memory, internals);
* :func:`_advance` applies the command and steps: the libmujoco calls of :meth:`Plant.step`,
  the memory commit, ``mj_step1`` and the divergence rule (:data:`~flexbed.sim.plant.BAD_WARNINGS`).

The compiled loop (:func:`_run`) runs the controller's kernel, :func:`_record` and
:func:`_advance` for a whole chunk in one call. The hybrid loop calls the Python controller in
a Python loop and :func:`_hybrid_row` (record + advance) once per step. The plant's laws run in
the compiled callbacks (:mod:`flexbed.sim.compiled.callbacks`). All of it calls the shared
kernels only.
"""

from __future__ import annotations

import ctypes
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager

import mujoco
import numpy as np
from llvmlite import ir
from numba import carray, njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from flexbed.sim.callbacks import LIBMUJOCO
from flexbed.sim.compiled.callbacks import _as_ptr, installed
from flexbed.sim.compiled.kernels import (
    control,
    diverged,
    joint_torques,
    plant_commit,
    plant_hold_speed,
)
from flexbed.sim.compiled.programs import controller_program, plant_program
from flexbed.sim.plant import BAD_WARNING_INDICES
from flexbed.sim.plant_kernels import (
    CHECK_ACC,
    COMMIT,
    FORWARD_SKIP_VEL,
    HOLD_SPEED,
    RUNGE_KUTTA_4,
    STEP1,
    STEP2,
    STEP_OTHER,
    STEP_RK4,
)
from flexbed.traces.channels import COMMAND_GROUP

__all__ = ["CompiledLoop", "HybridLoop"]

# --- MuJoCo's C functions, called from nopython code through their addresses (kept in the
# wiring table, so that the compiled code holds no process-specific constant and can be cached)
_FN_ADDR = {
    entry: ctypes.cast(getattr(LIBMUJOCO, name), ctypes.c_void_p).value
    for entry, name in (("step1", "mj_step1"), ("step2", "mj_step2"), ("check_acc", "mj_checkAcc"),
                        ("forward_skip", "mj_forwardSkip"), ("runge_kutta", "mj_RungeKutta"))
}  # fmt: skip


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


# MuJoCo's constants reach the compiled code at run time, through the wiring table
_MJ_STAGE_VEL = int(mujoco.mjtStage.mjSTAGE_VEL)
_MJ_N_WARNING = int(mujoco.mjtWarning.mjNWARNING)

# --- the wiring table: entry name -> index (addresses, then sizes)
_ENTRIES = (
    "step1", "step2", "check_acc", "forward_skip", "runge_kutta",
    "m", "d", "rk4",
    "sensordata", "n_sens", "gather", "n_gather", "ctrl", "n_ctrl", "act", "n_act",
    "qpos", "nq", "qvel", "nv", "qfrc", "tau", "n_tau", "userdata", "n_user", "mem_n",
    "xpos", "xquat", "n_body", "warn", "warn_stride", "n_warn", "bad", "n_bad", "stage_vel",
    "cfg", "n_cfg", "par", "n_par", "n_int",
    "rows", "out_t", "out_k", "out_sens", "out_qpos", "out_qvel", "out_tau", "out_cmd",
    "out_pose", "out_mem", "out_int",
)  # fmt: skip
_AT = {name: i for i, name in enumerate(_ENTRIES)}
(_STEP1, _STEP2, _CHECK_ACC, _FORWARD_SKIP, _RUNGE_KUTTA, _M, _D, _RK4, _SENS, _NS, _GATHER, _NG,
 _CTRL, _NC, _ACT, _NA, _QPOS, _NQ, _QVEL, _NV, _QFRC, _TAU, _NT, _USER, _NUSER, _MEMN, _XPOS,
 _XQUAT, _NB, _WARN, _WSTRIDE, _NWARN, _BAD, _NBAD, _STAGE_VEL, _CFG, _NCFG, _PAR, _NPAR, _NINT,
 _ROWS, _OUT_T, _OUT_K,
 _OUT_SENS, _OUT_QPOS, _OUT_QVEL, _OUT_TAU, _OUT_CMD, _OUT_POSE, _OUT_MEM,
 _OUT_INT) = range(len(_ENTRIES))  # fmt: skip


@njit(inline="always")
def _f64(ctx, at, n):
    return carray(_as_ptr(ctx[at]), n, np.float64)


@njit(inline="always")
def _i64(ctx, at, n):
    return carray(_as_ptr(ctx[at]), n, np.int64)


@njit(inline="always")
def _rows(ctx, at, width):
    return carray(_as_ptr(ctx[at]), (ctx[_ROWS], width), np.float64)


@njit(cache=True, inline="always")
def _record(ctx, i, t, k, u, w):
    """Row ``i`` of the chunk: time ``t``, step ``k``, the state, command ``u``, internals ``w``."""
    ns, nq, nv, nt, nb = ctx[_NS], ctx[_NQ], ctx[_NV], ctx[_NT], ctx[_NB]
    _f64(ctx, _OUT_T, ctx[_ROWS])[i] = t
    _i64(ctx, _OUT_K, ctx[_ROWS])[i] = k
    _rows(ctx, _OUT_SENS, ns)[i, :] = _f64(ctx, _SENS, ns)
    _rows(ctx, _OUT_QPOS, nq)[i, :] = _f64(ctx, _QPOS, nq)
    _rows(ctx, _OUT_QVEL, nv)[i, :] = _f64(ctx, _QVEL, nv)
    joint_torques(_f64(ctx, _QFRC, nv), _i64(ctx, _TAU, nt), _rows(ctx, _OUT_TAU, nt)[i])
    _rows(ctx, _OUT_CMD, ctx[_NA])[i, :] = u
    xpos, xquat = _f64(ctx, _XPOS, 3 * (nb + 1)), _f64(ctx, _XQUAT, 4 * (nb + 1))
    pose = _rows(ctx, _OUT_POSE, 7 * nb)
    for b in range(nb):  # body 0, the world, is not recorded
        for c in range(3):
            pose[i, 7 * b + c] = xpos[3 * (b + 1) + c]
        for c in range(4):
            pose[i, 7 * b + 3 + c] = xquat[4 * (b + 1) + c]
    mem_n, n_int = ctx[_MEMN], ctx[_NINT]
    if mem_n:  # the buffers are at least one column wide (see _Wiring.new_chunk)
        _rows(ctx, _OUT_MEM, mem_n)[i, :] = _f64(ctx, _USER, ctx[_NUSER])[:mem_n]
    if n_int:
        _rows(ctx, _OUT_INT, n_int)[i, :] = w[:n_int]


@njit(inline="always")
def _do(ctx, op, m, d, ctrl):
    """Operation ``op`` of :mod:`flexbed.sim.plant_kernels`' step order."""
    if op == FORWARD_SKIP_VEL:
        _call_mdii(ctx[_FORWARD_SKIP], m, d, np.int32(ctx[_STAGE_VEL]), np.int32(0))
    elif op == CHECK_ACC:
        _call_md(ctx[_CHECK_ACC], m, d)
    elif op == RUNGE_KUTTA_4:
        _call_mdi(ctx[_RUNGE_KUTTA], m, d, np.int32(4))
    elif op == STEP2:
        _call_md(ctx[_STEP2], m, d)
    elif op == COMMIT:
        plant_commit(
            _f64(ctx, _CFG, ctx[_NCFG]), _f64(ctx, _PAR, ctx[_NPAR]),
            _f64(ctx, _QPOS, ctx[_NQ]), _f64(ctx, _QVEL, ctx[_NV]), ctrl,
            _f64(ctx, _USER, ctx[_NUSER]),
        )  # fmt: skip
    elif op == STEP1:
        _call_md(ctx[_STEP1], m, d)
    elif op == HOLD_SPEED:
        plant_hold_speed(
            _f64(ctx, _CFG, ctx[_NCFG]), _f64(ctx, _QVEL, ctx[_NV]), _f64(ctx, _USER, ctx[_NUSER])
        )


@njit(cache=True, inline="always")
def _advance(ctx, u):
    """Apply ``u`` and take one step in :meth:`Plant.step`'s order
    (:data:`~flexbed.sim.plant_kernels.STEP_RK4` / ``STEP_OTHER``); 1 if MuJoCo flagged a bad
    state (:func:`~flexbed.sim.plant_kernels.diverged`, the warnings of
    :data:`~flexbed.sim.plant.BAD_WARNINGS` from the wiring table)."""
    m, d = _as_ptr(ctx[_M]), _as_ptr(ctx[_D])
    ctrl, act = _f64(ctx, _CTRL, ctx[_NC]), _i64(ctx, _ACT, ctx[_NA])
    for j in range(len(act)):
        ctrl[act[j]] = u[j]
    if ctx[_RK4]:
        for op in STEP_RK4:
            _do(ctx, op, m, d, ctrl)
    else:
        for op in STEP_OTHER:
            _do(ctx, op, m, d, ctrl)
    s = ctx[_WSTRIDE]
    warn = carray(_as_ptr(ctx[_WARN]), ctx[_NWARN] * s, np.int32)
    if diverged(warn, s, _i64(ctx, _BAD, ctx[_NBAD])):
        return 1
    return 0


@njit(cache=True)
def _hybrid_row(ctx, i, t, k, u, w, keep, last):
    """One step of the hybrid loop: :func:`_record` row ``i`` if ``keep``, then (unless
    ``last``) :func:`_advance`. Returns the status of :func:`_advance` (0 for the last row)."""
    if keep:
        _record(ctx, i, t, k, u, w)
    if last:
        return 0
    return _advance(ctx, u)


@njit(inline="always")
def _borrow(a):
    """``a`` without its reference count: passing it to a call that is not inlined then costs
    no atomic increment (the caller keeps ``a`` alive)."""
    return carray(_as_ptr(a.ctypes.data), a.shape, a.dtype)


@njit(cache=True)
def _run(ctx, n_rows, k0, k_end, every, keep, dt, t0, ckind, csub, cpar, ctab, crise, cfall,
         cstate, u, w, scratch):  # fmt: skip
    """From step ``k0`` on, run the controller's kernel every ``every`` steps and step, keeping
    the row of every step ``k ≡ 0 (mod keep)`` and of ``k_end``; stop at ``k_end`` (recorded,
    not applied) or before the step whose row would be the ``n_rows + 1``-th. ``scratch``:
    ``(y, state, u, w)`` buffers of the sensor, state, command and internals sizes. Returns
    ``(rows written, step reached, its time, status)``; status 1: MuJoCo flagged a bad state
    in the step from the step reached."""
    sens, gather = _f64(ctx, _SENS, ctx[_NS]), _i64(ctx, _GATHER, ctx[_NG])
    cpar, ctab, crise, cfall = _borrow(cpar), _borrow(ctab), _borrow(crise), _borrow(cfall)
    cstate, u, w = _borrow(cstate), _borrow(u), _borrow(w)
    y, new_state = _borrow(scratch[0]), _borrow(scratch[1])
    new_u, new_w = _borrow(scratch[2]), _borrow(scratch[3])
    t = t0
    k = k0
    i = 0
    while True:
        kept = k % keep == 0 or k == k_end
        if kept and i == n_rows:
            return i, k, t, 0
        new_state[:] = cstate
        new_u[:] = u
        new_w[:] = w
        if k % every == 0:
            for j in range(len(gather)):
                y[j] = sens[gather[j]]
            control(ckind, csub, cpar, ctab, crise, cfall, t, y, cstate, new_state, new_u, new_w)
        if kept:
            _record(ctx, i, t, k, new_u, new_w)
            i += 1
        if k == k_end:
            return i, k, t, 0
        cstate[:] = new_state
        u[:] = new_u
        w[:] = new_w
        status = _advance(ctx, u)
        if status:
            return i, k, t, 1
        t = t + dt
        k += 1


_OUT_GROUPS = (
    ("plant/sensors", "out_sens"),
    ("plant/qpos", "out_qpos"),
    ("plant/qvel", "out_qvel"),
    ("plant/joint_torque", "out_tau"),
    (COMMAND_GROUP, "out_cmd"),
    ("plant/body_pose", "out_pose"),
)


class _Wiring:
    """The wiring table of one loop: the addresses and sizes of everything :func:`_record`
    and :func:`_advance` touch, and the arrays they point into (kept alive here)."""

    def __init__(self, loop, program) -> None:
        plant = loop.plant
        m, d = plant.model, plant.data
        self.ctx = np.zeros(len(_ENTRIES), dtype=np.int64)
        self._keep: list[np.ndarray] = []
        gather = self._own(loop.sensor_index, np.int64)
        act = self._own(loop.actuator_index, np.int64)
        tau = self._own(loop.torque_dofs, np.int64)
        bad = self._own(BAD_WARNING_INDICES, np.int64)
        warn = d.warning.number
        if warn.dtype != np.int32 or warn.strides[0] % 4 or warn.size != _MJ_N_WARNING:
            raise RuntimeError("mjData.warning.number is not mjNWARNING int32 counters")
        self.mem_n = plant.memory_size
        self.n_int = len(loop.controller.internal_names)
        self.groups = loop.channel_groups()
        sizes = {
            "m": m._address, "d": d._address, "rk4": int(m.opt.integrator ==
                                                         mujoco.mjtIntegrator.mjINT_RK4),
            "sensordata": d.sensordata.ctypes.data, "n_sens": d.sensordata.size,
            "gather": gather.ctypes.data, "n_gather": gather.size,
            "ctrl": d.ctrl.ctypes.data, "n_ctrl": d.ctrl.size,
            "act": act.ctypes.data, "n_act": act.size,
            "qpos": d.qpos.ctypes.data, "nq": m.nq, "qvel": d.qvel.ctypes.data, "nv": m.nv,
            "qfrc": d.qfrc_passive.ctypes.data, "tau": tau.ctypes.data, "n_tau": tau.size,
            "userdata": d.userdata.ctypes.data, "n_user": d.userdata.size, "mem_n": self.mem_n,
            "xpos": d.xpos.ctypes.data, "xquat": d.xquat.ctypes.data, "n_body": m.nbody - 1,
            "warn": warn.ctypes.data, "warn_stride": warn.strides[0] // 4, "n_warn": warn.size,
            "bad": bad.ctypes.data, "n_bad": bad.size, "stage_vel": _MJ_STAGE_VEL,
            "cfg": program.cfg.ctypes.data, "n_cfg": program.cfg.size,
            "par": program.par.ctypes.data, "n_par": program.par.size, "n_int": self.n_int,
            **_FN_ADDR,
        }  # fmt: skip
        for name, value in sizes.items():
            self.ctx[_AT[name]] = value
        floats = (d.sensordata, d.ctrl, d.qpos, d.qvel, d.qfrc_passive, d.userdata, d.xpos,
                  d.xquat, program.cfg, program.par)  # fmt: skip
        for a in floats:
            if not a.flags.c_contiguous or a.dtype != np.float64:
                raise RuntimeError("an mjData/program buffer is not contiguous float64")
        self._keep += [*floats, warn]
        self.out: dict[str, np.ndarray] = {}

    def _own(self, a, dtype) -> np.ndarray:
        a = np.ascontiguousarray(a, dtype=dtype)
        self._keep.append(a)
        return a

    def new_chunk(self, n: int) -> None:
        """Fresh buffers for ``n`` rows, pointed at by the table."""
        width = {g: len(v) for g, v in self.groups.items()}
        out = {name: np.empty((n, width[g])) for g, name in _OUT_GROUPS}
        out["out_mem"] = np.empty((n, max(self.mem_n, 1)))
        out["out_int"] = np.empty((n, max(self.n_int, 1)))
        out["out_t"] = np.empty(n)
        out["out_k"] = np.empty(n, dtype=np.int64)
        for name, a in out.items():
            self.ctx[_AT[name]] = a.ctypes.data
        self.ctx[_ROWS] = n
        self.out = out

    def to_recorder(self, recorder, rows: int) -> None:
        """Hand the first ``rows`` rows of the chunk to ``recorder``."""
        out = self.out
        values = {g: out[name][:rows] for g, name in _OUT_GROUPS}
        if self.mem_n:
            values["hysteresis/memory"] = out["out_mem"][:rows, : self.mem_n]
        if self.n_int:
            values["controller/internals"] = out["out_int"][:rows, : self.n_int]
        recorder.extend(out["out_t"][:rows], out["out_k"][:rows], values)


class _CompiledPlant:
    """Shared by both loops: the plant's program, the compiled callbacks and the chunked run."""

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

    def callback_installed(self):
        """Install the compiled callbacks for this plant (see :func:`installed`)."""
        return installed(self.loop.plant, self.plant_program)

    def run(self, n_steps: int, recorder=None, progress=None):
        """Advance ``n_steps`` physics steps (see :meth:`ClosedLoop.run`), in chunks of the
        recorder's size, each recorded whole before a signal is let through."""
        from flexbed import signals
        from flexbed.errors import DivergenceError
        from flexbed.sim.simulation import LoopResult, LoopState

        loop = self.loop
        start = loop.loop_state()
        plant = loop.plant
        plant.refresh()
        wiring = _Wiring(loop, self.plant_program)
        chunk = recorder.chunk_size if recorder is not None else 10_000
        k0 = start.step
        k_end = k0 + n_steps
        keep = loop.record_every
        rows_total = kept_rows(k0, k_end, keep)
        done, status = 0, 0
        carry = self._begin(start, wiring)
        carry.k = k0  # the loop's step index after the rows done so far
        release = None
        try:
            while done < rows_total:
                n = min(chunk, rows_total - done)
                wiring.new_chunk(n)
                # A signal must not land between the chunk's physics and its recording: the
                # loop state would count rows the trace does not hold.
                release = signals.hold()
                try:
                    self._chunk(wiring, carry, n, k_end, keep)
                finally:
                    rows, status = carry.rows, carry.status
                    done += rows
                    if recorder is not None and rows:
                        wiring.to_recorder(recorder, rows)
                release()
                if status:  # the step's own error (below), as Plant.step raises it
                    break
                if progress is not None:
                    progress(carry.k - k0)
        finally:
            loop.set_loop_state(carry.loop_state(carry.k, LoopState))
            if recorder is not None:
                recorder.flush()
            if release is not None:
                release()  # idempotent; raises a signal deferred by an exception's path
        if status:
            raise DivergenceError.in_step(carry.t, carry.k, plant.last_warning())
        return LoopResult(steps=carry.k - k0, time=float(plant.data.time))


def kept_rows(k0: int, k_end: int, keep: int) -> int:
    """The rows a run from step ``k0`` to ``k_end`` keeps: steps ``k ≡ 0 (mod keep)`` and
    ``k_end``."""
    return k_end // keep - (k0 - 1) // keep + (k_end % keep != 0)  # floor division


class _Carry:
    """What a chunk leaves to the next: the controller state, the command applied and the
    internals of the last step, the rows it wrote, the step index ``k`` and time ``t`` it
    reached (the step it stopped before, or the final or failing one), its status."""

    def __init__(self, state, u, w, n_int: int) -> None:
        self.state, self.u, self.w, self.n_int = state, u, w, n_int
        self.rows, self.status, self.k, self.t = 0, 0, 0, 0.0

    def loop_state(self, step: int, cls):
        return cls(self.state, self.u.copy(), self.w[: self.n_int].copy(), step)


class HybridLoop(_CompiledPlant):
    """The Python controller in a Python loop; recording, stepping and the plant's laws compiled.

    A loop with a non-ideal sensing/actuation layer runs :meth:`ClosedLoop.run` itself (that
    layer is Python code of the loop) with the compiled callbacks and commit.
    """

    @contextmanager
    def callback_installed(self) -> Iterator[None]:
        plant, prog = self.loop.plant, self.plant_program
        d = plant.data

        def commit() -> None:
            plant_commit(prog.cfg, prog.par, d.qpos, d.qvel, d.ctrl, d.userdata)

        with ExitStack() as stack:
            stack.enter_context(installed(plant, prog))
            stack.enter_context(plant.commit_replaced(commit))
            yield

    def run(self, n_steps: int, recorder=None, progress=None):
        if getattr(self.loop, "sensing", None) is not None and not self.loop.sensing.ideal:
            return self.loop.run(n_steps, recorder, progress)
        return super().run(n_steps, recorder, progress)

    def _begin(self, start, wiring) -> _Carry:
        return _Carry(start.controller, _floats(start.command), _floats(start.internals),
                      wiring.n_int)  # fmt: skip

    def _chunk(self, wiring, carry: _Carry, n: int, k_end: int, keep: int) -> None:
        loop = self.loop
        ctl, every = loop.controller, loop.control_every
        d = loop.plant.data
        sensordata, gather = d.sensordata, loop.sensor_index
        ctx, row = wiring.ctx, _hybrid_row
        n_act, n_int = len(loop.actuator_index), wiring.n_int
        state, u, w = carry.state, carry.u, carry.w
        k, i = carry.k, 0
        carry.rows = carry.status = 0
        try:
            while True:
                t = d.time
                kept = k % keep == 0 or k == k_end
                if kept and i == n:  # the chunk is full: stop before this step
                    break
                new_state, new_u, new_w = state, u, w
                if k % every == 0:
                    new_u, new_state, new_w = ctl.step(t, sensordata[gather], state)
                    new_u, new_w = _floats(new_u, n_act), _floats(new_w, n_int)
                last = k == k_end
                status = row(ctx, i, t, k, new_u, new_w, kept, last)
                if kept:
                    i += 1
                    carry.rows = i
                if last:  # recorded, not applied (as ClosedLoop.run)
                    break
                state, u, w = new_state, new_u, new_w
                if status:
                    carry.status = 1
                    break
                k += 1
        finally:  # on an exception from the controller, the loop state stays on step k
            carry.state, carry.u, carry.w, carry.k, carry.t = state, u, w, k, t


def _floats(a, n: int | None = None) -> np.ndarray:
    """``a`` as the contiguous float64 array the compiled row reads (no copy when it is one);
    with ``n``, it must hold exactly ``n`` values (the compiled code does not check bounds)."""
    if type(a) is not np.ndarray or a.dtype != np.float64 or not a.flags.c_contiguous:
        a = np.ascontiguousarray(a, dtype=np.float64)
    if n is not None and a.shape != (n,):
        raise ValueError(f"the controller returned {a.size} values where {n} are expected")
    return a


class CompiledLoop(_CompiledPlant):
    """Runs a :class:`~flexbed.sim.simulation.ClosedLoop` through the compiled kernels.

    Same interface as the Python loop (``start``, ``run``, ``snapshot``, ``restore``); the
    wrapped loop's controller state is kept in step.
    """

    def __init__(self, loop) -> None:
        super().__init__(loop)
        self.controller_program = controller_program(loop.controller)

    def _begin(self, start, wiring) -> _Carry:
        n_int = len(self.loop.controller.internal_names)
        w = np.array(start.internals, dtype=float) if n_int else np.zeros(1)
        return _Carry(np.array(start.controller, dtype=float),
                      np.array(start.command, dtype=float), w, n_int)  # fmt: skip

    def _chunk(self, wiring, carry: _Carry, n: int, k_end: int, keep: int) -> None:
        loop, cp = self.loop, self.controller_program
        d = loop.plant.data
        scratch = (np.empty(len(loop.sensor_index)), np.empty_like(carry.state),
                   np.empty_like(carry.u), np.empty_like(carry.w))  # fmt: skip
        rows, k, t, status = _run(
            wiring.ctx, n, carry.k, k_end, loop.control_every, keep,
            loop.plant.model.opt.timestep, d.time, cp.kind, cp.sub, cp.par, cp.table, cp.rise,
            cp.fall, carry.state, carry.u, carry.w, scratch,
        )  # fmt: skip
        carry.rows, carry.k, carry.t, carry.status = rows, k, t, status
