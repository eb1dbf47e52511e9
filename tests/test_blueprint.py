"""The trace's blueprint, per scenario family: every view shows data that is in the file.

Each family runs a few milliseconds with the real MuJoCo and Rerun and writes a real ``.rrd``;
the layout the viewer gets (``run/blueprint``, the same spec the embedded blueprint is built
from) is checked against the entities that actually hold data, so that a renamed channel or
group cannot silently empty a view.
"""

from __future__ import annotations

import json
import re

import pytest
from rerun.chunk import RrdReader

from flexbed import scenarios
from flexbed.runner import run_scenario
from flexbed.traces.blueprint import rows_of
from flexbed.traces.channels import MAX_SERIES, QUANTITIES, describe, plan
from flexbed.traces.colors import series_colors
from flexbed.traces.rrd import DISPLAY_ONLY
from flexbed.traces.trace import POSE_GROUP, read_trace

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
    "robot.posture": {
        "overview": {
            "torsion [rad]",
            "end-effector position [m]",
            "motor command ctrl = u_c / (gear·gain) [ctrl]",
        }
    },
}
#: a robot's views of joint angles and commands (mjcf/arm3: joints and actuators)
ARM3_JOINTS = ("base_yaw", "shoulder", "elbow")


def _contents(path):
    """``(spec, {entity: archetype columns}, number of series per Scalars entity)``; the
    texts of TextDocuments and the series names land in ``columns`` under ``entity#text`` /
    ``entity#names``."""
    reader = RrdReader(path)
    assert reader.blueprints(), "the file carries no blueprint"
    spec, columns, series = None, {}, {}
    for chunk in reader.stream().to_chunks():
        entity = chunk.entity_path.lstrip("/")
        rb = chunk.to_record_batch()
        columns.setdefault(entity, set()).update(rb.schema.names)
        if "TextDocument:text" in rb.schema.names:
            text = rb.column("TextDocument:text")[0].as_py()
            columns[f"{entity}#text"] = text[0] if isinstance(text, list) else text
        if "TextDocument:media_type" in rb.schema.names:
            media = rb.column("TextDocument:media_type")[0].as_py()
            columns[f"{entity}#media"] = media[0] if isinstance(media, list) else media
        if entity == "run/blueprint":
            spec = json.loads(columns[f"{entity}#text"])
        if "SeriesLines:names" in rb.schema.names:
            names = rb.column("SeriesLines:names")[0].as_py()
            series[entity] = len(names)
            columns[f"{entity}#names"] = names
            if "SeriesLines:aggregation_policy" in rb.schema.names:
                columns[f"{entity}#aggregation"] = rb.column("SeriesLines:aggregation_policy")[
                    0
                ].as_py()
    assert spec is not None, "no run/blueprint in the trace"
    return spec, columns, series


