"""The shared kernels' parameter layouts follow the dataclass fields (see hysteresis/layout.py)."""

from __future__ import annotations

import dataclasses

import pytest

from controllers import kernels as CK
from controllers.smc import OneLinkModel
from controllers.vts import TorsionInverse, VTSController
from flexbed.sim.backends import UnsupportedBackendError
from flexbed.sim.compiled.programs import LAYOUTS, TABLE_FIELDS, check_layout
from hysteresis import Stop
from hysteresis.layout import choices, flat_names, pack


@pytest.mark.parametrize("cls", list(LAYOUTS), ids=lambda c: c.__name__)
def test_every_supported_class_carries_exactly_its_fields(cls):
    check_layout(cls)  # raises if a field is missing from the kernel's layout
    assert flat_names(cls, skip=TABLE_FIELDS.get(cls, ())) == LAYOUTS[cls]


def test_a_new_field_fails_the_layout_check():
    @dataclasses.dataclass(frozen=True)
    class StopWithPreload(Stop):
        preload: float = 0.0

    LAYOUTS[StopWithPreload] = LAYOUTS[Stop]
    try:
        with pytest.raises(UnsupportedBackendError, match="preload"):
            check_layout(StopWithPreload)
    finally:
        del LAYOUTS[StopWithPreload]


def test_literal_codes_are_the_choices_order():
    assert choices(VTSController, "source") == ("none", "vts", "encoder")
    assert (CK.SOURCE_NONE, CK.SOURCE_VTS, CK.SOURCE_ENCODER) == (0.0, 1.0, 2.0)
    assert choices(TorsionInverse, "kind") == ("memoryless", "hysteretic")
    assert (CK.INVERSE_MEMORYLESS, CK.INVERSE_HYSTERETIC) == (0.0, 1.0)
    assert choices(OneLinkModel, "phi") == ("x1cos", "x2sqcos", "none")
    assert (CK.PHI_X1COS, CK.PHI_X2SQCOS, CK.PHI_NONE) == (0.0, 1.0, 2.0)


def test_pack_walks_nested_fields_in_order():
    from controllers.vts import VTSObserver

    ctl = VTSController(
        1.0, 2.0, VTSObserver(3.0, 4.0, 5.0, 6.0),
        TorsionInverse(7.0, 8.0, 9.0, 10.0, "hysteretic"), "encoder", 11.0, 12.0,
    )  # fmt: skip
    assert pack(ctl) == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 1.0, 2.0, 11.0, 12.0)


def test_the_compiled_plant_and_loop_hold_no_process_address():
    """A kernel called with a function argument (``parallel_output``) must be inlined into its
    compiled caller (``INLINE``): otherwise numba embeds the function object's address, and the
    plant callbacks and the loop silently stop being cached on disk (``has_dynamic_globals``)."""
    import numpy as np

    from controllers import MotorPD
    from flexbed.sim.backends import select_loop
    from flexbed.sim.compiled import callbacks, kernels, loop
    from flexbed.sim.models import FlexibleJointParams, build_flexible_joint
    from flexbed.sim.plant import CompliantJoint, Plant
    from flexbed.sim.simulation import ClosedLoop
    from hysteresis import JointTorqueLaw, Parallel, Polynomial

    model = build_flexible_joint(FlexibleJointParams(1.0, 2.0, 0.1, 5.0, 1e-4, "euler"))
    law = JointTorqueLaw(Parallel((Polynomial(1e4), Stop(1e7, 20.0))), 2.0)
    plant = Plant(model, [CompliantJoint("torsion", law)])
    plant.reset(qpos=np.array([-0.2, 0.0]))
    for backend in ("hybrid", "compiled"):  # Python calls the wiring; the loop runs it
        closed = ClosedLoop(plant, MotorPD(4e3, 120.0, theta_ref=0.3), 1)
        active, _ = select_loop(closed, backend)
        with active.callback_installed():
            active.start()
            active.run(3, closed.new_recorder(chunk_size=8))
    fns = (kernels.plant_commit, loop._hybrid_row, loop._run)  # commit: the io fallback's
    libraries = [c.library for fn in fns for c in fn.overloads.values()]
    libraries += [callbacks._passive_cfunc._library, callbacks._act_bias_cfunc._library]
    assert {lib.name for lib in libraries} >= {"_hybrid_row", "_run", "_passive_cfunc"}
    assert not [lib.name for lib in libraries if lib.has_dynamic_globals]


def test_a_parallel_with_a_part_without_kernel_runs_in_python():
    """A part whose type has no kernel (a user subclass may change the maths) keeps the law in
    Python: ``auto`` picks python, ``compiled`` is refused, and the subclass's output is used."""
    import numpy as np

    from controllers import MotorPD
    from flexbed.sim.backends import select_loop
    from flexbed.sim.models import FlexibleJointParams, build_flexible_joint
    from flexbed.sim.plant import CompliantJoint, Plant
    from flexbed.sim.simulation import ClosedLoop
    from hysteresis import JointTorqueLaw, Parallel, Polynomial

    @dataclasses.dataclass(frozen=True)
    class DoubledStop(Stop):
        def output(self, u, state):
            return 2.0 * super().output(u, state)

    x = 1e-5
    law = Parallel((Polynomial(1e4), DoubledStop(1e7, 20.0)))
    assert law.output(x, law.initial_state(0.0)) == 0.0 + 1e4 * x + 2.0 * 20.0

    def torque(stop, backend):
        model = build_flexible_joint(FlexibleJointParams(1.0, 2.0, 0.1, 5.0, 1e-4, "euler"))
        joint_law = JointTorqueLaw(Parallel((Polynomial(1e4), stop)), 2.0)
        plant = Plant(model, [CompliantJoint("torsion", joint_law)])
        plant.reset(qpos=np.array([-0.2, 0.0]))
        closed = ClosedLoop(plant, MotorPD(4e3, 120.0, theta_ref=0.3), 1)
        active, ran = select_loop(closed, backend)
        rec = closed.new_recorder(chunk_size=64)
        with active.callback_installed():
            active.start()
            active.run(200, rec)
        return ran, rec.trajectory().channel("plant/joint_torque", "torsion")

    with pytest.raises(UnsupportedBackendError, match="DoubledStop"):
        torque(DoubledStop(1e7, 20.0), "compiled")
    ran, doubled = torque(DoubledStop(1e7, 20.0), "auto")
    assert ran == "python"
    _, plain = torque(Stop(1e7, 20.0), "python")
    assert np.max(np.abs(doubled - plain)) > 1.0  # the subclass's maths ran
