"""``flexbed run --viewer``: MuJoCo's passive viewer on the run's own mjData.

Without a display the run says so in one line and carries on headless. With one (e.g. under
``Xvfb``), a perturbation set in the viewer's own perturbation state — what a Ctrl + right-drag
sets — is applied by ``sync`` as ``xfrc_applied``, moves the link and is recorded in the trace.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import run_cli_without_display

from flexbed.live_viewer import FORCE_NAMES, LiveViewer, floor_height
from flexbed.runner import run_scenario
from flexbed.traces.trace import has_display, read_trace


def test_viewer_without_display_is_one_line_and_runs_headless(tmp_path):
    out = tmp_path / "h"
    proc = run_cli_without_display(
        "run", "joint.pd", "--duration", "0.02", "--out", str(out), "--viewer"
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert lines == ["flexbed: warning: --viewer: no display (DISPLAY/WAYLAND_DISPLAY unset); "
                     "running headless"]  # fmt: skip
    read_trace(out / "trace.rrd")


def test_bad_slowdown_is_rejected():
    with pytest.raises(ValueError, match="slow-motion factor"):
        LiveViewer(slowdown=0)


class _Pusher(LiveViewer):
    """Opens the real viewer, then drags the link as the mouse would (translate perturbation
    on the selected body, reference point 0.2 m above the grabbed point)."""

    def _open(self, plant):
        import mujoco

        handle = super()._open(plant)
        m, d = plant.model, plant.data
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "link")
        mujoco.mj_forward(m, d)
        with handle.lock():
            pert = handle.perturb
            pert.select = b
            pert.active = int(mujoco.mjtPertBit.mjPERT_TRANSLATE)
            pert.localpos[:] = [0.3, 0.0, 0.0]
            pert.localmass = float(m.body_subtreemass[b])
            pert.refpos[:] = d.xpos[b] + np.array([0.3, 0.0, 0.2])
        return handle


@pytest.mark.skipif(not has_display(), reason="needs a display (run under Xvfb)")
def test_a_push_in_the_viewer_reaches_the_plant_and_the_trace(tmp_path):
    pushed = run_scenario(
        "joint.pd", {}, out_dir=tmp_path / "p", duration=0.2,
        live=_Pusher(slowdown=0.25, keep_open=0.0),
    )
    plain = run_scenario("joint.pd", {}, out_dir=tmp_path / "n", duration=0.2)
    _, groups = read_trace(tmp_path / "p" / "trace.rrd")
    names, _, _, force = groups["plant/external_force/link"]
    assert names == FORCE_NAMES and np.abs(force[:, 2]).max() > 1.0  # pulled up (+z)
    q = pushed.trajectory.channel("plant/sensors", "link_angle")
    q0 = plain.trajectory.channel("plant/sensors", "link_angle")
    assert np.abs(q - q0).max() > 1e-4  # the push moved the link


def test_a_live_run_records_one_chunk_per_frame():
    """The chunked backends report progress once per chunk: one frame of steps per chunk."""
    assert LiveViewer().chunk_rows(1e-4) == 167  # 1/60 s of wall time at real time
    assert LiveViewer(slowdown=4.0).chunk_rows(1e-4) == 42
    assert LiveViewer(frame=1.0).chunk_rows(1e-3) == 1000
    assert LiveViewer(slowdown=1e6).chunk_rows(1e-4) == 1  # never zero
    assert LiveViewer().keep_open == float("inf")  # stays open until closed by default


def test_the_floor_lies_under_every_geom():
    import mujoco

    from flexbed.scenarios.arm import make_arm_plant
    from flexbed.scenarios.joint import JointPlantParams, make_plant

    for plant in (make_plant(JointPlantParams()), make_arm_plant(_arm_params())[0]):
        m, d = plant.model, plant.data
        mujoco.mj_forward(m, d)
        z = floor_height(m, d)
        low = min(d.geom_xpos[g, 2] - m.geom_rbound[g] for g in range(m.ngeom))
        assert z < low and low - z == pytest.approx(0.02)
    flat = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><geom type='plane' size='1 1 .1' pos='0 0 -0.5'/>"
        "<body pos='0 0 1'><freejoint/><geom type='sphere' size='.1'/></body></worldbody></mujoco>"
    )
    data = mujoco.MjData(flat)
    mujoco.mj_forward(flat, data)
    assert floor_height(flat, data) == -0.5  # the model's own plane is the floor


def _arm_params():
    from flexbed.scenarios.arm import ArmParams

    return ArmParams()


@pytest.mark.skipif(not has_display(), reason="needs a display (run under Xvfb)")
def test_the_viewer_is_updated_every_frame_on_the_compiled_backend(tmp_path):
    """backend=compiled records in chunks: watched live, a chunk (and a sync) per frame."""
    ticks: list[float] = []
    live = LiveViewer(slowdown=1.0, keep_open=0.0)
    run_scenario(
        "joint.pd", {"backend": "compiled"}, out_dir=tmp_path / "c", duration=0.2, live=live,
        progress=lambda t, total: ticks.append(t),
    )  # fmt: skip
    assert live.error is None
    gaps = np.diff(ticks)
    assert len(ticks) >= 10 and gaps.max() <= live.chunk_rows(1e-4) * 1e-4 + 1e-9
