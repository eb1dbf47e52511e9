"""The trace's blueprint, per scenario family: every view shows data that is in the file.

Each family runs a few milliseconds with the real MuJoCo and Rerun and writes a real ``.rrd``;
the layout the viewer gets (``run/blueprint``, the same spec the embedded blueprint is built
from) is checked against the entities that actually hold data, so that a renamed channel or
group cannot silently empty a view.
"""

from __future__ import annotations

import json

import pytest
from rerun.chunk import RrdReader

from flexbed import scenarios
from flexbed.runner import run_scenario
from flexbed.traces.channels import MAX_SERIES, QUANTITIES, describe, plan
from flexbed.traces.trace import POSE_GROUP

FAMILIES = {
    "joint.sine": {"overview": {"angles [rad]", "torsion [rad]", "torques [N·m]"}},
    "vts.hyst_grav": {
        "overview": {"angles [rad]", "torsion [rad]", "velocities [rad/s]", "torques [N·m]"},
        "paper figures": {
            "VTS Fig. 7: motor θ and link q position [rad]",
            "VTS Fig. 8: torsion phase portrait (x, ẋ)",
        },
    },
    "smc.fig3": {
        "overview": {"actuator: command v, output u [N·m]", "sliding surface [rad/s]"},
        "paper figures": {
            "SMC Fig. 3(a): states x1 [rad], x2 [rad/s]",
            "SMC Fig. 3(b): command v [N·m]",
            "SMC Fig. 3(c): delivered u = f(v) [N·m]",
            "SMC Fig. 3(d): operating points (v, u)",
        },
    },
    "arm.regulate": {
        "overview": {"torques, joint 1 [N·m]", "torques, joint 2 [N·m]", "angles [rad]"}
    },
}


def _contents(path):
    """``(spec, {entity: archetype columns}, number of series per Scalars entity)``."""
    reader = RrdReader(path)
    assert reader.blueprints(), "the file carries no blueprint"
    spec, columns, series = None, {}, {}
    for chunk in reader.stream().to_chunks():
        entity = chunk.entity_path.lstrip("/")
        rb = chunk.to_record_batch()
        columns.setdefault(entity, set()).update(rb.schema.names)
        if entity == "run/blueprint":
            text = rb.column("TextDocument:text")[0].as_py()
            spec = json.loads(text[0] if isinstance(text, list) else text)
        if "SeriesLines:names" in rb.schema.names:
            series[entity] = len(rb.column("SeriesLines:names")[0].as_py())
    assert spec is not None, "no run/blueprint in the trace"
    return spec, columns, series


@pytest.fixture(scope="module", params=sorted(FAMILIES))
def family(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(request.param)
    result = run_scenario(request.param, {}, out_dir=out, duration=0.02)
    return request.param, result, _contents(out / "trace.rrd")


def test_opens_on_sim_time_with_every_view_populated(family):
    name, result, (spec, columns, series) = family
    assert spec["timeline"] == "sim_time"
    tabs = dict((title, views) for title, views in spec["tabs"])
    assert next(iter(tabs)) == "overview"
    for title, views in tabs.items():
        assert views, f"tab {title} is empty"
        for view in views:
            assert view["entities"], f"view {view['name']} shows nothing"
            for entity in view["entities"]:
                if view["kind"] == "timeseries":
                    assert "Scalars:scalars" in columns.get(entity, ()), (view["name"], entity)
                elif view["kind"] == "loop":
                    assert "LineStrips2D:strips" in columns.get(entity, ()), entity
                    assert "Points2D:positions" in columns.get(f"{entity}/current", ())
                    assert "Points2D:labels" in columns.get(f"{entity}/axes/x_ticks", ())
                elif view["kind"] == "image":
                    assert "EncodedImage:blob" in columns.get(entity, ()), entity
                elif view["kind"] == "3d":
                    assert any(e.startswith("world/") for e in columns), "no bodies"
            if view["kind"] == "timeseries":
                assert "[" in view["name"] and view["name"].endswith("]"), view["name"]
                assert sum(series[e] for e in view["entities"]) <= MAX_SERIES, view["name"]
                lo, hi = view["range"]
                assert lo == 0.0 and hi > 0
    for tab, expected in FAMILIES[name].items():
        assert expected <= {v["name"] for v in tabs[tab]}, tab
    whole = [v for v in tabs["overview"] if v["kind"] == "timeseries"]
    assert all(v["range"][1] == pytest.approx(result.trajectory.time[-1]) for v in whole)
    shown = {e for views in tabs.values() for v in views for e in v["entities"]}
    scalars = {e for e, c in columns.items() if "Scalars:scalars" in c} - {"plant/time"}
    assert scalars <= shown, f"recorded but in no view: {sorted(scalars - shown)}"


def test_figures_tab_shows_every_png(family):
    _, result, (spec, _, _) = family
    pngs = sorted(p.stem for p in result.out_dir.glob("*.png"))
    tabs = dict((title, views) for title, views in spec["tabs"])
    if pngs:
        assert sorted(v["name"] for v in tabs["figures"]) == pngs
    else:
        assert "figures" not in tabs


def test_every_channel_of_every_scenario_is_described():
    for sname in scenarios.names():
        s = scenarios.get(sname)
        groups = s.build(s.defaults, 0).loop.new_recorder().all_groups
        groups.pop(POSE_GROUP)
        for group, names in groups.items():
            for n in names:
                ch = describe(group, n)
                assert ch.quantity in QUANTITIES, f"{sname}: {group}/{n} has no description"
                assert ch.label != n or group.startswith("hysteresis"), (sname, group, n)
        layout = plan(groups)
        assert all(
            sum(len(layout.entities[e][1]) for e in p.entities) <= MAX_SERIES
            for p in layout.plots
        )


def test_new_group_lands_in_the_view_of_its_quantity():
    """A layer that records known channels under its own group (e.g. measured signals) gets
    them into the plot of their quantity, marked with the group; unknown ones get a plot."""
    layout = plan(
        {
            "plant/sensors": ("motor_angle", "link_angle"),
            "sensing/measured": ("link_angle", "strain_gauge"),
        }
    )
    angles = next(p for p in layout.plots if p.key == "angles")
    assert "sensing/measured/angles" in angles.entities
    assert layout.entities["sensing/measured/angles"][2] == ("link angle q (measured)",)
    other = next(p for p in layout.plots if "sensing/measured/values" in p.entities)
    assert other.title == "sensing/measured"
