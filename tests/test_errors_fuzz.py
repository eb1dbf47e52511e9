"""Fuzzing ``--set`` values of every scenario parameter (docs/errors.md clauses 1-3).

Values are finite, huge, tiny, negative or NaN (and, for choices and flags, valid or not).
Each run either exits 0 with finite (or undefined) metrics, or exits 1 or 2 with one line;
bad input found before the run starts is always 2. Runs go through the same path as
``flexbed run`` in-process (``evaluate``: same parameter parsing, build, work limits and
checks, no trace), plus a command-line variant; durations are a few steps and the step limit
is lowered so that no drawn value can make a run long. Deterministic (derandomised).
"""

from __future__ import annotations

import json
import math
import typing
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flexbed import scenarios
from flexbed.cli import main
from flexbed.errors import exit_status
from flexbed.overrides import field_types
from flexbed.runner import evaluate

SPECIAL_FLOATS = ("1e300", "-1e300", "1e-300", "-1e-300", "-1", "0", "nan", "-nan", "inf")
SPECIAL_INTS = ("-1", "0", "1" + "0" * 30, "nan", "2.5")


def _values(kind) -> st.SearchStrategy[str]:
    if typing.get_origin(kind) is typing.Literal:
        return st.sampled_from([str(c) for c in typing.get_args(kind)] + ["bogus"])
    if kind is bool:
        return st.sampled_from(["true", "false", "maybe"])
    if kind is int:
        return st.one_of(st.sampled_from(SPECIAL_INTS), st.integers(-5, 50).map(str))
    return st.one_of(
        st.sampled_from(SPECIAL_FLOATS),
        st.floats(-1e4, 1e4, allow_nan=False).map(repr),
        st.floats(1e-12, 1e-3).map(repr),
    )


def _assignments(name: str) -> st.SearchStrategy[tuple[str, str]]:
    fields = field_types(type(scenarios.get(name).defaults))
    return st.sampled_from(sorted(fields)).flatmap(
        lambda key: st.tuples(st.just(key), _values(fields[key]))
    )


def _check_evaluate(name: str, key: str, value: str) -> int:
    """Run one override in-process; assert the outcome keeps the contract; return the status."""
    duration = None if key == "duration" else 0.002
    try:
        ev = evaluate(name, {key: value}, duration=duration, max_steps=20_000)
    except Exception as exc:  # bad input, refused before anything ran
        assert exit_status(exc) == 2, f"{key}={value}: {type(exc).__name__}: {exc}"
        assert "\n" not in str(exc) and str(exc)
        return 2
    if ev.status == "ok":
        assert ev.error is None
        assert all(v is None or math.isfinite(v) for v in ev.metrics.values()), ev.metrics
        return 0
    assert ev.status in ("failed", "diverged"), ev.status
    assert ev.error and "\n" not in ev.error, ev.error
    return 1


FAMILIES = {  # representative of each parameter family, examples in the fast run
    "joint.pd": 80,
    "vts.hyst_grav": 80,
    "smc.fig3": 50,
    "arm.regulate": 30,
}
FAST = settings(
    derandomize=True, database=None, deadline=None, suppress_health_check=list(HealthCheck)
)


@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_fuzz_set_values(name):
    @settings(FAST, max_examples=FAMILIES[name])
    @given(_assignments(name))
    def check(assignment):
        _check_evaluate(name, *assignment)

    check()


@pytest.mark.slow
@pytest.mark.parametrize("name", scenarios.names())
def test_fuzz_every_parameter_of_every_scenario(name):
    """Every parameter, each class of value (finite, huge, tiny, negative, NaN) once at least."""
    fields = field_types(type(scenarios.get(name).defaults))
    for key, kind in sorted(fields.items()):
        if kind is float:
            for value in ("1.5", "1e300", "1e-300", "-1", "nan"):
                _check_evaluate(name, key, value)

    @settings(FAST, max_examples=4 * len(fields))
    @given(_assignments(name))
    def check(assignment):
        _check_evaluate(name, *assignment)

    check()


