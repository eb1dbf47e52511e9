"""The compiled plant callbacks (``mjcb_passive``, ``mjcb_act_bias``) and how they are installed.

Both are numba ``cfunc``s that serve every compiled plant alive in the process through one
process-wide table: row ``i`` holds the ``mjData`` address of a plant and the addresses and
sizes of its buffers and programs. A callback looks up the ``mjData`` it is called with; a
plant's row exists only while its :func:`installed` block is open. A model with no row gets
nothing from these callbacks — which is exactly what it would get from the callback they
replaced, because they are installed in this form only when the previous callback was none or
themselves. When another callback is installed (a Python plant's, a user's), the compiled plant
instead installs a Python dispatcher that runs the compiled law for its own model and forwards
every other model to that previous callback: slower, never wrong
(``tests/test_callbacks.py`` runs two plants at once in both orders).
"""

from __future__ import annotations

import ctypes
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager

import mujoco
import numpy as np
from llvmlite import ir
from numba import carray, cfunc, types
from numba.core import cgutils
from numba.extending import intrinsic

from flexbed.sim.callbacks import (
    captured_warnings,
    installed_act_bias,
    installed_passive,
    profiling_timers_off,
)
from flexbed.sim.compiled.kernels import actuator_force, plant_passive
from flexbed.sim.compiled.programs import PlantProgram

__all__ = ["MAX_PLANTS", "installed"]

MAX_PLANTS = 16
#: A row of the table: the plant's mjData address, its buffers' and programs' addresses, sizes.
_ROW = (
    "d", "qpos", "qvel", "qfrc", "userdata", "ctrl", "cfg", "par",
    "nq", "nv", "nuser", "nu", "ncfg", "npar",
)  # fmt: skip
_AT = {name: i for i, name in enumerate(_ROW)}
(_RD, _RQPOS, _RQVEL, _RQFRC, _RUSER, _RCTRL, _RCFG, _RPAR, _RNQ, _RNV, _RNUSER, _RNU, _RNCFG,
 _RNPAR) = range(len(_ROW))  # fmt: skip
_W = len(_ROW)
_TABLE = np.zeros((MAX_PLANTS, _W), dtype=np.int64)
_TABLE_ADDR = _TABLE.ctypes.data
_KEEP: dict[int, object] = {}  # row -> the arrays its addresses point into


@intrinsic
def _as_ptr(typingctx, address):
    """An integer address as a ``void*``."""
    sig = types.voidptr(address)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)

    return sig, codegen


@intrinsic
def _table_slot(typingctx):
    """Address of a module-private 64-bit slot in the calling function's own object code.

    The callbacks keep the address of this process's table there (set by a first call with
    ``m = NULL``, see :func:`_point_at_table`), so that their compiled code holds no
    process-specific constant and can be cached on disk."""
    sig = types.int64()

    def codegen(context, builder, signature, args):
        mod = builder.module
        name = "flexbed_table_slot"
        gv = mod.globals.get(name)
        if gv is None:
            gv = ir.GlobalVariable(mod, ir.IntType(64), name)
            gv.linkage = "internal"
            gv.initializer = ir.Constant(ir.IntType(64), 0)
        return builder.ptrtoint(gv, ir.IntType(64))

    return sig, codegen


@intrinsic
def _as_int(typingctx, pointer):
    """A ``void*`` as its integer address."""
    sig = types.int64(pointer)

    def codegen(context, builder, signature, args):
        return builder.ptrtoint(args[0], context.get_value_type(types.int64))

    return sig, codegen


@cfunc(types.void(types.voidptr, types.voidptr), cache=True)
def _passive_cfunc(m, d):  # pragma: no cover - runs inside MuJoCo
    slot = carray(_as_ptr(_table_slot()), 1, np.int64)
    if _as_int(m) == 0:  # not MuJoCo: told where this process's table is
        slot[0] = _as_int(d)
        return
    t = carray(_as_ptr(slot[0]), (MAX_PLANTS, _W), np.int64)
    a = _as_int(d)
    for i in range(MAX_PLANTS):
        if t[i, _RD] == a:
            qpos = carray(_as_ptr(t[i, _RQPOS]), t[i, _RNQ], np.float64)
            qvel = carray(_as_ptr(t[i, _RQVEL]), t[i, _RNV], np.float64)
            qfrc = carray(_as_ptr(t[i, _RQFRC]), t[i, _RNV], np.float64)
            mem = carray(_as_ptr(t[i, _RUSER]), t[i, _RNUSER], np.float64)
            cfg = carray(_as_ptr(t[i, _RCFG]), t[i, _RNCFG], np.float64)
            par = carray(_as_ptr(t[i, _RPAR]), t[i, _RNPAR], np.float64)
            ctrl = carray(_as_ptr(t[i, _RCTRL]), t[i, _RNU], np.float64)
            plant_passive(cfg, par, qpos, qvel, qfrc, mem, ctrl)
            return


