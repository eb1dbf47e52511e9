"""The zoo's kernels read their parameters by name (controllers/zoo_layout.py): a field
inserted consistently in a class and its layout moves what the kernel reads with it, a field
added to a class alone is refused, and the codes the kernels compare with are the classes'
Literal choices.

The insertion runs in a temporary copy of the package (as tests/test_layout_by_name.py does
for the laws): a field inserted into TorsionFeedbackPD, StateFeedback and DisturbanceObserver
and their layouts, which shifts the reference, the feed-forward, the surface and the observer's
friction. The same closed loops then give the same bits as the unchanged package (python
backend here; tests/test_zoo_compiled.py checks compiled against python).
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import controllers.zoo_kernels as Z
from controllers.dob import DisturbanceObserver
from controllers.state_feedback import StateFeedback
from controllers.torsion_pd import TorsionFeedbackPD
from controllers.zoo_layout import check_fields
from hysteresis.layout import choices

ROOT = Path(__file__).resolve().parents[1]

EDITS = (
    ("controllers/torsion_pd.py", '    feedback: Feedback = "observer"\n',
     '    feedback: Feedback = "observer"\n    spare: float = 7.0\n'),
    ("controllers/zoo_kernels.py", '"feedback", "theta_ref", "u_ff",\n',
     '"feedback", "spare", "theta_ref", "u_ff",\n'),
    ("controllers/state_feedback.py", '    source: Source = "encoder"\n',
     '    source: Source = "encoder"\n    spare: float = 7.0\n'),
    ("controllers/zoo_kernels.py", '"D", "source", *vec4("S")',
     '"D", "source", "spare", *vec4("S")'),
    ("controllers/dob.py", "    B: float = 0.0\n", "    spare: float = 3.0\n    B: float = 0.0\n"),
    ("controllers/zoo_kernels.py", 'DOB_LAYOUT = ("J", "g", "T", "B")',
     'DOB_LAYOUT = ("J", "g", "T", "spare", "B")'),
)  # fmt: skip

ENTRIES = ("pd+dob", "pd+kalman", "pi+vts", "lqg", "sliding-mode")

RUN = """
import hashlib, sys
import numpy as np
from flexbed.plugins import with_plugin
from flexbed.runner import build, resolve
from flexbed.studies.benchmark_entries import spec_of_entry
import controllers.zoo_kernels as Z
print(Z.TPD_THETA_REF, Z.SF_S, Z.DOB_B)
for entry in sys.argv[1:]:
    scenario, params = resolve("vts.hyst_grav", {"H": "2.0", "backend": "python"}, 0.03)
    loop = build(with_plugin(scenario, spec_of_entry(entry))[0], params, 0, {}).loop
    rec = loop.new_recorder(chunk_size=64)
    with loop.callback_installed():
        loop.start()
        loop.run(300, rec)
    traj = rec.trajectory()
    h = hashlib.sha256()
    for group in sorted(traj.groups):
        h.update(np.ascontiguousarray(traj.values[group]).tobytes())
    print(entry, h.hexdigest(), float(np.ptp(traj.values["controller/command"])))
"""


def _run(src: Path) -> list[str]:
    env = dict(os.environ, PYTHONPATH=str(src))
    out = subprocess.run(
        [sys.executable, "-c", RUN, *ENTRIES], cwd=src, env=env, capture_output=True, text=True,
        check=False,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout.splitlines()


def test_a_consistent_layout_insertion_moves_what_the_zoo_kernels_read(tmp_path):
    dst = tmp_path / "src"
    ignore = shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc")
    for name in ("hysteresis", "controllers", "flexbed", "mjcf"):
        shutil.copytree(ROOT / name, dst / name, ignore=ignore)
    for rel, old, new in EDITS:
        path = dst / rel
        text = path.read_text()
        assert text.count(old) == 1, (rel, old)
        path.write_text(text.replace(old, new))
    edited, unchanged = _run(dst), _run(ROOT)
    assert unchanged[0] == f"{Z.TPD_THETA_REF} {Z.SF_S} {Z.DOB_B}"
    assert edited[0].split() == [str(Z.TPD_THETA_REF + 1), str(Z.SF_S + 1), str(Z.DOB_B + 1)]
    for a, b in zip(edited[1:], unchanged[1:], strict=True):
        assert a == b  # same entry, same digest
        assert float(a.split()[2]) > 0  # the command moved


@pytest.mark.parametrize(
    ("cls", "layout", "blocks"),
    [
        (TorsionFeedbackPD, Z.TORSION_PD_LAYOUT, ("observer",)),
        (StateFeedback, Z.STATE_FEEDBACK_LAYOUT, ("observer",)),
        (DisturbanceObserver, Z.DOB_LAYOUT, ()),
    ],
)
def test_a_field_added_to_a_class_alone_is_refused(cls, layout, blocks):
    check_fields(cls, layout, blocks)  # the package as it is
    grown = dataclasses.make_dataclass(
        cls.__name__, [("spare", float, dataclasses.field(default=1.0))], bases=(cls,),
        frozen=True,
    )  # fmt: skip
    with pytest.raises(ValueError, match="teach the kernel the new field"):
        check_fields(grown, layout, blocks)


def test_the_kernels_codes_are_the_classes_literal_choices():
    fb = choices(TorsionFeedbackPD, "feedback")
    assert [fb.index(n) for n in ("none", "observer", "encoder")] == [
        Z.FEEDBACK_NONE, Z.FEEDBACK_OBSERVER, Z.FEEDBACK_ENCODER,
    ]  # fmt: skip
    src = choices(StateFeedback, "source")
    assert [src.index(n) for n in ("encoder", "observer")] == [Z.STATE_ENCODER, Z.STATE_OBSERVER]