@settings(FAST, max_examples=20)
@given(assignment=_assignments("joint.pd"))
def test_fuzz_on_the_command_line(assignment, tmp_path_factory, capsys):
    """The same through ``flexbed run``: status, one line, and the files it leaves."""
    key, value = assignment
    out = Path(tmp_path_factory.mktemp("fuzz")) / "r"
    argv = ["run", "joint.pd", "--set", f"{key}={value}", "--out", str(out), "--max-steps", "20000"]
    if key != "duration":
        argv += ["--duration", "0.002"]
    capsys.readouterr()
    code = main(argv)
    _, err = capsys.readouterr()
    if code == 0:
        assert err == ""
        metrics = json.loads((out / "metrics.json").read_text())
        assert all(v is None or math.isfinite(v) for v in metrics.values())
        return
    assert code in (1, 2), (code, err)
    assert len(err.splitlines()) == 1 and err.startswith("flexbed: error: "), err
    if code == 2:
        assert not out.exists()  # bad input: nothing written
    else:
        info = json.loads((out / "run.json").read_text())
        assert info["status"] in ("failed", "diverged") and not (out / "metrics.json").exists()


# ----------------------------------------------------------------------------- other surfaces
def _one_line_error(exc: BaseException) -> int:
    code = exit_status(exc)
    assert code in (1, 2), f"{type(exc).__name__}: {exc}"
    assert isinstance(exc, Exception) and "\n" not in str(exc) and str(exc), repr(exc)
    return code


JSON_VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-5, 5), st.floats(allow_nan=False), st.text(max_size=4),
    st.lists(st.integers(), max_size=2), st.dictionaries(st.text(max_size=3), st.integers(),
                                                         max_size=2),
)  # fmt: skip
ROW_KEYS = ("sample", "kind", "name", "seed", "overrides", "status", "metrics", "error")


@settings(FAST, max_examples=60)
@given(st.dictionaries(st.sampled_from(ROW_KEYS), JSON_VALUES, min_size=4))
def test_fuzz_resume_log_rows(row):
    """A result row of any shape is either usable (table and summary are written from it) or
    refused naming the file and line (exit 2), never a raw exception."""
    import tempfile

    from flexbed.studies.campaign import CampaignError, CampaignSpec, summarize, write_table
    from flexbed.studies.campaign_log import _read_log
    from flexbed.studies.campaign_table import _scored

    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "results.jsonl"
        log.write_text(json.dumps(row) + "\n")
        try:
            rows = _read_log(log)
        except CampaignError as exc:
            assert _one_line_error(exc) == 2 and "results.jsonl line 1" in str(exc)
            return
        scored = [_scored(r, None) for r in rows.values()]
        write_table(scored, Path(tmp) / "results.csv")
        summarize(CampaignSpec("vts.hyst_grav", 1), scored, 1)


API_SEEDS = st.one_of(st.integers(-3, 3), st.sampled_from([1.5, "abc", True, None, 2**70, -0.0]))
API_OVERRIDES = st.one_of(
    st.none(), st.just("H=0.5"), st.just(["kp", 1]), st.just({"kp": 5000}), st.just({"kp": "x"}),
    st.just({1: 2}), st.just({"nope": 1}), st.just({"kp": float("nan")}),
)  # fmt: skip
API_DURATIONS = st.sampled_from([0.002, None, float("nan"), -1.0, 0.0, "0.01", True, 1e308])


@settings(FAST, max_examples=40)
@given(API_OVERRIDES, API_SEEDS, API_DURATIONS)
def test_fuzz_api_arguments(overrides, seed, duration):
    """``flexbed.run`` returns a result or raises one specific one-line error (exit 2)."""
    import flexbed

    if duration is None:
        duration = 0.002  # keep the valid runs short
    try:
        r = flexbed.run("joint.pd", overrides, duration=duration, seed=seed)
    except Exception as exc:
        assert _one_line_error(exc) == 2
        return
    assert isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0
    assert r.status in ("ok", "failed", "diverged")


GRID_TEXT = st.lists(
    st.sampled_from(["kp=1,2", "kp=1,1.0", "kp=", "=1", "kd=1,x", "nope=1", "kp=1,2,1",
                     "theta_ref=0,1e308", "kp=nan", "kp=1,2e0", "integrator=rk4,euler"]),
    min_size=0, max_size=3,
)  # fmt: skip


@settings(FAST, max_examples=40)
@given(GRID_TEXT)
def test_fuzz_sweep_grid(items):
    """``--grid`` values are parsed and every point resolved before any run: a bad grid is one
    line (exit 2), never a raw exception or a point that runs twice."""
    from flexbed.studies.sweep import SweepSpec, _validate_points, parse_grid

    try:
        spec = SweepSpec.of("joint.pd", parse_grid(items), 1, 0, {}, 0.002)
        _validate_points(spec)
    except Exception as exc:
        assert _one_line_error(exc) == 2
        return
    points = [tuple(sorted(p.items())) for p in spec.points()]
    assert len(set(points)) == len(points)


