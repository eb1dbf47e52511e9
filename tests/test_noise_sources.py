"""Every noise source of the sensing layer, on alone and all together: each measured channel
carries exactly its own source's draws (docs/sensing.md: source s draws from its own child
seed, the same rows whichever other sources are on)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from flexbed.runner import run_scenario
from flexbed.sim.sensing import NOISE_SOURCES, noise_rows

SEED = 11
#: source -> (parameter, measured channel, std)
SOURCES = {
    "motor_encoder": ("noise_motor", "motor_angle", 1e-4),
    "link_encoder": ("noise_link", "link_angle", 2e-4),
    "torque": ("torque_noise", "motor_torque", 3.0),
}
SUBSETS = [(s,) for s in SOURCES] + [tuple(SOURCES)]


@pytest.mark.parametrize("on", SUBSETS, ids=lambda s: "+".join(s))
def test_each_noise_source_draws_its_own_stream(tmp_path, on):
    sets = {SOURCES[s][0]: str(SOURCES[s][2]) for s in on}
    sets["torsion_feedback"] = "encoder"  # the controller reads the link encoder too
    result = run_scenario(
        "vts.hyst_grav", sets, seed=SEED, out_dir=tmp_path / "run", duration=0.05
    )
    assert result.status == "ok"
    traj = result.trajectory
    n = len(traj.step)
    for source, (_, channel, std) in SOURCES.items():
        err = traj.channel("controller/measured", channel) - traj.channel("plant/sensors", channel)
        if source in on:
            draws = noise_rows(SEED, NOISE_SOURCES.index(source), 0, n)
            scale = np.max(np.abs(traj.channel("plant/sensors", channel))) + std
            np.testing.assert_allclose(err, std * draws, rtol=0, atol=1e-12 * scale)
            others = [s for s in range(len(NOISE_SOURCES)) if s != NOISE_SOURCES.index(source)]
            for other in others:  # not another source's stream
                assert not np.allclose(err, std * noise_rows(SEED, other, 0, n))
        else:
            np.testing.assert_array_equal(err, 0.0)


def test_the_three_streams_are_uncorrelated():
    rows = [noise_rows(SEED, s, 0, 4000) for s in range(len(NOISE_SOURCES))]
    for a, b in itertools.combinations(rows, 2):
        assert abs(np.corrcoef(a, b)[0, 1]) < 4 / np.sqrt(4000)  # 4 σ of a null correlation
