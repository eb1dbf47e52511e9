"""A layout change made consistently in a class and its ``*_LAYOUT`` changes what the kernels
read with it, by construction (kernels read parameters through offsets derived from the
layouts, hysteresis/layout.py).

In a temporary copy of the package: Stop's two fields swapped, a field inserted into
ExtendedHysteresis (which shifts its derived corners too) and into VTSController (which
shifts its reference and feed-forward), and the entries of Stop's and ExtendedHysteresis'
memory records swapped (kernels read memory through offsets of ``*_MEMORY`` too). The same
closed loop then gives the same bits as the unchanged package (the recorded memory: the same
columns, in the swapped order) — on the Python backend here, on the compiled one in the slow
test (which compiles the kernels afresh in the copy).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

EDITS = (
    ("hysteresis/elementary.py", "    stiffness: float\n    limit: float\n",
     "    limit: float\n    stiffness: float\n"),
    ("hysteresis/kernels.py", 'STOP_LAYOUT = ("stiffness", "limit")',
     'STOP_LAYOUT = ("limit", "stiffness")'),
    ("hysteresis/extended.py", "    m_s: float | None = None\n",
     "    spare: float = 3.0\n    m_s: float | None = None\n"),
    ("hysteresis/kernels.py", '"c_t", "c_r", "c_b", "c_l", "m_s", "m_i")',
     '"c_t", "c_r", "c_b", "c_l", "spare", "m_s", "m_i")'),
    ("controllers/vts.py", '    source: TorsionSource = "vts"\n',
     '    source: TorsionSource = "vts"\n    spare: float = 7.0\n'),
    ("controllers/kernels.py", '"source", "theta_ref", "u_ff",\n)',
     '"source", "spare", "theta_ref", "u_ff",\n)'),
    # the memory records: Stop's and ExtendedHysteresis' entries swapped
    ("hysteresis/kernels.py", 'STOP_MEMORY = ("x", "y")', 'STOP_MEMORY = ("y", "x")'),
    ("hysteresis/kernels.py", 'EXTENDED_MEMORY = ("v", "u")', 'EXTENDED_MEMORY = ("u", "v")'),
)  # fmt: skip

RUN = """
import hashlib, sys
import numpy as np
from controllers import TorsionInverse, VTSController, VTSObserver
from flexbed.sim.backends import select_loop
from flexbed.sim.models import FlexibleJointParams, build_flexible_joint
from flexbed.sim.plant import CompliantJoint, Plant
from flexbed.sim.simulation import ClosedLoop
from hysteresis import ExtendedHysteresis, JointTorqueLaw, Parallel, Polynomial, Stop

law = Parallel((Polynomial(1e4, 1e7), Stop(stiffness=1e7, limit=20.0),
                ExtendedHysteresis(m_r=50.0, m_l=80.0, m_s=60.0, m_i=70.0)))
ctl = VTSController(4e3, 120.0, VTSObserver(1.0, 200.0, 1e-4, 0.1),
                    TorsionInverse(1e4, 1e7, 20.0, 1e7, "hysteretic"), "vts",
                    theta_ref=0.3, u_ff=15.0)
model = build_flexible_joint(FlexibleJointParams(1.0, 2.0, 0.1, 5.0, 1e-4, "rk4"))
plant = Plant(model, [CompliantJoint("torsion", JointTorqueLaw(law, 2.0))])
plant.reset(qpos=np.array([-0.2, 0.0]))
loop = ClosedLoop(plant, ctl, 1)
active, ran = select_loop(loop, sys.argv[1])
assert ran == sys.argv[1], ran
rec = loop.new_recorder(chunk_size=64)
with active.callback_installed():
    active.start()
    active.run(300, rec)
traj = rec.trajectory()
h = hashlib.sha256()
for group in sorted(traj.groups):
    values = np.ascontiguousarray(traj.values[group])
    if group == "hysteresis/memory":  # laid out as the memory layouts say: compare as a set
        values = np.ascontiguousarray(sorted(values.T, key=lambda c: c.tobytes()))
    h.update(values.tobytes())
print(h.hexdigest(), float(np.ptp(traj.channel("plant/sensors", "torsion"))))
"""


def _edited_copy(tmp: Path) -> Path:
    dst = tmp / "src"
    ignore = shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc")
    for name in ("hysteresis", "controllers", "flexbed", "mjcf"):
        shutil.copytree(ROOT / name, dst / name, ignore=ignore)
    for rel, old, new in EDITS:
        path = dst / rel
        text = path.read_text()
        assert text.count(old) == 1, (rel, old)
        path.write_text(text.replace(old, new))
    return dst


def _run(src: Path, backend: str, cache: Path) -> str:
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(cache))
    out = subprocess.run(
        [sys.executable, "-c", RUN, backend], cwd=src, env=env, capture_output=True, text=True,
        check=False,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    digest, ptp = out.stdout.split()
    assert float(ptp) > 0  # the joint was loaded
    return digest


def _check(tmp_path: Path, backend: str) -> None:
    src = _edited_copy(tmp_path)
    from hysteresis.kernels import STOP_LIMIT  # the unchanged package: limit second

    assert STOP_LIMIT == 1
    mod = subprocess.run(
        [sys.executable, "-c", "from hysteresis.kernels import STOP_LIMIT, EX_V1, STOP_MEM_X,"
         " EX_MEM_V; from controllers.kernels import VTS_THETA_REF;"
         "print(STOP_LIMIT, EX_V1, VTS_THETA_REF, STOP_MEM_X, EX_MEM_V)"],
        env=dict(os.environ, PYTHONPATH=str(src)), cwd=src, capture_output=True, text=True,
        check=True,
    ).stdout.split()  # fmt: skip
    assert mod == ["0", "11", "13", "1", "1"]  # the edits moved them (unchanged: 1, 10, 12, 0, 0)
    cache = tmp_path / "numba"
    assert _run(src, backend, cache) == _run(ROOT, backend, cache)


def test_a_consistent_layout_change_moves_what_the_python_kernels_read(tmp_path):
    _check(tmp_path, "python")


@pytest.mark.slow
def test_a_consistent_layout_change_moves_what_the_compiled_kernels_read(tmp_path):
    _check(tmp_path, "compiled")