@settings(FAST, max_examples=12)
@given(
    scale=st.sampled_from([1.0, 1e-301, 1e300, 1e-120, 1e90]),
    delay=st.sampled_from([None, 0, 1, 400, 401, 100000]),
    initial=st.sampled_from(["0", "inf", "nan", "-1e308", "2"]),
)
def test_fuzz_identify_inputs(scale, delay, initial, tmp_path_factory, capsys):
    """``flexbed identify`` on data of any magnitude, any delay and initial input: exit 0 with
    identified.json, or exit 2 with one line and no output directory."""
    import numpy as np

    tmp = Path(tmp_path_factory.mktemp("ident"))
    t = np.linspace(0.0, 2.0, 401)
    x = 0.01 * np.sin(2 * np.pi * t) * scale
    tau = 1e4 * x + 5.0 * np.gradient(x, t)
    np.savez(tmp / "d.npz", t=t, x=x, tau=tau)
    argv = ["identify", str(tmp / "d.npz"), "--law", "linear", "--input", "x", "--output", "tau",
            "--initial-input", initial, "--out", str(tmp / "id")]  # fmt: skip
    if delay is not None:
        argv += ["--delay", str(delay)]
    capsys.readouterr()
    code = main(argv)
    _, err = capsys.readouterr()
    if code == 0:
        assert (tmp / "id" / "identified.json").is_file()
        return
    assert code == 2 and len(err.splitlines()) == 1 and err.startswith("flexbed: error: "), err
    assert not (tmp / "id").exists()


@settings(FAST, max_examples=6)
@given(st.sampled_from(["L", "J", "H", "k", "Kp", "D"]), st.sampled_from(SPECIAL_FLOATS))
def test_fuzz_stability_set(key, value):
    """The stability analysis from any ``--set`` value: a result, or one line (exit 2)."""
    from flexbed.analysis.stability import build_report, params_from_overrides
    from flexbed.cli import _numerically

    overrides = {key: value, "points_per_decade": "50", "n_sweep": "3"}
    try:
        _numerically("the stability analysis", f"{key}={value}",
                     lambda: build_report(params_from_overrides(overrides)))  # fmt: skip
    except Exception as exc:
        assert _one_line_error(exc) == 2


@settings(FAST, max_examples=10)
@given(st.sampled_from([1, 10, 20_000, 10**6, 10**8, 10**12]))
def test_fuzz_bench_steps(steps):
    """``bench --steps N`` times N steps or refuses before timing (exit 2); never fewer."""
    from flexbed.studies.bench import bench_params

    try:
        params = bench_params("joint.pd", steps)
    except Exception as exc:
        assert _one_line_error(exc) == 2 and "lower --steps" in str(exc)
        return
    assert round(params.duration / params.dt) >= steps


COMMANDS = st.one_of(
    st.sampled_from(["full", None, [], [1.0, 2.0], [[1.0]], {"u": 1}, b"x", [float("nan")],
                     [float("inf")], [1e300], object(), [1j]]),
    st.floats(allow_nan=True).map(lambda v: [v]),
)  # fmt: skip


@settings(FAST, max_examples=30)
@given(COMMANDS)
def test_fuzz_plugin_commands(command):
    """Whatever a plug-in's step returns as its command, the run is refused at the first step
    (exit 2) or runs to a status with one line: never a raw exception."""
    import plugin_faults

    plugin_faults.COMMAND[0] = command
    try:
        ev = evaluate("joint.pd", {"controller_plugin": "plugin_faults:configured"},
                      duration=0.002)  # fmt: skip
    except Exception as exc:
        assert _one_line_error(exc) == 2
        return
    assert ev.status in ("ok", "failed", "diverged")
    assert ev.status == "ok" or (ev.error and "\n" not in ev.error)


@settings(FAST, max_examples=40)
@given(st.one_of(st.text(max_size=20), JSON_VALUES.map(json.dumps),
                 st.dictionaries(st.sampled_from(["scenario", "parameters", "seed", "steps"]),
                                 JSON_VALUES).map(json.dumps)))  # fmt: skip
