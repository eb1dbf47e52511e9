"""backend=compiled against backend=python: the same trajectories, bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from flexbed.scenarios import get
from flexbed.sim.compiled import UnsupportedBackendError, compile_loop

CASES = [
    ("smc.fig3", {}),
    ("smc.fig4_nobl", {"perturbation": "random", "plant_term": "x2sqcos"}),
    ("vts.hyst_grav", {}),
    ("vts.hyst_grav", {"torsion_feedback": "encoder"}),
    ("vts.hyst_nograv", {"inverse": "hysteretic"}),
    ("vts.nohyst_grav", {"torsion_feedback": "none", "integrator": "implicitfast"}),
    ("vts.hyst_grav", {"control_every": 10, "integrator": "euler"}),
    ("joint.sine", {"law": "linear"}),
    ("joint.pd", {}),
    ("arm.p2p", {}),
    ("arm.regulate", {"inverse": "hysteretic", "torsion_feedback_2": "encoder"}),
]


def _run(name, extra, compiled, chunk=777):
    scenario = get(name)
    params = dataclasses.replace(scenario.defaults, duration=0.3, **extra)
    setup = scenario.build(params, 0)
    loop = compile_loop(setup.loop) if compiled else setup.loop
    rec = setup.loop.new_recorder(chunk_size=chunk)
    with loop.callback_installed():
        loop.start()
        loop.run(round(params.duration / params.dt), rec)
        # a second call continues where the first stopped
        loop.run(500, rec)
    return rec.trajectory(), setup


@pytest.mark.parametrize(("name", "extra"), CASES)
def test_compiled_backend_is_bit_identical(name, extra):
    a, sa = _run(name, extra, compiled=False)
    b, sb = _run(name, extra, compiled=True, chunk=1000)
    np.testing.assert_array_equal(a.time, b.time)
    np.testing.assert_array_equal(a.step, b.step)
    for group in a.groups:
        np.testing.assert_array_equal(a.values[group], b.values[group], err_msg=group)
    assert sa.plant.data.time == sb.plant.data.time
    np.testing.assert_array_equal(sa.plant.data.userdata, sb.plant.data.userdata)
    la, lb = sa.loop.loop_state(), sb.loop.loop_state()
    np.testing.assert_array_equal(la.controller, lb.controller)
    assert la.step == lb.step


def test_parts_without_kernels_fall_back_and_are_refused_when_asked_for(tmp_path):
    from controllers import MotorPD
    from flexbed.sim.backends import select_loop
    from flexbed.sim.plant import Plant
    from flexbed.sim.simulation import ClosedLoop

    class PluginPD(MotorPD):  # a subclass may change the law: it has no kernel
        pass

    class NoKernelPlant(Plant):
        has_kernel = False  # e.g. a sensing or actuation stage in Python

    setup = get("joint.pd").build(get("joint.pd").defaults, 0)
    plug = ClosedLoop(setup.plant, PluginPD(1e4, 200.0))
    with pytest.raises(UnsupportedBackendError, match="PluginPD"):
        compile_loop(plug)
    assert select_loop(plug, "auto")[1] == "hybrid"
    assert select_loop(setup.loop, "auto")[1] == "compiled"
    plant = NoKernelPlant(setup.plant.model, setup.plant.joints)
    python_only = ClosedLoop(plant, PluginPD(1e4, 200.0))
    assert select_loop(python_only, "auto")[1] == "python"
    with pytest.raises(UnsupportedBackendError, match="NoKernelPlant"):
        select_loop(python_only, "hybrid")


def test_run_json_records_the_backend_that_ran(tmp_path):
    import json

    from flexbed.runner import run_scenario
    from flexbed.traces.trace import read_trace

    for backend, ran in (("auto", "compiled"), ("hybrid", "hybrid"), ("python", "python")):
        out = tmp_path / backend
        run_scenario("smc.fig3", {"backend": backend}, out_dir=out, duration=0.05)
        assert json.loads((out / "run.json").read_text())["backend"] == ran
        assert read_trace(out / "trace.rrd")[0]["backend"] == ran


def test_compiled_divergence_is_reported_like_the_python_one():
    from flexbed.errors import DivergenceError

    results = []
    for compiled in (False, True):
        scenario = get("joint.pd")
        params = dataclasses.replace(
            scenario.defaults, dt=0.01, integrator="euler", law="cubic", duration=1.0
        )
        setup = scenario.build(params, 0)
        loop = compile_loop(setup.loop) if compiled else setup.loop
        rec = setup.loop.new_recorder()
        with pytest.raises(DivergenceError) as info, loop.callback_installed():
            loop.start()
            loop.run(100, rec)
        results.append((info.value.step, len(rec.trajectory())))
    assert results[0] == results[1]


def test_compiled_loop_state_survives_a_failing_sink():
    """An exception between chunks leaves the loop state where the plant is, as in Python."""
    ends = []
    for compiled in (False, True):
        scenario = get("vts.hyst_grav")
        params = dataclasses.replace(scenario.defaults, duration=0.1)
        setup = scenario.build(params, 0)
        loop = compile_loop(setup.loop) if compiled else setup.loop
        calls = []

        def sink(chunk, calls=calls):
            calls.append(1)
            if len(calls) == 2:
                raise RuntimeError("sink failed")

        rec = setup.loop.new_recorder(chunk_size=100, sink=sink)
        with pytest.raises(RuntimeError, match="sink failed"), loop.callback_installed():
            loop.start()
            loop.run(1000, rec)
        state = setup.loop.loop_state()
        steps_taken = round(setup.plant.data.time / params.dt)
        ends.append((state.step, steps_taken))
    assert ends[1][0] == ends[1][1]  # compiled: the loop index matches the plant
    assert ends[0][0] == ends[0][1]


def test_an_observer_with_its_own_friction_model_is_not_compiled():
    from controllers import VTSController
    from controllers.friction import FrictionObserver, StribeckFriction
    from flexbed.sim.backends import select_loop
    from flexbed.sim.simulation import ClosedLoop

    setup = get("vts.hyst_grav").build(get("vts.hyst_grav").defaults, 0)
    ctl = setup.loop.controller
    obs = FrictionObserver(1.0, 100.0, 1e-3, 0.0, StribeckFriction(fc=2.0))
    loop = ClosedLoop(setup.plant, VTSController(ctl.kp, ctl.kd, obs, ctl.inverse))
    with pytest.raises(UnsupportedBackendError, match="FrictionObserver"):
        compile_loop(loop)
    assert select_loop(loop, "auto")[1] == "hybrid"


def test_auto_runs_a_short_run_in_python_until_the_compiled_backends_are_loaded():
    import subprocess
    import sys

    code = """