@pytest.fixture(scope="module", params=sorted(FAMILIES))
def family(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(request.param)
    result = run_scenario(request.param, {}, out=out, duration=0.02)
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
                # the unit in the title (a split view ends with its part: "angles [rad] (1/2)")
                assert re.search(r"\[[^\]]+\]( \(\d+/\d+\))?$", view["name"]), view["name"]
                data = [e for e in view["entities"] if not e.startswith(DISPLAY_ONLY)]
                assert sum(series[e] for e in data) <= MAX_SERIES, view["name"]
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
    pngs = sorted(p.stem for p in result.out.glob("*.png"))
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


def _views(spec, tab):
    return dict((title, views) for title, views in spec["tabs"])[tab]


def test_overview_has_a_verdict_panel_with_status_settling_and_metrics(family):
    name, result, (spec, columns, _) = family
    overview = _views(spec, "overview")
    texts = [v for v in overview if v["kind"] == "text"]
    assert [v["entities"] for v in texts] == [["run/verdict"]]
    verdict = columns["run/verdict#text"]
    assert columns["run/verdict#media"] == "text/markdown"
    assert f"{name}: {result.status}" in verdict
    assert "**settled**" in verdict and "**overrides**" in verdict  # duration=0.02 overrides
    assert "`duration` = 0.02" in verdict
    for key in result.metrics:  # every metric, with its unit where known
        assert f"`{key}`" in verdict
    if name.startswith("vts."):
        assert "| `q_final` |" in verdict and "| rad |" in verdict
        assert "link angle q − target" in verdict  # the steady-state error
    run_tab = _views(spec, "run")
    assert {v["entities"][0] for v in run_tab} == {"run/verdict", "run/summary"}
    summary = columns["run/summary#text"]
    assert summary.startswith(f"# {name}") and "\\u" not in summary and "{" not in summary


def test_targets_and_limits_are_drawn_in_the_views_of_their_channels(family):
    name, result, (spec, columns, _) = family
    overview = {v["name"]: v["entities"] for v in _views(spec, "overview")}
    expected = {
        "joint.sine": {},  # open loop: no target
        "vts.hyst_grav": {"angles [rad]": "targets/plant/sensors/link_angle"},
        "smc.fig3": {"angles [rad]": "targets/plant/sensors/angle"},
        "arm.regulate": {
            "angles [rad]": "targets/plant/sensors/link_angle_1",
            "end-effector position [m]": "targets/plant/sensors/end_effector_0",
            "torques, joint 1 [N·m]": "limits/motor_1",
            "torques, joint 2 [N·m]": "limits/motor_2",
        },
        "robot.posture": {
            "angles [rad] (1/2)": "targets/plant/sensors/link_angle_base_yaw",
            "end-effector position [m]": "targets/plant/sensors/end_effector_2",
            "motor command ctrl = u_c / (gear·gain) [ctrl]": "limits/motor_elbow",
        },
    }[name]
    for view, entity in expected.items():
        assert entity in overview[view], (view, overview[view])
        assert "Scalars:scalars" in columns[entity]
    drawn = {e for ents in overview.values() for e in ents if e.startswith(("targets/", "limits/"))}
    assert bool(drawn) == bool(expected)
    if name == "arm.regulate":
        assert columns["limits/motor_1#names"] == ["motor_1 limit ±300"] * 2  # one legend entry
        assert "motor_1 ∈ [-300, 300] N·m" in columns["run/verdict#text"]
    if name == "joint.sine":
        assert "open-loop excitation" in columns["run/verdict#text"]
    if name == "robot.posture":
        ctrl_view = overview["motor command ctrl = u_c / (gear·gain) [ctrl]"]
        assert {f"limits/motor_{j}" for j in ARM3_JOINTS} <= set(ctrl_view)
        assert {f"targets/plant/sensors/link_angle_{j}" for j in ARM3_JOINTS} <= {
            e for ents in overview.values() for e in ents
        }
        # the limit is in ctrl units (arm3: ctrlrange ±1.5, gear 100) and the verdict gives
        # the torque at the gear output; no torque limit is drawn on a ctrl axis
        verdict = columns["run/verdict#text"]
        assert "motor_base_yaw: ctrl ∈ [-1.5, 1.5] = [-150, 150] N·m at the gear output" in verdict
        assert "motor_elbow: ctrl ∈ [-0.8, 0.8] = [-80, 80] N·m" in verdict
        assert "the link angle of base_yaw, shoulder, elbow did not settle" in verdict  # by joint
        # and the same limits as torques at the gear output, where the delivered torque is
        for j, lim in (("base_yaw", 150.0), ("elbow", 80.0)):
            entity = f"limits/motor_{j}_torque"
            views = [v for v, ents in overview.items() if entity in ents]
            assert views and all(v.startswith("torques [N·m]") for v in views), views
            assert columns[f"{entity}#names"] == [f"motor_{j} limit × gear·gain ±{lim:g}"] * 2
            _, values = _series_values(result.out / "trace.rrd", entity)
            assert values.tolist() == [[lim, -lim]] * 2
        assert "| `peak_abs_x_shoulder` | " in verdict and "| rad |" in verdict


def test_series_draw_true_peaks_and_labels_render(family):
    """MinMax aggregation on every series; no combining dot (θ̇ renders as θ in the viewer);
    the command and the delivered torque never share a label."""
    _, _, (_, columns, series) = family
    for entity in series:
        if entity == "plant/time":
            continue
        assert columns.get(f"{entity}#aggregation") == [5], entity  # AggregationPolicy.MinMax
        for label in columns[f"{entity}#names"]:
            assert "\u0307" not in label, label
    # one name per entity's series (a limit's two lines share one, and one legend entry)
    labels = [n for e in series for n in dict.fromkeys(columns[f"{e}#names"])]
    assert len(labels) == len(set(labels)), sorted(labels)
    shared = [e for e in series if len(set(columns[f"{e}#names"])) < len(columns[f"{e}#names"])]
    assert all(e.startswith("limits/") for e in shared), shared


def test_no_empty_grid_cells():
    assert rows_of(5, 3) == [3, 2] and rows_of(4, 3) == [2, 2] and rows_of(7, 2) == [2, 2, 2, 1]
    assert rows_of(3, 3) == [3] and rows_of(1, 2) == [1] and rows_of(0, 2) == []
    for n in range(1, 13):
        for cols in (2, 3):
            rows = rows_of(n, cols)
            assert sum(rows) == n and max(rows) - min(rows) <= 1 and max(rows) <= cols


def test_memory_of_different_units_never_shares_an_axis():
    layout = plan(
        {"hysteresis/memory": ("torsion.stop.x", "torsion.stop.y", "actuator.v", "actuator.u")}
    )
    titles = {p.title: p.entities for p in layout.plots}
    assert titles["hysteresis memory [N·m]"] == ("hysteresis/memory/memory_N_m",)
    assert len(layout.entities["hysteresis/memory/memory_N_m"][1]) == 2  # v and u, both N·m
    alone = [t for t in titles if "torsion.stop" in t]
    assert len(alone) == 2  # unknown units: one plot each


def test_channel_colours_do_not_depend_on_the_other_channels():
    small = plan({"plant/sensors": ("motor_angle", "link_angle")})
    large = plan({"plant/sensors": ("link_angle", "torsion", "motor_velocity")})
    c_small = series_colors(small)["plant/sensors/angles"]
    c_large = series_colors(large)
    assert c_small[1] == c_large["plant/sensors/angles"][0]  # link angle q: one colour
    assert len(set(map(tuple, c_small))) == 2


@pytest.fixture(scope="module")
def sensed(tmp_path_factory):
    """vts.hyst_grav with 2^14-count encoders, 10 N·m torque noise and a delay."""
    out = tmp_path_factory.mktemp("sensed")
    overrides = {"counts_motor": "16384", "counts_link": "16384", "torque_noise": "10",
                 "delay": "2"}  # fmt: skip
    result = run_scenario("vts.hyst_grav", overrides, out=out, duration=0.02)
    return result, _contents(out / "trace.rrd")


def test_a_sensing_layer_gets_measured_minus_true_views(sensed):
    result, (spec, columns, _) = sensed
    overview = {v["name"]: v["entities"] for v in _views(spec, "overview")}
    assert overview["measured − true: angles [rad]"] == ["sensing/error/angles"]
    assert overview["measured − true: torques [N·m]"] == ["sensing/error/torques"]
    assert "actuation/applied/torques" in overview["torques [N·m]"]
    assert columns["actuation/applied/torques#names"] == ["applied motor torque u_a"]
    _, groups = read_trace(result.out / "trace.rrd")
    assert not any(g.startswith(DISPLAY_ONLY) for g in groups)  # display only, not recorded
    # the error entity holds measured − true, row by row
    from rerun.chunk import RrdReader

    err = [c for c in RrdReader(result.out / "trace.rrd").stream().to_chunks()
           if c.entity_path == "/sensing/error/torques"]  # fmt: skip
    import numpy as np

    rb = err[0].to_record_batch()
    step = rb.column("step").to_numpy()
    values = rb.column("Scalars:scalars").flatten().to_numpy()
    names, _, steps, measured = groups["controller/measured"]
    true_names, _, _, true = groups["plant/sensors"]
    k = np.searchsorted(steps, step)
    expected = measured[k, names.index("motor_torque")] - true[k, true_names.index("motor_torque")]
    assert np.array_equal(values, expected) and np.any(values != 0)


def test_a_clean_run_has_no_error_views(family):
    _, _, (spec, _, _) = family
    assert not any(v["name"].startswith("measured − true") for v in _views(spec, "overview"))


def _series_values(path, entity):
    """``(step, values)`` of a Scalars entity of the file, rows by step."""
    import numpy as np

    rows = []
    for c in RrdReader(path).stream().to_chunks():
        if c.entity_path == f"/{entity}":
            rb = c.to_record_batch()
            if "Scalars:scalars" not in rb.schema.names:
                continue
            steps = rb.column("step").to_numpy()
            vals = np.array(rb.column("Scalars:scalars").to_pylist(), dtype=float)
            rows += list(zip(steps, vals, strict=True))
    rows.sort(key=lambda r: r[0])
    return np.array([r[0] for r in rows]), np.array([r[1] for r in rows])


@pytest.mark.parametrize("family", ["robot.posture"], indirect=True)
def test_robot_targets_are_the_keyframe_and_its_forward_kinematics(family):
    """robot.posture's targets against MuJoCo itself: the link references are arm3's first
    keyframe, the end-effector target is the site of the rigid arm3 posed at that keyframe."""
    _, result, _ = family
    import mujoco
    import numpy as np

    from mjcf import model_path

    m = mujoco.MjModel.from_xml_path(str(model_path("arm3")))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    site = d.site("end_effector").xpos
    path = result.out / "trace.rrd"
    for k, j in enumerate(ARM3_JOINTS):
        _, v = _series_values(path, f"targets/plant/sensors/link_angle_{j}")
        assert np.all(v == m.key_qpos[0][k]), j
    for c in range(3):
        _, v = _series_values(path, f"targets/plant/sensors/end_effector_{c}")
        np.testing.assert_allclose(v, site[c], rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def sensed_robot(tmp_path_factory):
    """robot.posture with 2^14-count encoders and 5 N·m torque noise."""
    out = tmp_path_factory.mktemp("sensed_robot")
    overrides = {"counts_motor": "16384", "counts_link": "16384", "torque_noise": "5"}
    result = run_scenario("robot.posture", overrides, out=out, duration=0.02)
    return result, _contents(out / "trace.rrd")


def test_a_robot_with_a_sensing_layer_gets_measured_minus_true_views(sensed_robot):
    import numpy as np

    result, (spec, columns, _) = sensed_robot
    overview = {v["name"]: v["entities"] for v in _views(spec, "overview")}
    errors = {k: v for k, v in overview.items() if k.startswith("measured − true")}
    assert {"measured − true: angles [rad]", "measured − true: torques [N·m]"} <= set(errors)
    assert columns["sensing/error/torques#names"] == [
        f"delivered motor torque u[{j}] (error)" for j in ARM3_JOINTS
    ]
    assert "`torque_noise` = 5" in columns["run/verdict#text"]
    _, groups = read_trace(result.out / "trace.rrd")
    names, _, steps, measured = groups["controller/measured"]
    true_names, _, _, true = groups["plant/sensors"]
    step, values = _series_values(result.out / "trace.rrd", "sensing/error/angles")
    k = np.searchsorted(steps, step)
    for c, j in enumerate(ARM3_JOINTS):
        n = f"motor_angle_{j}"
        expected = measured[k, names.index(n)] - true[k, true_names.index(n)]
        assert np.array_equal(values[:, c], expected)
    half_count = np.pi / 16384  # the quantisation alone, before the motion within a period
    assert np.all(np.abs(values[0]) <= half_count + 1e-15)


def test_a_limit_has_one_legend_name_for_its_lines():
    from flexbed.traces.writer import limit_name

    assert limit_name("m limit", [(1.5, "max"), (-1.5, "min")]) == "m limit ±1.5"
    assert limit_name("m limit", [(2.0, "max"), (-1.0, "min")]) == "m limit [-1, 2]"
    assert limit_name("m limit", [(2.0, "max")]) == "m limit (max) 2"
