"""Plant guarantees: pure callback, snapshot/restore, no callback leak, no warnings."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from controllers import SineTorque
from flexbed.scenarios.joint import JointPlantParams, make_plant
from flexbed.sim.plant import CompliantJoint, Plant
from flexbed.sim.simulation import ClosedLoop
from hysteresis import JointTorqueLaw
from mjcf import MODELS_DIR

TORQUE = SineTorque((3000.0,), (2.0,))


@pytest.mark.parametrize("integrator", ["euler", "implicitfast", "rk4"])
def test_snapshot_restore_continues_bit_identically(integrator):
    plant = make_plant(JointPlantParams(integrator=integrator))
    loop = ClosedLoop(plant, TORQUE)
    with plant.callback_installed():
        loop.start()
        loop.run(3000)
        snap = loop.snapshot()
        assert np.any(plant.memory() != 0.0)  # the memory is part of what is restored
        first = loop.new_recorder()
        loop.run(4000, first)
        loop.restore(snap)
        second = loop.new_recorder()
        loop.run(4000, second)
    a, b = first.trajectory(), second.trajectory()
    for group in a.groups:
        np.testing.assert_array_equal(a.values[group], b.values[group])
    np.testing.assert_array_equal(a.time, b.time)


def test_restoring_physics_without_memory_would_drift():
    """Control experiment for the test above: the memory matters to the trajectory."""
    plant = make_plant(JointPlantParams())
    loop = ClosedLoop(plant, TORQUE)
    with plant.callback_installed():
        loop.start()
        loop.run(3000)
        snap = loop.snapshot()
        first = loop.new_recorder()
        loop.run(4000, first)
        loop.restore(snap)
        plant.data.userdata[1] = -plant.data.userdata[1]  # wrong slider force, valid otherwise
        mujoco.mj_forward(plant.model, plant.data)
        second = loop.new_recorder()
        loop.run(4000, second)
    dx = first.trajectory().values["plant/qpos"] - second.trajectory().values["plant/qpos"]
    assert np.abs(dx).max() > 1e-4


def test_callback_is_pure_and_memory_advances_once_per_step():
    law = JointTorqueLaw.hysteretic(1e4, 1e4, 1e3, 5.0, 1e7)
    model = make_plant(JointPlantParams(integrator="rk4")).model
    calls, commits = [], []

    class Counting(Plant):
        def passive(self, m, d):
            calls.append(d.userdata[: self.memory_size].copy())
            super().passive(m, d)

        def commit(self):
            commits.append(1)
            super().commit()

    plant = Counting(model, [CompliantJoint("torsion", law)])
    loop = ClosedLoop(plant, TORQUE)
    with plant.callback_installed():
        loop.start()
        calls.clear()
        loop.run(100)
    assert len(commits) == 100
    # One refresh when the run starts, then per step: 3 RK4 stages (the first reuses the
    # forces of the mj_step1 pass) + the mj_step1 pass at t + dt.
    assert len(calls) == 1 + 4 * 100
    # Within one step, all evaluations see the same committed memory.
    for k in range(100):
        stages = calls[1 + 4 * k : 1 + 4 * k + 3]
        for s in stages[1:]:
            np.testing.assert_array_equal(s, stages[0])


def test_callback_is_restored_and_does_not_leak():
    assert mujoco.get_mjcb_passive() is None
    plant = make_plant(JointPlantParams())
    with pytest.raises(RuntimeError), plant.callback_installed():
        assert mujoco.get_mjcb_passive() is not None
        raise RuntimeError("boom")
    assert mujoco.get_mjcb_passive() is None
    # A second model stepped afterwards sees no hysteresis torque.
    other = make_plant(JointPlantParams())
    other.data.qpos[1] = 0.1
    mujoco.mj_forward(other.model, other.data)
    assert other.data.qfrc_passive[1] == 0.0


def test_nested_models_dispatch_to_their_own_callback():
    a = make_plant(JointPlantParams(law="linear", k=1e4, D=0.0))
    b = make_plant(JointPlantParams(law="linear", k=2e4, D=0.0))
    with a.callback_installed(), b.callback_installed():
        for p in (a, b):
            p.data.qpos[1] = 0.01
            mujoco.mj_forward(p.model, p.data)
    assert a.data.qfrc_passive[1] == pytest.approx(-100.0)
    assert b.data.qfrc_passive[1] == pytest.approx(-200.0)


def test_same_seed_same_trajectory():
    """A seeded scenario (the SMC plant drawn at random within its uncertainty set): the same
    seed gives bit-identical trajectories, another seed a different one (the seed is used)."""
    from dataclasses import replace

    from flexbed import scenarios

    scenario = scenarios.get("smc.fig3")
    params = replace(scenario.defaults, perturbation="random", duration=0.2)

    def trajectory(seed: int) -> np.ndarray:
        setup = scenario.build(params, seed)
        rec = setup.loop.new_recorder()
        with setup.loop.callback_installed():
            setup.loop.start()
            setup.loop.run(round(params.duration / params.dt), rec)
        return rec.trajectory().values["plant/qpos"]

    first, again, other = trajectory(7), trajectory(7), trajectory(8)
    np.testing.assert_array_equal(first, again)
    assert np.max(np.abs(first - other)) > 1e-6


@pytest.mark.parametrize(
    "scene", sorted(MODELS_DIR.glob("*/scene.xml")), ids=lambda p: p.parent.name
)
def test_every_model_compiles_and_runs_without_warnings(scene):
    model = mujoco.MjModel.from_xml_path(str(scene))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    for _ in range(round(1.0 / model.opt.timestep)):
        data.ctrl[:] = rng.uniform(-1.0, 1.0, model.nu)
        mujoco.mj_step(model, data)
    assert all(w.number == 0 for w in data.warning), [w.number for w in data.warning]
    assert np.all(np.isfinite(data.qpos))


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
def test_state_edited_between_runs_is_stepped_from_the_edit(integrator):
    """A user may change qvel between runs; the next step must start from the edited state
    (the RK4 path reuses the position/velocity stages, so the loop refreshes them)."""
    runs = []
    for explicit_forward in (False, True):
        plant = make_plant(JointPlantParams(integrator=integrator))
        loop = ClosedLoop(plant, TORQUE)
        with plant.callback_installed():
            loop.start()
            loop.run(100)
            plant.data.qvel[0] += 1.0
            if explicit_forward:
                mujoco.mj_forward(plant.model, plant.data)
            rec = loop.new_recorder()
            loop.run(50, rec)
        runs.append(rec.trajectory().values["plant/qpos"])
    np.testing.assert_array_equal(runs[0], runs[1])


def test_clear_warnings_zeroes_every_counter_and_the_texts():
    plant = make_plant(JointPlantParams())
    d = plant.data
    for i in range(len(d.warning)):
        d.warning[i].number = i + 1
        d.warning[i].lastinfo = 10 + i
    plant.warnings.append("mjWARN_BADQACC. …")
    plant.clear_warnings()
    assert [w.number for w in d.warning] == [0] * len(d.warning)
    assert [w.lastinfo for w in d.warning] == [0] * len(d.warning)
    assert plant.warnings == []
