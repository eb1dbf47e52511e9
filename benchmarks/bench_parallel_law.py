"""Cost of the compiled joint law of a ``Parallel`` of 1, 2 and 4 parts (not a test).

Times ``plant_passive`` + ``plant_commit`` (the compiled plant callback and memory commit, see
``flexbed/sim/compiled/wiring.py``) called from a jitted loop on a sinusoidal torsion, best of
nine runs, and reports them in ns per step and as a ratio to the bare operator (one part),
measured in the same run. Compare two source trees by running it with each on
``PYTHONPATH``::

    .venv/bin/python benchmarks/bench_parallel_law.py [--steps 200000]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from flexbed.sim.compiled import kernels as CK
from flexbed.sim.compiled.programs import plant_program
from flexbed.sim.models import FlexibleJointParams, build_flexible_joint
from flexbed.sim.plant import CompliantJoint, Plant
from hysteresis import Dahl, JointTorqueLaw, Parallel, Play, Polynomial, Stop

PARTS = (Polynomial(1e4, 1e7), Stop(1e7, 20.0), Dahl(5e6, 20.0, 1.0), Play(2e-4))
passive, commit = CK.plant_passive, CK.plant_commit


@njit
def _drive(cfg, par, mem, qpos, qvel, qfrc, ctrl, steps):
    for k in range(steps):
        qpos[0] = 1e-3 * np.sin(1e-3 * k)
        passive(cfg, par, qpos, qvel, qfrc, mem)
        commit(cfg, par, qpos, ctrl, mem)
    return qfrc[0]


def _best(args, steps: int) -> float:
    _drive(*args, 10)
    best = np.inf
    for _ in range(9):
        t = time.perf_counter()
        _drive(*args, steps)
        best = min(best, time.perf_counter() - t)
    return best / steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200_000)
    steps = ap.parse_args().steps
    model = build_flexible_joint(FlexibleJointParams(1.0, 2.0, 0.1, 5.0, 1e-4, "euler"))
    bare = None
    for n in (1, 2, 4):
        op = Parallel(PARTS[:n]) if n > 1 else PARTS[0]
        plant = Plant(model, [CompliantJoint("torsion", JointTorqueLaw(op, 2.0))])
        plant.reset(qpos=np.array([-0.2, 0.0]))
        prog, d = plant_program(plant), plant.data
        args = (prog.cfg, prog.par, d.userdata.copy(), d.qpos.copy(), d.qvel.copy(),
                np.zeros(len(d.qvel)), d.ctrl.copy())  # fmt: skip
        law = _best(args, steps)
        bare = law if bare is None else bare
        print(f"parts={n}: passive+commit {1e9 * law:6.1f} ns/step ({law / bare:.2f}x one part)")


if __name__ == "__main__":
    main()
