"""Differential matrix: python, hybrid and compiled give the same trajectories, bit for bit.

Generated over every operator (as the joint law) × every single-joint controller, torsion
source and inverse, with non-zero references and feed-forward; every SMC law × plant term ×
boundary layer × actuator family on randomly perturbed plants; the arm's sources and inverses.
Short runs (a few hundred steps), so a formula that differs between the Python classes and
their compiled use fails here (tests/test_mutation.py checks that it does).
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from controllers import MotorPD, SineTorque, TorsionInverse, VTSController, VTSObserver
from flexbed.scenarios import REGISTRY, get
from flexbed.sim.backends import select_loop
from flexbed.sim.models import FlexibleJointParams, build_flexible_joint, flexible_joint_spec
from flexbed.sim.plant import CompliantJoint, Plant
from flexbed.sim.simulation import ClosedLoop
from hysteresis import (
    BoucWen,
    Dahl,
    ExtendedHysteresis,
    JointTorqueLaw,
    MaxwellSlip,
    Parallel,
    Play,
    Polynomial,
    PrandtlIshlinskii,
    Stop,
)

BACKENDS = ("python", "hybrid", "compiled")
K, P, C = 1e4, 1e7, 20.0

OPERATORS = {
    "polynomial": Polynomial(K, P),
    "stop": Parallel((Polynomial(K, P), Stop(1e7, C))),
    "play": Parallel((Polynomial(K, 0.0), Play(2e-4))),
    "dahl": Parallel((Polynomial(K, 0.0), Dahl(5e6, C, 1.0))),
    "dahl_alpha": Parallel((Polynomial(K, 0.0), Dahl(5e6, C, 0.5))),
    "bouc_wen": BoucWen(k=K, ratio=0.4, A=1.0, beta=600.0, gamma=200.0, n=1.0),
    "bouc_wen_n2": BoucWen(k=K, ratio=0.4, A=1.0, beta=3e5, gamma=1e5, n=2.0, max_substep=1e-4),
    "prandtl_ishlinskii": PrandtlIshlinskii((0.0, 1e-4, 3e-4, 6e-4), (K, 2e3, 1e3, 5e2)),
    "maxwell_slip": MaxwellSlip((5e3, 3e3), (1.0, 4.0), K),
    "extended": Parallel((Polynomial(K, 0.0), ExtendedHysteresis(m_r=50.0, m_l=80.0))),
}


def _vts(source, kind):
    return VTSController(
        4e3, 120.0, VTSObserver(1.0, 200.0, 1e-4, 0.1),
        TorsionInverse(K, P, C, 1e7, kind), source, theta_ref=0.3, u_ff=15.0,
    )  # fmt: skip


CONTROLLERS = {
    "sine": SineTorque((300.0, 80.0), (3.0, 11.0), offset=20.0),
    "pd": MotorPD(4e3, 120.0, theta_ref=0.3, u_ff=15.0),
    **{
        f"vts_{source}_{kind}": _vts(source, kind)
        for source, kind in itertools.product(
            ("none", "vts", "encoder"), ("memoryless", "hysteretic")
        )
    },
}


def _trajectory(loop, backend, steps, every_run=(0.6, 0.4)):
    active, ran = select_loop(loop, backend)
    assert ran == backend
    rec = loop.new_recorder(chunk_size=97)
    with active.callback_installed():
        active.start()
        for share in every_run:  # two calls: the second continues where the first stopped
            active.run(round(steps * share), rec)
    return rec.trajectory(), loop


def _assert_same(runs):
    (ta, la), *rest = runs
    for tb, lb in rest:
        np.testing.assert_array_equal(ta.time, tb.time)
        np.testing.assert_array_equal(ta.step, tb.step)
        for group in ta.groups:
            np.testing.assert_array_equal(ta.values[group], tb.values[group], err_msg=group)
        np.testing.assert_array_equal(la.plant.data.userdata, lb.plant.data.userdata)
        sa, sb = la.loop_state(), lb.loop_state()
        np.testing.assert_array_equal(sa.controller, sb.controller)
        assert sa.step == sb.step


def _joint_loop(op, ctl, integrator, every):
    params = FlexibleJointParams(1.0, 2.0, 0.1, 5.0, 1e-4, integrator)
    model = build_flexible_joint(params)
    if op.state_size > model.nuserdata:  # room for every part's memory
        spec = flexible_joint_spec(params)
        spec.nuserdata = op.state_size
        model = spec.compile()
    plant = Plant(model, [CompliantJoint("torsion", JointTorqueLaw(op, 2.0))])
    plant.reset(qpos=np.array([-0.2, 0.0]))
    return ClosedLoop(plant, ctl, every)


#: One part of every kind with memory (scaled to load the joint without dominating it).
MEMORIED = {
    "stop": Stop(1e7, C / 2),
    "play": Play(1e-4),
    "dahl": Dahl(4e6, C / 2, 0.5),
    "bouc_wen": BoucWen(k=K / 4, ratio=0.4, A=1.0, beta=600.0, gamma=200.0, n=1.0),
    "prandtl_ishlinskii": PrandtlIshlinskii((0.0, 2e-4), (K / 4, 1e3)),
    "maxwell_slip": MaxwellSlip((2e3, 1e3), (2.0, 3.0), K / 4),
    "extended": ExtendedHysteresis(m_r=40.0, m_l=60.0),
}


@pytest.mark.parametrize("second", list(MEMORIED))
def test_parallel_with_several_memoried_parts(second):
    """A Parallel law with a memoried part of each kind after a first memoried part (and the
    same kind twice): every part's memory advances in every backend. One controller that
    reverses the torsion (hysteretic VTS) on each integrator."""
    law = Parallel((Polynomial(K, P), Stop(1e7, C), MEMORIED[second], MEMORIED[second]))
    for integrator, every in (("rk4", 1), ("euler", 3)):
        ctl = CONTROLLERS["vts_vts_hysteretic"]
        runs = [
            _trajectory(_joint_loop(law, ctl, integrator, every), b, 300) for b in BACKENDS
        ]
        _assert_same(runs)
        mem = runs[0][0].values["hysteresis/memory"]
        assert all(np.ptp(mem[:, j]) > 0 for j in range(mem.shape[1])), second  # all advance


def test_parallel_with_every_memoried_kind_at_once():
    law = Parallel((Polynomial(K, P), Stop(1e7, C), *MEMORIED.values()))
    runs = [
        _trajectory(_joint_loop(law, CONTROLLERS["sine"], "rk4", 1), b, 300) for b in BACKENDS
    ]
    _assert_same(runs)


@pytest.mark.parametrize("ctl", list(CONTROLLERS))
@pytest.mark.parametrize("op", list(OPERATORS))
def test_single_joint_matrix(op, ctl):
    parity = (list(OPERATORS).index(op) + list(CONTROLLERS).index(ctl)) % 2
    integrator, every = ("rk4", 1) if parity else ("euler", 3)
    runs = [
        _trajectory(_joint_loop(OPERATORS[op], CONTROLLERS[ctl], integrator, every), b, 300)
        for b in BACKENDS
    ]
    _assert_same(runs)
    x = runs[0][0].channel("plant/sensors", "torsion")
    assert np.ptp(x) > 0  # the joint was actually loaded


SMC = [
    ("theorem31", "extended"), ("lemma31", "extended"), ("classic", "extended"),
    ("backlash", "backlash"), ("deadzone", "deadzone"), ("theorem31", "backlash"),
]  # fmt: skip


@pytest.mark.parametrize("epsilon", [0.05, 0.0])
@pytest.mark.parametrize("term", ["x1cos", "x2sqcos", "none"])
@pytest.mark.parametrize(("law", "family"), SMC)
def test_smc_matrix(law, family, term, epsilon):
    scenario = get("smc.fig3")
    params = dataclasses.replace(
        scenario.defaults, controller=law, hysteresis=family, plant_term=term, epsilon=epsilon,
        perturbation="random", domain="bound" if term == "none" else "segment",
    )  # fmt: skip
    runs = [_trajectory(scenario.build(params, 7).loop, b, 300) for b in BACKENDS]
    _assert_same(runs)


@pytest.mark.parametrize("inverse", ["memoryless", "hysteretic"])
@pytest.mark.parametrize(("f1", "f2"), [("vts", "encoder"), ("none", "vts"), ("encoder", "none")])
def test_arm_matrix(f1, f2, inverse):
    scenario = get("arm.p2p")
    params = dataclasses.replace(
        scenario.defaults, torsion_feedback_1=f1, torsion_feedback_2=f2, inverse=inverse,
        deflection_ff=True, law_2="dahl",
    )  # fmt: skip
    runs = [_trajectory(scenario.build(params, 0).loop, b, 400) for b in BACKENDS]
    _assert_same(runs)


def test_flexbed_diff_between_backends_is_empty(tmp_path, capsys):
    from flexbed.cli import main
    from flexbed.runner import run_scenario

    for backend in BACKENDS:
        run_scenario(
            "vts.hyst_grav", {"backend": backend}, out_dir=tmp_path / backend, duration=0.05
        )
    for other in ("hybrid", "compiled"):
        a, b = tmp_path / "python" / "trace.rrd", tmp_path / other / "trace.rrd"
        code = main(["diff", str(a), str(b), "--check", "--atol", "0", "--rtol", "0"])
        assert code == 0, capsys.readouterr().out


@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_every_registered_scenario_runs_compiled_and_bit_identical(name):
    scenario = REGISTRY[name]
    runs = [_trajectory(scenario.build(scenario.defaults, 3).loop, b, 120) for b in BACKENDS]
    _assert_same(runs)
