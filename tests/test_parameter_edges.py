"""The glossary's range of every scenario parameter is the range its builder accepts, and the
documented edge values run.

For each numeric parameter of each scenario with a range in flexbed/glossary.py: an excluded
bound is refused with :class:`InvalidParameterError`, an included bound is accepted (and a
lower bound of 0, "none", runs a few steps); so a glossary entry that disagrees with the
validation in the builder fails here. Combinations the documentation names (``fs = 0`` with
``fc > 0``: no Stribeck peak) are run and checked against their definition.
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

from flexbed import scenarios
from flexbed.errors import InvalidParameterError
from flexbed.glossary import parameter
from flexbed.sim.backends import select_loop

_BOUND = re.compile(r"^(>=|>)\s*(-?[\d.e+-]+)$")
_INTERVAL = re.compile(r"^([\[(])\s*(-?[\d.e+-]+)\s*,\s*(-?[\d.e+-]+)\s*([\])])$")


def bounds(rng: str) -> list[tuple[float, bool]]:
    """``[(value, included)]`` of the bounds a glossary range states (none for "any", "")."""
    if m := _BOUND.match(rng):
        return [(float(m[2]), m[1] == ">=")]
    if m := _INTERVAL.match(rng):
        return [(float(m[2]), m[1] == "["), (float(m[3]), m[4] == "]")]
    return []


def test_bounds_reads_every_range_form():
    assert bounds("> 0") == [(0.0, False)]
    assert bounds(">= 1") == [(1.0, True)]
    assert bounds("> -1") == [(-1.0, False)]
    assert bounds("[0, 1)") == [(0.0, True), (1.0, False)]
    assert bounds("(0, 0.01]") == [(0.0, False), (0.01, True)]
    assert bounds("finite") == bounds("any") == []


def _build(scenario, **values):
    params = dataclasses.replace(scenario.defaults, **values)
    return scenario.build(params, 0)


def _accepts(scenario, name, value) -> bool:
    try:
        _build(scenario, **{name: value})
    except InvalidParameterError:
        return False
    return True


def _cases():
    """Per parameter class (scenarios sharing one validate alike), its first scenario."""
    seen: set[str] = set()
    for sname in scenarios.names():
        scenario = scenarios.get(sname)
        cls = type(scenario.defaults).__name__
        if cls in seen:
            continue
        seen.add(cls)
        for f in dataclasses.fields(scenario.defaults):
            default = getattr(scenario.defaults, f.name)
            if isinstance(default, bool) or not isinstance(default, int | float):
                continue
            term = parameter(f.name, cls)
            for value, included in bounds(term.range if term else ""):
                yield pytest.param(sname, f.name, value, included, id=f"{sname}-{f.name}-{value}")


@pytest.mark.parametrize(("sname", "name", "value", "included"), list(_cases()))
def test_the_glossary_range_is_the_builders(sname, name, value, included):
    """The bound itself is accepted exactly when the glossary includes it; an included bound
    is also the last accepted value (just beyond it is refused). (No probe just inside an
    excluded bound: a time step of 1e-9 s would allocate a run's tables.)"""
    scenario = scenarios.get(sname)
    default = getattr(scenario.defaults, name)
    is_int = isinstance(default, int)
    beyond = -1.0 if value <= default else 1.0  # away from the admissible side
    at = int(value) if is_int else value
    assert _accepts(scenario, name, at) == included, (
        f"{sname}: the glossary says {name} {'may' if included else 'may not'} be {at}"
    )
    if included:
        outer = int(value + beyond) if is_int else value + beyond * max(abs(value), 1.0) * 1e-9
        assert not _accepts(scenario, name, outer), f"{sname}: {name}={outer} is accepted"


def _run(setup, steps=20):
    active, _ = select_loop(setup.loop, "python")
    rec = setup.loop.new_recorder(chunk_size=64)
    with active.callback_installed():
        active.start()
        active.run(steps, rec)
    return rec.trajectory()


@pytest.mark.parametrize(
    ("sname", "name"),
    [
        (p.values[0], p.values[1])
        for p in _cases()
        if p.values[2] == 0.0 and p.values[3]  # 0 where 0 is allowed
    ],
)
def test_zero_where_zero_is_allowed_runs(sname, name):
    scenario = scenarios.get(sname)
    zero = 0 if isinstance(getattr(scenario.defaults, name), int) else 0.0
    traj = _run(_build(scenario, **{name: zero}))
    for group, values in traj.values.items():
        assert np.all(np.isfinite(values)), f"{sname} with {name}=0: {group} not finite"


def test_fs_zero_with_fc_means_no_stribeck_peak():
    """docs: ``fs = 0`` is f_s = f_c. The plant's friction on the motor hinge, read back from
    MuJoCo's passive force, is then ``fc tanh(θ̇/v_ε)`` — the same as fs = fc."""
    from controllers.friction import StribeckFriction

    fc, v_eps = 2.0, 1e-3
    no_peak, flat = StribeckFriction(fc=fc, fs=0.0, v_eps=v_eps), StribeckFriction(fc=fc, fs=fc)
    for v in (-0.5, -1e-3, 0.0, 2e-4, 0.004, 3.0):
        assert no_peak.torque(v) == flat.torque(v) == fc * math.tanh(v / v_eps)
    assert no_peak.static_level == fc
    scenario = scenarios.get("vts.hyst_grav")
    setup = _build(scenario, fc=fc, fs=0.0, v_eps=0.05)  # v_eps: explicit-stiffness bound
    traj = _run(setup, 200)
    plant = setup.plant
    d, m = plant.data, plant.model
    vel = traj.channel("plant/qvel", "motor")
    assert np.max(np.abs(vel)) > 1e-3  # the motor moved: the friction acted
    # the friction force at the final state, from MuJoCo's own passive-force buffer
    dof = m.jnt_dofadr[0]
    applied = d.qfrc_passive[dof] + m.dof_damping[dof] * d.qvel[dof]
    assert applied == pytest.approx(-fc * math.tanh(d.qvel[dof] / 0.05), rel=1e-9, abs=1e-12)
