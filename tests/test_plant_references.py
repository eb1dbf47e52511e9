"""The MuJoCo plant against independent references: scipy, native joint elements."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import run_open_loop, signals
from reference_models import JointEquations, integrate

from controllers import SineTorque
from flexbed.scenarios.joint import JointPlantParams, make_plant
from flexbed.sim.models import FlexibleJointParams, flexible_joint_spec
from flexbed.sim.plant import CompliantJoint, Plant
from hysteresis import JointTorqueLaw

TORQUE = SineTorque((3000.0, 800.0), (2.0, 7.0))


@pytest.mark.parametrize("law", ["cubic", "hysteretic"])
def test_rk4_plant_matches_scipy_integration(law):
    """RK4 at dt = 1e-4 against DOP853 (rtol 1e-11, stick/slip switches located as events).

    MuJoCo holds u(t_k) over each step; a zero-order hold equals the continuous input delayed
    by dt/2 up to O(dt²), so the reference is driven by u(t − dt/2). The remaining error is
    O(dt²)·ü: measured 1.2e-5 rad on θ (amplitude ≈ 6 rad); on x (peak 0.16 to 0.24 rad)
    4.9e-7 rad for the cubic law and 8.8e-6 rad for the sticking one (its pre-sliding spring,
    k_stick = 1e7, is the stiffest element). Tolerances: 5e-5 rad on θ, 3e-5 rad on x.
    """
    P = JointPlantParams(law=law, integrator="rk4")
    sim = signals(run_open_loop(make_plant(P), TORQUE, 1.0))
    eq = JointEquations(
        J=P.J, H=P.H, k=P.k, p=P.p, D=P.D, c=P.c if law == "hysteretic" else 0.0, k_s=P.k_stick
    )
    ref = integrate(eq, lambda t: TORQUE.torque(t - P.dt / 2), sim["t"])
    assert len(ref["t"]) == len(sim["t"])
    assert np.abs(ref["theta"] - sim["theta"]).max() < 5e-5
    assert np.abs(ref["x"] - sim["x"]).max() < 3e-5
    assert np.abs(sim["x"]).max() > 0.1  # the excitation really loads the joint


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
def test_linear_law_through_callback_equals_native_spring_damper(integrator):
    """k x + D ẋ from the callback vs. the torsion hinge's native stiffness and damping.

    Euler's implicit joint damping is switched off (mjDSBL_EULERDAMP) so that both apply the
    same explicit force; agreement is to rounding (tolerance 1e-10 rad).
    """
    P = FlexibleJointParams(integrator=integrator)
    spec = flexible_joint_spec(P)
    spec.joint("torsion").stiffness[0] = 1e4
    spec.joint("torsion").damping[0] = 5.0
    native_model = spec.compile()
    native_model.opt.disableflags |= 1 << 15  # mjDSBL_EULERDAMP
    native = signals(run_open_loop(Plant(native_model, []), TORQUE, 0.5))
    cb_model = flexible_joint_spec(P).compile()
    cb_model.opt.disableflags |= 1 << 15
    cb = signals(
        run_open_loop(
            Plant(cb_model, [CompliantJoint("torsion", JointTorqueLaw.linear(1e4, 5.0))]),
            TORQUE,
            0.5,
        )
    )
    assert np.abs(native["x"] - cb["x"]).max() < 1e-10
    assert np.abs(native["theta"] - cb["theta"]).max() < 1e-10


def _stick_transitions(s: dict, threshold: float) -> np.ndarray:
    stuck = np.abs(s["x_dot"]) < threshold
    return s["t"][np.flatnonzero(np.diff(stuck.astype(int)))]


def test_sticking_law_matches_native_frictionloss():
    """k x + Stop(k_stick = 1e7, c) + D ẋ vs. hinge stiffness + damping + frictionloss.

    MuJoCo's frictionloss is a true stick constraint (solreffriction time constant 2e-4 s,
    the smallest allowed at dt = 1e-4). Measured over 1 s of two-tone excitation: the same 15
    stick/slip switches, matched to ≤ 0.8 ms; max |Δx| = 1.25e-3 rad (0.8 % of the 0.16 rad
    peak). Tolerances: same switch count, ≤ 2 ms per switch, |Δx| ≤ 2 % of peak. A chattering
    sign(ẋ) model or a soft stick (k_stick = 1e5: 125 switches) fails this test.
    """
    P = FlexibleJointParams(integrator="implicitfast")
    spec = flexible_joint_spec(P)
    tj = spec.joint("torsion")
    tj.stiffness[0], tj.damping[0], tj.frictionloss = 1e4, 5.0, 1000.0
    tj.solref_friction = [2e-4, 1.0]
    native = signals(run_open_loop(Plant(spec.compile(), []), TORQUE, 1.0))
    law = JointTorqueLaw.hysteretic(1e4, 0.0, 1000.0, 5.0, k_stick=1e7)
    cb = signals(
        run_open_loop(
            Plant(flexible_joint_spec(P).compile(), [CompliantJoint("torsion", law)]), TORQUE, 1.0
        )
    )
    threshold = 0.05 * np.abs(cb["x_dot"]).max()
    tn, tc = _stick_transitions(native, threshold), _stick_transitions(cb, threshold)
    assert len(tn) == len(tc) >= 10
    assert np.abs(tn - tc).max() <= 2e-3
    assert np.abs(native["x"] - cb["x"]).max() <= 0.02 * np.abs(cb["x"]).max()


def test_integrators_agree_and_rk4_memory_is_committed_once_per_step():
    """Euler, implicitfast and RK4 on the hysteretic joint converge to one trajectory.

    First-order integrators differ from RK4 by O(dt): measured |Δx| ≈ 4e-4 rad at dt = 1e-4
    (peak 0.16 rad) and about half that at dt = 5e-5. Tolerance: 1e-3 rad, and the error must
    shrink by ≥ 1.6× when dt halves. If RK4 advanced the memory in each of its four callback
    calls, it would disagree by the pre-sliding band or more.
    """

    def run(integrator, dt):
        P = JointPlantParams(integrator=integrator, dt=dt)
        return signals(run_open_loop(make_plant(P), TORQUE, 1.0))

    rk4 = run("rk4", 1e-4)
    for integ in ("euler", "implicitfast"):
        coarse = run(integ, 1e-4)
        err = np.abs(coarse["x"] - rk4["x"]).max()
        assert err < 1e-3
        fine = run(integ, 5e-5)
        rk4_fine = run("rk4", 5e-5)
        assert np.abs(fine["x"] - rk4_fine["x"]).max() * 1.6 < err