@cfunc(types.float64(types.voidptr, types.voidptr, types.int32), cache=True)
def _act_bias_cfunc(m, d, aid):  # pragma: no cover - runs inside MuJoCo
    slot = carray(_as_ptr(_table_slot()), 1, np.int64)
    if _as_int(m) == 0:
        slot[0] = _as_int(d)
        return 0.0
    t = carray(_as_ptr(slot[0]), (MAX_PLANTS, _W), np.int64)
    a = _as_int(d)
    for i in range(MAX_PLANTS):
        if t[i, _RD] == a:
            ctrl = carray(_as_ptr(t[i, _RCTRL]), t[i, _RNU], np.float64)
            mem = carray(_as_ptr(t[i, _RUSER]), t[i, _RNUSER], np.float64)
            cfg = carray(_as_ptr(t[i, _RCFG]), t[i, _RNCFG], np.float64)
            par = carray(_as_ptr(t[i, _RPAR]), t[i, _RNPAR], np.float64)
            qpos = carray(_as_ptr(t[i, _RQPOS]), t[i, _RNQ], np.float64)
            return actuator_force(cfg, par, qpos, ctrl, mem, aid)
    return 0.0


_PASSIVE = _passive_cfunc.ctypes
_ACT_BIAS = _act_bias_cfunc.ctypes


def _point_at_table() -> None:
    """Tell both callbacks where this process's table is (a call with ``m = NULL``)."""
    _PASSIVE(None, _TABLE_ADDR)
    _ACT_BIAS(None, _TABLE_ADDR, 0)


_point_at_table()


def _address(fn) -> int | None:
    if fn is None:
        return None
    if isinstance(fn, ctypes._CFuncPtr):
        return ctypes.cast(fn, ctypes.c_void_p).value
    return -1  # a Python callable


def _is_ours_or_none(previous, ours) -> bool:
    addr = _address(previous)
    return addr is None or addr == _address(ours)


@contextmanager
def _row(plant, program: PlantProgram) -> Iterator[None]:
    d, m = plant.data, plant.model
    free = np.flatnonzero(_TABLE[:, _RD] == 0)
    if free.size == 0:
        raise RuntimeError(f"more than {MAX_PLANTS} compiled plants installed at once")
    i = int(free[0])
    bufs = {
        "qpos": d.qpos, "qvel": d.qvel, "qfrc": d.qfrc_passive, "userdata": d.userdata,
        "ctrl": d.ctrl, "cfg": program.cfg, "par": program.par,
    }  # fmt: skip
    sizes = {
        "nq": m.nq, "nv": m.nv, "nuser": m.nuserdata, "nu": m.nu, "ncfg": len(program.cfg),
        "npar": len(program.par),
    }  # fmt: skip
    values = {**{k: b.ctypes.data for k, b in bufs.items()}, **sizes}
    assert set(values) | {"d"} == set(_ROW)
    for name, value in values.items():
        _TABLE[i, _AT[name]] = value
    _TABLE[i, _RD] = d._address  # last: the row serves callbacks from here on
    _KEEP[i] = tuple(bufs.values())
    try:
        yield
    finally:
        _TABLE[i] = 0
        _KEEP.pop(i, None)


def _python_passive(plant, program: PlantProgram):
    d = plant.data
    cfg, par = program.cfg, program.par

    def passive(m, d_=None) -> None:
        plant_passive(cfg, par, d.qpos, d.qvel, d.qfrc_passive, d.userdata, d.ctrl)

    return passive


def _python_act_bias(plant, program: PlantProgram):
    d = plant.data
    cfg, par = program.cfg, program.par

    def bias(m, d_, aid: int) -> float:
        return actuator_force(cfg, par, d.qpos, d.ctrl, d.userdata, aid)

    return bias


@contextmanager
def installed(plant, program: PlantProgram) -> Iterator[None]:
    """The compiled callbacks serve ``plant`` within the block (see module doc); MuJoCo's
    warnings are captured into ``plant.warnings``; everything is restored on exit."""
    with ExitStack() as stack:
        stack.enter_context(_row(plant, program))
        previous = mujoco.get_mjcb_passive()
        if _is_ours_or_none(previous, _PASSIVE):
            mujoco.set_mjcb_passive(_PASSIVE)
            stack.callback(mujoco.set_mjcb_passive, previous)
        else:
            stack.enter_context(installed_passive(plant.model, _python_passive(plant, program)))
        if plant.actuators or program.biased:  # hysteretic actuators, electric drives
            previous_bias = mujoco.get_mjcb_act_bias()
            if _is_ours_or_none(previous_bias, _ACT_BIAS):
                mujoco.set_mjcb_act_bias(_ACT_BIAS)
                stack.callback(mujoco.set_mjcb_act_bias, previous_bias)
            else:
                stack.enter_context(
                    installed_act_bias(plant.model, _python_act_bias(plant, program))
                )
        stack.enter_context(captured_warnings(plant.warnings))
        stack.enter_context(profiling_timers_off())
        yield