import sys
from flexbed.scenarios import get
from flexbed.sim.backends import AUTO_MIN_STEPS, select_loop
s = get("joint.pd").build(get("joint.pd").defaults, 0)
print(select_loop(s.loop, "auto", steps=AUTO_MIN_STEPS - 1)[1])
print("flexbed.sim.compiled.loop" in sys.modules)
print(select_loop(s.loop, "auto", steps=AUTO_MIN_STEPS)[1])
print(select_loop(s.loop, "auto", steps=10)[1])  # now loaded: nothing to save
print(select_loop(s.loop, "compiled", steps=10)[1])
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["python", "False", "compiled", "compiled", "compiled"]


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_every_backend_reports_a_divergence_in_the_same_words(integrator, tmp_path):
    """One divergence, one line, whichever backend ran it (and the run stops at the same
    row): the message of the step, as the CLI prints it."""
    from flexbed.errors import DivergenceError
    from flexbed.runner import run_scenario
    from flexbed.sim.backends import select_loop

    scenario = get("joint.pd")
    params = dataclasses.replace(
        scenario.defaults, dt=0.01, integrator=integrator, law="cubic", duration=1.0
    )
    seen = []
    for backend in ("python", "hybrid", "compiled"):
        setup = scenario.build(params, 0)
        active, ran = select_loop(setup.loop, backend)
        assert ran == backend
        rec = setup.loop.new_recorder()
        with pytest.raises(DivergenceError) as info, active.callback_installed():
            active.start()
            active.run(100, rec)
        seen.append((str(info.value), info.value.step, len(rec.trajectory())))
        sets = {"backend": backend, "dt": "0.01", "integrator": integrator, "law": "cubic"}
        with pytest.raises(DivergenceError) as run_info:
            run_scenario("joint.pd", sets, out_dir=tmp_path / backend, duration=1.0)
        seen[-1] += (str(run_info.value),)
    assert len(seen[0][0].splitlines()) == 1
    assert seen[0] == seen[1] == seen[2], seen
