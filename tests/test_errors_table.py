"""docs/errors.md, clause by clause: one row per case over every command and the library API.

A row is an argv for ``flexbed.cli.main`` (run in-process) or an API call, the exit status
expected (for a call: :func:`flexbed.errors.exit_status` of what it raises, 0 if it returns),
a fragment of the one line it must print (stdout for status 0, stderr otherwise; for a call,
of the exception or of the returned text) and the files expected afterwards: ``True`` present,
``False`` absent, a word: ``run.json``'s ``status``.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
import pytest

from flexbed.cli import main
from flexbed.errors import exit_status

RUN = ("--duration", "0.01", "--out", "{tmp}/r")
DIVERGE = ("--set", "kp=1e9", "--set", "dt=0.01", "--set", "integrator=euler", "--duration", "1")
CAMP = ("campaign", "vts.hyst_grav", "--samples", "2", "--workers", "1", "--duration", "0.01")


@dataclass(frozen=True)
class Case:
    id: str
    argv: tuple[str, ...] | None = None
    call: Callable[[Path], object] | None = None
    code: int = 0
    fragment: str = ""
    files: Mapping[str, bool | str] = field(default_factory=dict)
    setup: Callable[[Path], None] | None = None


# ----------------------------------------------------------------------------- set-ups
def _prior_run(scenario: str = "joint.sine", *extra: str) -> Callable[[Path], None]:
    def setup(tmp: Path) -> None:
        args = ["run", scenario, "--duration", "0.01", "--out", str(tmp / "r"), *extra]
        assert main(args) == 0

    return setup


def _foreign_file(tmp: Path) -> None:
    _prior_run()(tmp)
    (tmp / "r" / "notes.txt").write_text("mine")


def _campaign_dir(tmp: Path) -> Path:
    from flexbed.studies.campaign import CampaignSpec, run_campaign

    spec = CampaignSpec("vts.hyst_grav", 2, 0, True, (), 0.01)
    run_campaign(spec, tmp / "c", limit=0, plots=False)  # campaign.json, no samples run
    return tmp / "c"


def _corrupt_log(tmp: Path) -> None:
    out = _campaign_dir(tmp)
    (out / "results.jsonl").write_text('{"sample": 0, "status": "ok"}\n{"sample": 1, broken\n')


def _corrupt_meta(tmp: Path) -> None:
    (_campaign_dir(tmp) / "campaign.json").write_text("{not json")


def _file(tmp: Path) -> None:
    (tmp / "r").write_text("a file, not a directory")


# ----------------------------------------------------------------------------- API calls
def _callbacks_out_of_order(tmp: Path) -> str:
    from flexbed.runner import resolve
    from flexbed.sim.callbacks import captured_warnings, installed_passive

    sc, p = resolve("joint.pd", {}, 0.01)
    a, b = sc.build(p, 0).plant, sc.build(p, 0).plant
    ca, cb = installed_passive(a.model, a.passive), installed_passive(b.model, b.passive)
    wa, wb = captured_warnings([]), captured_warnings([])
    for cm in (ca, cb, wa, wb):
        cm.__enter__()
    for cm in (ca, wa, cb, wb):  # out of order
        cm.__exit__(None, None, None)
    sc.build(p, 0)  # a later compile must work
    return f"passive={mujoco.get_mjcb_passive()} warning={mujoco.get_mju_user_warning()}"


def _run_twice(tmp: Path) -> str:
    from flexbed.runner import resolve

    sc, p = resolve("joint.pd", {}, 0.01)
    loop = sc.build(p, 0).loop
    rec = loop.new_recorder(chunk_size=4)
    with loop.callback_installed():
        loop.start()
        loop.run(5, rec)
        loop.run(5, rec)
    steps = rec.trajectory().step
    assert list(steps) == list(range(11)), list(steps)
    return "boundary recorded once"


def _run_twice_compiled(tmp: Path) -> str:
    from flexbed.runner import resolve
    from flexbed.sim.compiled import compile_loop

    sc, p = resolve("joint.pd", {}, 0.01)
    loop = compile_loop(sc.build(p, 0).loop)
    rec = loop.loop.new_recorder()
    with loop.callback_installed():
        loop.start()
        loop.run(5, rec)
        loop.run(5, rec)
    steps = rec.trajectory().step
    assert list(steps) == list(range(11)), list(steps)
    return "boundary recorded once"


def _default_out_twice(tmp: Path) -> str:
    import os

    from flexbed.runner import _default_out

    cwd = os.getcwd()
    os.chdir(tmp)
    try:
        first = _default_out("joint.pd")
        first.mkdir(parents=True)
        second = _default_out("joint.pd")
    finally:
        os.chdir(cwd)
    assert second != first and not second.exists()
    return "distinct"


def _nan_internals(tmp: Path) -> object:
    from flexbed.runner import require_finite
    from flexbed.traces.recording import Trajectory

    values = {"controller/internals": np.array([[0.0, 1.0], [0.5, np.inf], [np.nan, 2.0]])}
    traj = Trajectory(np.array([0.0, 0.1, 0.2]), np.arange(3), {"controller/internals":
                      ("x_hat", "e")}, values)  # fmt: skip
    return require_finite(traj)


def _counted_warning(which: str) -> Callable[[Path], object]:
    def call(tmp: Path) -> object:
        from flexbed.runner import resolve
        from flexbed.sim.mjwarnings import raise_on_warnings

        sc, p = resolve("joint.pd", {}, 0.01)
        plant = sc.build(p, 0).plant
        raise_on_warnings(plant.model, plant.data, plant.warnings)  # nothing counted: returns
        plant.data.warning[getattr(mujoco.mjtWarning, which)].number = 3
        return raise_on_warnings(plant.model, plant.data, plant.warnings)

    return call


def _plant_flags(tmp: Path) -> str:
    from flexbed.sim.models import FlexibleJointParams, build_flexible_joint
    from flexbed.sim.plant import Plant

    model = build_flexible_joint(FlexibleJointParams())
    kept = copy.copy(model)
    Plant(model, [])
    Plant(copy.copy(kept), [])
    flag = mujoco.mjtDisableBit.mjDSBL_AUTORESET
    assert "copy.copy(model)" in (Plant.__doc__ or "")
    return f"given={bool(model.opt.disableflags & flag)} copy={bool(kept.opt.disableflags & flag)}"


def _overflowing_hysteresis(tmp: Path) -> object:
    from hysteresis import ExtendedHysteresis

    return ExtendedHysteresis(m_r=1e308, c_r=10)


def _evaluate(overrides: dict[str, str]) -> Callable[[Path], str]:
    def call(tmp: Path) -> str:
        from flexbed.runner import evaluate

        ev = evaluate("joint.pd", overrides, duration=0.01)
        return f"{ev.status}: {ev.error}"

    return call


def _run_into_existing(tmp: Path) -> object:
    from flexbed.runner import run_scenario

    (tmp / "r").mkdir()
    (tmp / "r" / "run.json").write_text("{}")
    return run_scenario("joint.pd", {}, out_dir=tmp / "r", duration=0.01)


def _campaign_api_busy(tmp: Path) -> object:
    from flexbed.studies.campaign import CampaignSpec, run_campaign
    from flexbed.traces.rundir import lock

    (tmp / "c").mkdir()
    held = lock(tmp / "c", "test")  # another open file description: flock conflicts
    try:
        return run_campaign(CampaignSpec("vts.hyst_grav", 1, duration=0.01), tmp / "c")
    finally:
        held.release()


# ----------------------------------------------------------------------------- the table
CASES = [
    # --- top level and argparse: one line, exit 2 -------------------------------------------
    Case("no-command", (), code=2, fragment="required: command"),
    Case("unknown-command", ("frobnicate",), code=2, fragment="invalid choice"),
    Case("unknown-option", ("run", "--bogus"), code=2, fragment="unrecognized arguments"),
    Case("list", ("list",), fragment="joint.pd"),
    Case("list-extra", ("list", "x"), code=2, fragment="unrecognized arguments: x"),
    Case("params", ("params", "joint.pd"), fragment="kp = "),
    Case("params-unknown", ("params", "nope"), code=2, fragment="unknown scenario 'nope'"),
    Case("params-missing", ("params",), code=2, fragment="required: name"),
    # --- run: success ---------------------------------------------------------------------
    Case("run-ok", ("run", "joint.pd", *RUN), fragment="wrote",
         files={"r/run.json": "ok", "r/metrics.json": True, "r/trace.rrd": True}),
    Case("run-arm-ok", ("run", "arm.regulate", *RUN), files={"r/run.json": "ok"}),
    # --- run: bad input (clause 1) -----------------------------------------------------------
    Case("run-unknown", ("run", "nope", *RUN), code=2, fragment="unknown scenario 'nope'",
         files={"r": False}),
    Case("set-unknown-key", ("run", "joint.pd", "--set", "nope=1", *RUN), code=2,
         fragment="unknown parameter 'nope'; valid keys", files={"r": False}),
    Case("set-malformed", ("run", "joint.pd", "--set", "kp", *RUN), code=2,
         fragment="malformed override 'kp'"),
    Case("set-not-number", ("run", "joint.pd", "--set", "kp=abc", *RUN), code=2,
         fragment="bad value kp='abc'; expected a number"),
    Case("set-nan", ("run", "joint.pd", "--set", "kp=nan", *RUN), code=2,
         fragment="expected a finite number"),
    Case("set-inf", ("run", "joint.pd", "--set", "J=inf", *RUN), code=2,
         fragment="expected a finite number"),
    Case("set-negative-inertia", ("run", "joint.pd", "--set", "J=-1", *RUN), code=2,
         fragment="need motor inertia J > 0"),
    Case("set-bad-choice", ("run", "joint.pd", "--set", "integrator=foo", *RUN), code=2,
         fragment="choose one of euler"),
    Case("set-bad-bool", ("run", "vts.hyst_grav", "--set", "gravity_ff=maybe", *RUN), code=2,
         fragment="expected true or false"),
    Case("set-bad-backend", ("run", "joint.pd", "--set", "backend=gpu", *RUN), code=2,
         fragment="bad value backend='gpu'"),
    Case("set-bad-int", ("run", "vts.hyst_grav", "--set", "control_every=1.5", *RUN), code=2,
         fragment="expected an integer"),
    Case("compile-error", ("run", "joint.pd", "--set", "J=1e-300", *RUN), code=2,
         fragment="MuJoCo cannot compile joint.pd", files={"r": False}),
    Case("overflowing-corners", ("run", "smc.fig3", "--set", "m_r=1e308", "--set", "c_r=10", *RUN),
         code=2, fragment="overflow float64", files={"r": False}),
    Case("step-limit-dt", ("run", "joint.pd", "--set", "dt=1e-300", *RUN), code=2,
         fragment="more than the limit of 2e+07", files={"r": False}),
    Case("step-limit-duration", ("run", "joint.pd", "--duration", "1e308", "--out", "{tmp}/r"),
         code=2, fragment="inf steps", files={"r": False}),
    Case("step-limit-override", ("run", "joint.pd", "--max-steps", "50", *RUN), code=2,
         fragment="limit of 50"),
    Case("step-limit-raised", ("run", "joint.pd", "--max-steps", "100", *RUN),
         files={"r/run.json": "ok"}),
    Case("trace-limit", ("run", "joint.pd", "--max-trace-mb", "0.001", *RUN), code=2,
         fragment="MiB", files={"r": False}),
    Case("duration-zero", ("run", "joint.pd", "--duration", "0"), code=2,
         fragment="need --duration > 0, got 0"),
    Case("duration-nan", ("run", "joint.pd", "--duration", "nan"), code=2,
         fragment="need --duration > 0"),
    Case("duration-text", ("run", "joint.pd", "--duration", "abc"), code=2,
         fragment="expected number, got 'abc'"),
    Case("seed-negative", ("run", "joint.pd", "--seed", "-1", *RUN), code=2,
         fragment="need --seed >= 0, got -1"),
    Case("seed-text", ("run", "joint.pd", "--seed", "x", *RUN), code=2,
         fragment="expected integer"),
    Case("out-unwritable", ("run", "joint.pd", "--duration", "0.01", "--out", "/proc/nope/r"),
         code=2, fragment="cannot write to output directory"),
    Case("out-is-a-file", ("run", "joint.pd", *RUN), code=2,
         fragment="cannot write to output directory", setup=_file),
    # --- run: the physics or the commands went wrong (clause 2) --------------------------------
    Case("dropped-commands", ("run", "joint.pd", "--set", "kp=1e11", *RUN), code=1,
         fragment="MuJoCo zeroed every control",
         files={"r/run.json": "failed", "r/trace.rrd": True, "r/metrics.json": False}),
    Case("dropped-commands-compiled",
         ("run", "joint.pd", "--set", "kp=1e11", "--set", "backend=compiled", *RUN), code=1,
         fragment="MuJoCo zeroed every control",
         files={"r/run.json": "failed", "r/metrics.json": False}),
    Case("diverged", ("run", "joint.pd", *DIVERGE, "--out", "{tmp}/r"), code=1,
         fragment="simulation diverged", files={"r/run.json": "diverged", "r/metrics.json": False}),
    Case("diverged-smc", ("run", "smc.fig3", "--set", "lambda_=1e6", "--duration", "0.1",
                          "--out", "{tmp}/r"), code=1, fragment="diverged",
         files={"r/run.json": "diverged"}),
    Case("numpy-overflow-one-line",  # numpy warnings exist on the Python backend only
         ("run", "joint.pd", "--set", "B=1e300", "--set", "backend=python", *RUN), code=1,
         fragment="numerical error in the simulation (RuntimeWarning: overflow",
         files={"r/run.json": "failed", "r/trace.rrd": True, "r/metrics.json": False}),
    Case("dropped-commands-vts", ("run", "vts.hyst_grav", "--set", "kp=1e9", *RUN), code=1,
         fragment="MuJoCo zeroed every control", files={"r/run.json": "failed"}),
    Case("build-overflow", ("run", "arm.regulate", "--set", "gear_ratio_1=1e300", *RUN), code=2,
         fragment="cannot be built with gear_ratio_1=1e300", files={"r": False}),
    Case("build-tabulates-tiny-dt", ("run", "arm.p2p", "--set", "dt=1e-300", *RUN), code=2,
         fragment="more than the limit", files={"r": False}),
    # --- run: output directories (clause 5) ------------------------------------------------
    Case("default-out-is-fresh", call=lambda tmp: _default_out_twice(tmp),
         fragment="distinct"),
    Case("existing-run-refused", ("run", "joint.pd", *RUN), code=2,
         fragment="already holds files", setup=_prior_run(),
         files={"r/run.json": "ok", "r/metrics.json": True}),
    Case("overwrite-diverged-leaves-no-metrics", ("run", "joint.pd", *DIVERGE, "--out",
                                                  "{tmp}/r", "--overwrite"),
         code=1, fragment="diverged", setup=_prior_run(),
         files={"r/run.json": "diverged", "r/metrics.json": False}),
    Case("overwrite-other-scenario-leaves-no-png", ("run", "joint.sine", *RUN, "--overwrite"),
         setup=_prior_run("smc.fig3"),
         files={"r/run.json": "ok", "r/smc_overview.png": False, "r/metrics.json": True}),
    Case("overwrite-refuses-foreign-files", ("run", "joint.pd", *RUN, "--overwrite"), code=2,
         fragment="not a flexbed run's (notes.txt)", setup=_foreign_file,
         files={"r/notes.txt": True, "r/run.json": "ok"}),
    Case("overwrite-empty-dir", ("run", "joint.pd", *RUN, "--overwrite"),
         files={"r/run.json": "ok"}),
    # --- replay ------------------------------------------------------------------------------
    Case("replay-missing", ("replay", "{tmp}/none.rrd"), code=2, fragment="no such trace file"),
    Case("replay-garbage", ("replay", "{traces}/garbage.rrd"), code=2,
         fragment="not a Rerun recording"),
    Case("replay-ok", ("replay", "{traces}/a/trace.rrd", "--check"), fragment="replayed joint.pd"),
    Case("resimulate-into-existing-run", ("replay", "{traces}/a/trace.rrd", "--resimulate",
                                          "--out", "{traces}/short"), code=2,
         fragment="already holds files"),
    Case("resimulate-overwrite", ("replay", "{traces}/a/trace.rrd", "--resimulate", "--check",
                                  "--out", "{tmp}/r", "--overwrite"), setup=_prior_run(),
         fragment="re-simulated joint.pd", files={"r/run.json": "ok"}),
    Case("replay-atol-nan", ("replay", "{traces}/a/trace.rrd", "--atol", "nan"), code=2,
         fragment="need --atol >= 0, got nan"),
    Case("replay-rtol-negative", ("replay", "{traces}/a/trace.rrd", "--rtol", "-1"), code=2,
         fragment="need --rtol >= 0"),
    Case("replay-bad-set", ("replay", "{traces}/a/trace.rrd", "--set", "nope=1"), code=2,
         fragment="unknown parameter 'nope'"),
    # --- diff --------------------------------------------------------------------------------
    Case("diff-same", ("diff", "{traces}/a/trace.rrd", "{traces}/a/trace.rrd", "--check"),
         fragment="plant/"),
    Case("diff-other-scenario", ("diff", "{traces}/a/trace.rrd", "{traces}/sine/trace.rrd"),
         code=2, fragment="different scenarios"),
    Case("diff-other-dt", ("diff", "{traces}/a/trace.rrd", "{traces}/dt/trace.rrd"), code=2,
         fragment="different time steps"),
    Case("diff-other-length", ("diff", "{traces}/a/trace.rrd", "{traces}/short/trace.rrd"),
         code=1, fragment="do not hold the same steps"),
    Case("replay-other-params-check", ("replay", "{traces}/a/trace.rrd", "--check", "--set",
                                       "kp=5000"), code=1, fragment="channels deviate"),
    Case("diff-atol-nan", ("diff", "{traces}/a/trace.rrd", "{traces}/a/trace.rrd", "--atol",
                           "nan"), code=2, fragment="need --atol >= 0"),
    Case("diff-missing", ("diff", "{traces}/a/trace.rrd", "{tmp}/none.rrd"), code=2,
         fragment="no such trace file"),
    Case("diff-garbage", ("diff", "{traces}/garbage.rrd", "{traces}/a/trace.rrd"), code=2,
         fragment="not a Rerun recording"),
    # --- bench, stability ----------------------------------------------------------------------
    Case("bench-steps-zero", ("bench", "--steps", "0", "--out", "{tmp}/b"), code=2,
         fragment="need --steps >= 1"),
    Case("bench-steps-text", ("bench", "--steps", "x", "--out", "{tmp}/b"), code=2,
         fragment="expected integer"),
    Case("bench-unknown", ("bench", "nope", "--out", "{tmp}/b"), code=2,
         fragment="unknown scenario 'nope'"),
    Case("stability-unwritable", ("stability", "--out", "/proc/nope"), code=2,
         fragment="cannot write to output directory"),
    Case("stability-bad-set", ("stability", "--set", "nope=1", "--out", "{tmp}/s"), code=2,
         fragment="unknown parameter 'nope'"),
    Case("stability-nan", ("stability", "--set", "H=nan", "--out", "{tmp}/s"), code=2,
         fragment="finite"),
    # --- campaign ---------------------------------------------------------------------------
    Case("campaign-unknown", ("campaign", "nope", "--samples", "1", "--out", "{tmp}/c"), code=2,
         fragment="unknown scenario 'nope'", files={"c": False}),
    Case("campaign-no-set", ("campaign", "joint.pd", "--samples", "1", "--out", "{tmp}/c"),
         code=2, fragment="has no uncertainty set", files={"c": False}),
    Case("campaign-samples-zero", (*CAMP[:2], "--samples", "0", "--out", "{tmp}/c"), code=2,
         fragment="need --samples >= 1"),
    Case("campaign-workers-zero", (*CAMP, "--workers", "0", "--out", "{tmp}/c"), code=2,
         fragment="need --workers >= 1"),
    Case("campaign-seed-negative", (*CAMP, "--seed", "-1", "--out", "{tmp}/c"), code=2,
         fragment="need --seed >= 0"),
    Case("campaign-duration-nan", (*CAMP, "--duration", "nan", "--out", "{tmp}/c"), code=2,
         fragment="need --duration > 0"),
    Case("campaign-compile-error", (*CAMP, "--set", "J=1e-300", "--out", "{tmp}/c"), code=2,
         fragment="MuJoCo cannot compile vts.hyst_grav with J=1e-300", files={"c": False}),
    Case("campaign-step-limit", (*CAMP, "--set", "dt=1e-300", "--out", "{tmp}/c"), code=2,
         fragment="more than the limit", files={"c": False}),
    Case("campaign-address-local", (*CAMP, "--address", "x:1", "--out", "{tmp}/c"), code=2,
         fragment="--address needs --backend ray"),
    Case("campaign-corrupt-log", (*CAMP, "--out", "{tmp}/c"), code=2,
         fragment="results.jsonl line 2 is not a result row", setup=_corrupt_log),
    Case("campaign-corrupt-meta", (*CAMP, "--out", "{tmp}/c"), code=2,
         fragment="campaign.json is not a campaign description", setup=_corrupt_meta),
    Case("campaign-other-overrides", (*CAMP, "--set", "kp=5000", "--out", "{tmp}/c"), code=2,
         fragment="holds a different campaign (overrides: {} there, {'kp': '5000'} now)",
         setup=lambda tmp: _campaign_dir(tmp), files={"c/results.jsonl": "empty"}),
    # --- library API ------------------------------------------------------------------------
    Case("api-callbacks-out-of-order", call=_callbacks_out_of_order,
         fragment="passive=None warning=None"),
    Case("api-run-twice", call=_run_twice, fragment="boundary recorded once"),
    Case("api-run-twice-compiled", call=_run_twice_compiled, fragment="boundary recorded once"),
    Case("api-non-finite-internals-diverge", call=_nan_internals, code=1,
         fragment="non-finite value in controller/internals/e at t=0.1 s (step 1)"),
    Case("api-contacts-dropped", call=_counted_warning("mjWARN_CONTACTFULL"), code=1,
         fragment="contacts were dropped"),
    Case("api-constraints-dropped", call=_counted_warning("mjWARN_CNSTRFULL"), code=1,
         fragment="constraints were dropped"),
    Case("api-singular-inertia", call=_counted_warning("mjWARN_INERTIA"), code=1,
         fragment="too close to singular"),
    Case("api-bad-qacc", call=_counted_warning("mjWARN_BADQACC"), code=1,
         fragment="simulation diverged"),
    Case("api-plant-flags-documented", call=_plant_flags, fragment="given=True copy=False"),
    Case("api-overflowing-hysteresis", call=_overflowing_hysteresis, code=2,
         fragment="derived corners/intercepts overflow"),
    Case("api-evaluate-dropped-commands", call=_evaluate({"kp": "1e11"}),
         fragment="failed: MuJoCo zeroed every control"),
    Case("api-evaluate-ok", call=_evaluate({}), fragment="ok: None"),
    Case("api-run-into-existing", call=_run_into_existing, code=2,
         fragment="already holds files (run.json)"),
    Case("api-campaign-busy", call=_campaign_api_busy, code=2,
         fragment="in use by another flexbed process"),
]


@pytest.fixture(scope="module")
def traces(tmp_path_factory) -> Path:
    """Recordings to replay and diff: a, a shorter one, another scenario, another dt."""
    root = tmp_path_factory.mktemp("traces")
    for name, argv in (
        ("a", ["joint.pd", "--duration", "0.01"]),
        ("short", ["joint.pd", "--duration", "0.005"]),
        ("sine", ["joint.sine", "--duration", "0.01"]),
        ("dt", ["joint.pd", "--duration", "0.01", "--set", "dt=5e-5"]),
    ):
        assert main(["run", *argv, "--out", str(root / name)]) == 0
    (root / "garbage.rrd").write_text("not a recording\n")
    return root


def test_the_table_has_at_least_60_cases_over_every_command():
    assert len(CASES) >= 60 and len({c.id for c in CASES}) == len(CASES)
    commands = {c.argv[0] for c in CASES if c.argv}
    assert {"list", "params", "run", "replay", "diff", "bench", "stability", "campaign"} <= commands


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_case(case: Case, tmp_path: Path, traces: Path, capsys) -> None:
    if case.setup is not None:
        case.setup(tmp_path)
    capsys.readouterr()
    if case.argv is not None:
        argv = [a.format(tmp=tmp_path, traces=traces) for a in case.argv]
        code = main(argv)
        out, err = capsys.readouterr()
        if code == 0:
            assert err == "", err
            text = out
        else:
            lines = err.splitlines()
            assert len(lines) == 1 and lines[0].startswith("flexbed: "), err
            text = err
    else:
        try:
            text = str(case.call(tmp_path))
            code = 0
        except Exception as exc:
            code, text = exit_status(exc), str(exc)
            assert "\n" not in text
    assert code == case.code, text
    assert case.fragment in text, text
    for rel, expected in case.files.items():
        path = tmp_path / rel
        if expected is True or expected is False:
            assert path.exists() is expected, rel
        elif expected == "empty":  # there, and nothing was added to it
            assert path.read_text() == "", rel
        else:
            info = json.loads(path.read_text())
            assert info["status"] == expected, info.get("error")
            if expected != "ok":
                assert info["stopped_at_step"] >= 0 and "error" in info
                assert info["steps_done"] == info["stopped_at_step"]
            assert np.isfinite(info["dt"])