def test_fuzz_corrupt_trace_metadata(text):
    """A trace whose run/metadata is any text: replay and diff refuse it naming the file
    (exit 2), or compare; never a raw exception."""
    import tempfile

    import rerun as rr

    from flexbed.traces.replay import read_trace, replay_controller

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "meta.rrd"
        rec = rr.RecordingStream("flexbed")
        rec.save(str(path))
        rec.log("run/metadata", rr.TextDocument(text), static=True)
        rec.flush()
        rec.disconnect()
        for call in (read_trace, replay_controller):
            try:
                call(path)
            except Exception as exc:
                assert _one_line_error(exc) == 2, exc
                assert "meta.rrd" in str(exc) or "scenario" in str(exc) or "trace" in str(exc)


@settings(FAST, max_examples=20)
@given(st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                          st.sampled_from([1e11, -1e11, 0.0])), min_size=1, max_size=4))
def test_fuzz_gym_actions(actions):
    """Any action sequence: each step returns a finite observation; a step that MuJoCo would
    not simulate as asked ends the episode with ``info["error"]``."""
    import numpy as np

    gym = pytest.importorskip("gymnasium")
    import flexbed.gym_env  # noqa: F401 (registers the envs)

    env = gym.make("flexbed/joint.pd", max_torque=1e12)
    env.reset(seed=0)
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(np.array([a]))
        assert np.all(np.isfinite(obs)) and math.isfinite(reward)
        if not math.isfinite(a) or abs(a) > 1e10:
            assert terminated and info["error"], (a, info)
        if terminated or truncated:
            break
        assert info == {}
    env.close()


@settings(FAST, max_examples=20)
@given(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-2, 2),
                 st.sampled_from(["1e-6", None, True])))
def test_fuzz_regression_tolerances(rtol):
    """The pytest plugin's ``rtol``: a finite number >= 0, else one specific ValueError."""
    from types import SimpleNamespace

    import numpy as np

    from flexbed.pytest_plugin import FlexbedRegression

    class Stored:
        request = None

        def check(self, data, **kwargs):
            self.data = data

    result = SimpleNamespace(ok=True, time=np.arange(3.0), signals={"plant/sensors/q": np.ones(3)},
                             metrics={"q_final": 1.0})  # fmt: skip
    reg = FlexbedRegression(Stored())
    reg._stored_keys = lambda basename, fullpath: None  # nothing stored yet
    try:
        reg.check(result, rtol=rtol)
    except ValueError as exc:
        assert "need a finite rtol >= 0" in str(exc)
        assert not (isinstance(rtol, (int, float)) and not isinstance(rtol, bool)
                    and math.isfinite(rtol) and rtol >= 0)  # fmt: skip
        return
    assert isinstance(rtol, (int, float)) and math.isfinite(rtol) and rtol >= 0


@settings(FAST, max_examples=6)
@given(st.sampled_from(["metrics.json", "run.json", "trace"]), st.integers(1, 3))
def test_fuzz_full_disk(which, times):
    """ENOSPC at any of a run's writes, once or more: exit 1 with one line, and the directory
    is complete or its run.json says failed (no metrics.json beside a failure)."""
    import errno
    import tempfile

    import flexbed.runner
    from flexbed.traces import rundir
    from flexbed.traces.trace import TraceWriter

    real_write, real_close = rundir.write_atomic, TraceWriter.close
    count = [0]

    def write(path, data):
        if Path(path).name == which and count[0] < times:
            count[0] += 1
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        real_write(path, data)

    def close(self):
        real_close(self)
        if which == "trace" and count[0] < times:
            count[0] += 1
            raise OSError(errno.ENOSPC, "No space left on device")

    with tempfile.TemporaryDirectory() as tmp, pytest.MonkeyPatch.context() as mp:
        mp.setattr(rundir, "write_atomic", write)
        mp.setattr(flexbed.runner, "write_atomic", write)
        mp.setattr(TraceWriter, "close", close)
        out = Path(tmp) / "r"
        code = main(["run", "joint.pd", "--duration", "0.002", "--out", str(out)])
        assert code == 1
        if (out / "run.json").exists():
            info = json.loads((out / "run.json").read_text())
            assert info["status"] == "failed" and "No space left" in info["error"]
        assert not (out / "metrics.json").exists()
        assert not list(out.glob(".*.tmp"))
