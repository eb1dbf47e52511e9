"""The hysteresis memory is recorded under names that say what each entry is (``owner.name``,
the kernels' memory records), in the memory's own order, for every operator kind."""

from __future__ import annotations

import numpy as np
import pytest

import hysteresis.kernels as K
from flexbed.scenarios import get
from hysteresis import (
    BoucWen,
    Dahl,
    MaxwellSlip,
    Parallel,
    Play,
    Polynomial,
    PrandtlIshlinskii,
    Stop,
)


@pytest.mark.parametrize(
    ("op", "names"),
    [
        (Polynomial(1.0, 0.0), ()),
        (Stop(10.0, 1.0), K.STOP_MEMORY),
        (Play(0.1), K.PLAY_MEMORY),
        (Dahl(10.0, 1.0), K.DAHL_MEMORY),
        (BoucWen(), K.BOUC_WEN_MEMORY),
        (PrandtlIshlinskii((0.0, 0.1), (1.0, 0.5)), ("play[0]", "play[1]")),
        (
            MaxwellSlip((1.0, 2.0, 3.0), (0.1, 0.2, 0.3)),
            ("x", "forces[0]", "forces[1]", "forces[2]"),
        ),
        (Parallel((Polynomial(1.0, 0.0), Stop(10.0, 1.0))), ("stop.x", "stop.y")),
        (
            Parallel((Stop(10.0, 1.0), Stop(20.0, 2.0))),
            ("stop0.x", "stop0.y", "stop1.x", "stop1.y"),
        ),
        (Parallel((Dahl(10.0, 1.0), Stop(20.0, 2.0))), ("dahl.x", "dahl.f", "stop.x", "stop.y")),
    ],
)
def test_every_operator_names_each_memory_entry(op, names):
    assert op.memory_names == tuple(names)
    assert len(op.memory_names) == op.state_size == len(op.initial_state(0.0))


def test_a_stop_remembers_its_input_under_x_and_its_output_under_y():
    """The names are where the kernels keep x and y: after the input reaches 0.5, ``x`` is 0.5
    and ``y`` the clipped force."""
    op = Stop(10.0, 1.0)
    s = op.advance(0.5, op.initial_state(0.0))
    named = dict(zip(op.memory_names, s, strict=True))
    assert named == {"x": 0.5, "y": 1.0}


@pytest.mark.parametrize(
    ("scenario", "names"),
    [
        ("vts.hyst_grav", ("torsion.stop.x", "torsion.stop.y")),
        ("smc.fig3", ("actuator.v", "actuator.u")),
    ],
)
def test_the_trace_channels_are_owner_dot_name(scenario, names):
    loop = get(scenario).build(get(scenario).defaults, 0).loop
    assert loop.channel_groups()["hysteresis/memory"] == names


def test_the_recorded_memory_is_the_plants_under_those_names():
    """``torsion.stop.x`` is the torsion the memory was committed at: the torsion hinge's
    coordinate of the same row, exactly; ``torsion.stop.y`` stays within the Coulomb limit c."""
    import flexbed

    r = flexbed.run("vts.hyst_grav", duration=0.05)
    x = r["hysteresis/memory/torsion.stop.x"]
    y = r["hysteresis/memory/torsion.stop.y"]
    np.testing.assert_array_equal(x[1:], r["plant/qpos/torsion"][1:])
    c = get("vts.hyst_grav").defaults.c
    assert np.max(np.abs(y)) <= c * (1 + 1e-12) and np.max(np.abs(y)) > 0.5 * c
