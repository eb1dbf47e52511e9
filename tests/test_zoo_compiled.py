"""The zoo in the compiled backend: every entry of ``controllers.zoo`` runs under python, hybrid
and compiled with the same bits (record, memory, controller state), on the benchmark's own
scenario (hysteresis, gravity fed forward, a 1 rad step), through the same plug-in path as the
benchmark. The compiled program runs :mod:`controllers.zoo_kernels`, the functions the Python
classes call."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.zoo import ENTRIES
from flexbed.sim.backends import UnsupportedBackendError, select_loop

BACKENDS = ("python", "hybrid", "compiled")


def _loop(entry: str, overrides: dict[str, str] | None = None):
    from flexbed.plugins import with_plugin
    from flexbed.runner import build, resolve
    from flexbed.studies.benchmark_entries import spec_of_entry

    scenario, params = resolve("vts.hyst_grav", {"H": "2.0", **(overrides or {})}, 0.05)
    wrapped, _ = with_plugin(scenario, spec_of_entry(entry))
    return build(wrapped, params, 0, {}).loop


def _run(entry: str, backend: str, steps: int = 400):
    loop = _loop(entry)
    active, ran = select_loop(loop, backend)
    assert ran == backend
    rec = loop.new_recorder(chunk_size=97)
    with active.callback_installed():
        active.start()
        for share in (0.6, 0.4):  # two calls: the second continues where the first stopped
            active.run(round(steps * share), rec)
    return rec.trajectory(), loop


@pytest.mark.parametrize("entry", list(ENTRIES))
def test_every_zoo_entry_runs_compiled_bit_identical_to_python(entry):
    runs = [_run(entry, b) for b in BACKENDS]
    (ta, la), *rest = runs
    u = ta.values["controller/command"]
    assert np.all(np.isfinite(u)) and np.ptp(u) > 0  # the loop did something
    for tb, lb in rest:
        np.testing.assert_array_equal(ta.time, tb.time)
        for group in ta.groups:
            np.testing.assert_array_equal(ta.values[group], tb.values[group], err_msg=group)
        np.testing.assert_array_equal(la.plant.data.userdata, lb.plant.data.userdata)
        sa, sb = la.loop_state(), lb.loop_state()
        np.testing.assert_array_equal(sa.controller, sb.controller)
        assert sa.step == sb.step


def test_auto_picks_the_compiled_backend_for_a_zoo_entry():
    assert select_loop(_loop("pd+kalman"), "auto")[1] == "compiled"


def test_the_integral_law_around_a_vts_controller_is_refused_in_one_line():
    """Only the zoo's own form (IntegralVTS around a TorsionFeedbackPD) has a kernel."""
    from controllers import TorsionInverse, VTSController, VTSObserver
    from controllers.pi_vts import IntegralVTS
    from flexbed.sim.compiled.programs import controller_program

    inner = VTSController(
        1e4, 200.0, VTSObserver(1.0, 300.0, 1e-4, 0.5), TorsionInverse(1e4, 1e4, 0.0, 1e7)
    )
    with pytest.raises(UnsupportedBackendError, match="no compiled kernel for IntegralVTS "
                       "around a VTSController"):  # fmt: skip
        controller_program(IntegralVTS(inner, 4e4, 1e-4))
