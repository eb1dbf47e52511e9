"""The zoo's kernels are in numba's nopython subset: jit-compiled (with the kernels they call)
they give the same bits as the Python run, one step of each kind of law and observer."""

from __future__ import annotations

import numpy as np
import pytest

import controllers.kernels as K
import controllers.zoo_kernels as Z
import hysteresis.kernels as HK
from controllers.zoo import JointDesign, build

ZOO_FUNCTIONS = (
    "observer_size", "dob_observe", "linear_observe", "observe_torque", "saturate",
    "torsion_pd_step", "integral_step", "state_feedback_step",
)  # fmt: skip


@pytest.mark.slow
def test_zoo_kernels_compile_in_nopython_mode_and_match_python(monkeypatch):
    numba = pytest.importorskip("numba")
    design = JointDesign(1.0, 1e4, 1e4, 1e3, 1e7, 5.0, 0.5, 1e-4, u_ff=2000.0)
    y_all = np.array([0.1, 0.2, 30.0, 0.05])
    reference = {}
    for name in ("pd+vts-hyst", "pd+dob", "pd+eso", "pd+kalman", "lqg", "sliding-mode"):
        ctl = build(name, design)
        y = y_all[: len(ctl.sensors)]
        state = ctl.initial_state(y)
        state[0] = 1.0  # started: every branch of the observers runs
        reference[name] = (ctl, y, state, ctl.step(0.0, y, state))
    monkeypatch.setattr(HK, "cbrt", numba.njit(lambda x: np.cbrt(x)))
    monkeypatch.setattr(HK, "cubic_inverse", numba.njit(HK.cubic_inverse))
    monkeypatch.setattr(K, "cubic_inverse", HK.cubic_inverse)
    for name in ("observer_step", "vts_observe", "torsion_invert"):
        monkeypatch.setattr(K, name, numba.njit(getattr(K, name)))
    monkeypatch.setattr(Z, "vts_observe", K.vts_observe)
    monkeypatch.setattr(Z, "torsion_invert", K.torsion_invert)
    for name in ZOO_FUNCTIONS:
        monkeypatch.setattr(Z, name, numba.njit(getattr(Z, name)))
    for name, (ctl, y, state, ref) in reference.items():
        new_state, u = np.empty(len(state)), np.empty(1)
        w = np.empty(len(ctl.internal_names))
        kernel = Z.torsion_pd_step if hasattr(ctl, "feedback") else Z.state_feedback_step
        kernel(ctl.params_vector, y, state, new_state, u, w)
        assert u.tobytes() == ref.u.tobytes(), name
        assert new_state.tobytes() == ref.state.tobytes(), name
