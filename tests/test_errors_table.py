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


def _actuators(text: str) -> Callable[[Path], None]:
    """A robot's per-joint actuators file ``{tmp}/act.toml``."""

    def setup(tmp: Path) -> None:
        (tmp / "act.toml").write_text(text)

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
    (out / "results.jsonl").write_text(_ROW + '\n{"sample": 1, broken\n')


_ROW = json.dumps({"sample": 0, "kind": "corner", "name": "nominal", "seed": 0, "overrides": {},
                   "status": "ok", "error": None, "metrics": {"q_final": 0.1}, "wall_s": 0.1})


def _bad_status_log(tmp: Path) -> None:
    out = _campaign_dir(tmp)
    (out / "results.jsonl").write_text(_ROW.replace('"status": "ok"', '"status": 5') + "\n")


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
    return run_scenario("joint.pd", {}, out=tmp / "r", duration=0.01)


def _campaign_api_busy(tmp: Path) -> object:
    from flexbed.studies.campaign import CampaignSpec, run_campaign
    from flexbed.traces.rundir import lock

    (tmp / "c").mkdir()
    held = lock(tmp / "c", "test")  # another open file description: flock conflicts
    try:
        return run_campaign(CampaignSpec("vts.hyst_grav", 1, duration=0.01), tmp / "c")
    finally:
        held.release()


# ----------------------------------------------------------------------------- round 2 set-ups
def _cut_footer(tmp: Path, traces: Path | None = None) -> None:
    """A copy of a finished trace without its last 12 bytes (the Rerun footer): what a trace
    still being written, or a copy of one, looks like to a reader."""
    src = (traces or TRACES[0]) / "a" / "trace.rrd"
    (tmp / "cut.rrd").write_bytes(src.read_bytes()[:-12])


def _diverged_trace(tmp: Path) -> None:
    args = ["run", "joint.pd", *DIVERGE, "--out", str(tmp / "d")]
    assert main(args) == 1


def _corrupt_metadata(text: str) -> Callable[[Path], None]:
    def setup(tmp: Path) -> None:
        import rerun as rr

        rec = rr.RecordingStream("flexbed")
        rec.save(str(tmp / "meta.rrd"))
        rec.log("run/metadata", rr.TextDocument(text), static=True)
        rec.flush()
        rec.disconnect()

    return setup


def _identify_data(scale: float = 1.0, text_column: bool = False) -> Callable[[Path], None]:
    def setup(tmp: Path) -> None:
        t = np.linspace(0.0, 2.0, 401)
        x = 0.01 * np.sin(2 * np.pi * t) * scale
        tau = 1e4 * x + 5.0 * np.gradient(x, t)
        if text_column:  # a file format that keeps a column of strings
            np.savez(tmp / "data.npz", t=t, x=x, tau=tau, label=np.array(["abc"] * len(t)))
            return
        rows = ["t,x,tau"] + [
            f"{float(a)!r},{float(b)!r},{float(c)!r}" for a, b, c in zip(t, x, tau, strict=True)
        ]
        (tmp / "data.csv").write_text("\n".join(rows) + "\n")

    return setup


def _identified(tmp: Path) -> None:
    _identify_data()(tmp)
    argv = [a.replace("{tmp}", str(tmp)) for a in IDENT]
    assert main([*argv, "--out", str(tmp / "id")]) == 0


def _stability_done(tmp: Path) -> None:
    assert main(["stability", *STAB, "--out", str(tmp / "s")]) == 0


def _foreign_dir(name: str) -> Callable[[Path], None]:
    def setup(tmp: Path) -> None:
        (tmp / name).mkdir()
        (tmp / name / "notes.txt").write_text("mine")

    return setup


def _sweep_done(tmp: Path) -> None:
    assert main([*SWEEP, "--out", str(tmp / "w")]) == 0


def _api(call: Callable[[], object]) -> Callable[[Path], object]:
    return lambda tmp: call()


def _api_run(*args, **kwargs) -> Callable[[Path], object]:
    def call(tmp: Path) -> object:
        import flexbed

        r = flexbed.run(*args, **kwargs)
        return f"{r.status}: {r.error}"

    return call


def _api_run_out(*args, **kwargs) -> Callable[[Path], object]:
    def call(tmp: Path) -> object:
        import flexbed

        r = flexbed.run(*args, out=tmp / "r", **kwargs)
        return f"{r.status}: {r.error}"

    return call


def _gym_nan(tmp: Path) -> object:
    import gymnasium as gym

    import flexbed.gym_env  # noqa: F401 (registers the envs)

    env = gym.make("flexbed/joint.pd")
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(np.array([np.nan]))
    env.close()
    return f"terminated={terminated}: {info.get('error')}"


def _regression_rtol_nan(tmp: Path) -> object:
    from types import SimpleNamespace

    from flexbed.pytest_plugin import FlexbedRegression

    result = SimpleNamespace(ok=True, time=np.arange(2.0), signals={}, metrics={})
    return FlexbedRegression(None).check(result, rtol=float("nan"))


def _empty_check(tmp: Path) -> object:
    from flexbed.traces.replay import require_checked

    require_checked([], None)
    return "passed"


IDENT = ("identify", "{tmp}/data.csv", "--law", "linear", "--input", "x", "--output", "tau")
SWEEP = ("sweep", "joint.pd", "--grid", "kp=5000,10000", "--duration", "0.01", "--workers", "1")
STAB = ("--set", "points_per_decade=50", "--set", "n_sweep=3")  # a coarse grid: seconds
PLUG = ("run", "joint.pd", "--duration", "0.01", "--out", "{tmp}/r", "--controller")
TRACES: list[Path] = []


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
    # === round 2 (docs/errors.md clauses 6-10) ===============================================
    # --- an incomplete or empty recording never passes a check -------------------------------
    Case("replay-check-no-footer", ("replay", "{tmp}/cut.rrd", "--check"), code=1,
         fragment="no Rerun footer", setup=_cut_footer),
    Case("replay-no-footer-note", ("replay", "{tmp}/cut.rrd"), fragment="note: {tmp}/cut.rrd has "
         "no Rerun footer", setup=_cut_footer),
    Case("diff-check-no-footer", ("diff", "{tmp}/cut.rrd", "{tmp}/cut.rrd", "--check"), code=1,
         fragment="incomplete recording cannot pass a check", setup=_cut_footer),
    Case("diff-check-stopped-early", ("diff", "{tmp}/d/trace.rrd", "{tmp}/d/trace.rrd",
                                      "--check"), code=1, fragment="the run stopped early",
         setup=_diverged_trace),
    Case("check-of-zero-channels", call=_empty_check, code=1, fragment="0 channels"),
    # --- a plug-in cannot choose flexbed's exit status ---------------------------------------
    Case("plugin-exit-in-factory", (*PLUG, "plugin_faults:exit_in_factory"), code=2,
         fragment="the factory called sys.exit(0)", files={"r": False}),
    Case("plugin-exit0-mid-run", (*PLUG, "plugin_faults:exit0_mid_run"), code=1,
         fragment="called sys.exit(0)", files={"r/run.json": "failed", "r/metrics.json": False}),
    Case("plugin-exit3-mid-run", (*PLUG, "plugin_faults:exit3_mid_run"), code=1,
         fragment="called sys.exit(3)", files={"r/run.json": "failed"}),
    Case("api-plugin-exit-in-memory", call=_api_run("joint.pd", duration=0.01,
                                                    controller="plugin_faults:exit0_mid_run"),
         fragment="failed: code run by flexbed (a controller plug-in or a callback) called "
         "sys.exit(0)"),
    Case("plugin-string-command", (*PLUG, "plugin_faults:string_command"), code=2,
         fragment="the command is str 'full throttle', not numbers", files={"r": False}),
    Case("plugin-none-mid-run", (*PLUG, "plugin_faults:none_mid_run"), code=1,
         fragment="NoneType", files={"r/run.json": "failed"}),
    # --- physically meaningless parameters are refused before any file -------------------------
    Case("inertia-ratio-huge-H", ("run", "joint.pd", "--set", "H=1e308", *RUN), code=2,
         fragment="the inertias differ by a factor", files={"r": False}),
    Case("inertia-ratio-1e12", ("run", "joint.pd", "--set", "H=1e12", *RUN), code=2,
         fragment="more than the 1e+12 MuJoCo resolves", files={"r": False}),
    Case("inertia-ratio-overwrite-keeps-earlier-run", ("run", "joint.pd", "--set", "H=1e308",
                                                       *RUN, "--overwrite"), code=2,
         fragment="inertias differ", setup=_prior_run("joint.pd"),
         files={"r/run.json": "ok", "r/metrics.json": True}),
    Case("delay-longer-than-run", ("run", "joint.pd", "--set", "delay=1000000000000", *RUN),
         code=2, fragment="need delay <= the run's 100 steps", files={"r": False}),
    Case("delay-overwrite-keeps-earlier-run", ("run", "joint.pd", "--set", "delay=1000000000000",
                                               *RUN, "--overwrite"), code=2,
         fragment="need delay", setup=_prior_run("joint.pd"), files={"r/run.json": "ok"}),
    # a rate limit of 1e-308 N·m/s holds the command at 0: a valid run (its loop plots once
    # overflowed on subnormal tick steps; a late failure is injected in test_errors_faults)
    Case("tiny-rate-limit-runs", ("run", "joint.pd", "--set", "u_rate=1e-308", *RUN),
         files={"r/run.json": "ok", "r/metrics.json": True, "r/trace.rrd": True}),
    # --- every stated limit is an upper bound that holds ------------------------------------
    Case("trace-limit-bound", ("run", "joint.pd", "--duration", "0.5", "--max-trace-mb", "3",
                               "--out", "{tmp}/r"), code=2, fragment="could reach",
         files={"r": False}),
    Case("trace-limit-huge", ("run", "joint.pd", "--max-trace-mb", "1e308", *RUN),
         files={"r/run.json": "ok"}),
    Case("bench-steps-too-many", ("bench", "joint.pd", "--steps", "100000000", "--out", "{tmp}/b"),
         code=2, fragment="lower --steps", files={"b": False}),
    Case("bench-campaign-negative", ("bench", "--campaign", "-5", "--out", "{tmp}/b"), code=2,
         fragment="need --campaign >= 1", files={"b": False}),
    # --- a duration that is not a whole number of steps is rounded with a note ------------------
    Case("duration-rounded-note", ("run", "joint.pd", "--duration", "0.00026", "--out", "{tmp}/r"),
         fragment="note: --duration 0.00026 s is not a whole number of dt = 0.0001 s steps; "
         "simulated 3 steps = 0.0003 s", files={"r/run.json": "ok"}),
    Case("duration-below-one-step-note", ("run", "joint.pd", "--duration", "0.00004", "--out",
                                          "{tmp}/r"), fragment="simulated 1 step = 0.0001 s"),
    Case("duration-whole-no-note", ("run", "joint.pd", *RUN), fragment="wrote"),
    Case("sweep-duration-rounded-note", (*SWEEP[:5], "0.00026", *SWEEP[6:], "--out", "{tmp}/w"),
         fragment="note: --duration 0.00026 s is not a whole number of dt = 0.0001 s steps"),
    Case("api-duration-rounded-note", call=lambda tmp: __import__("flexbed").run(
        "joint.pd", duration=0.00026).note, fragment="simulated 3 steps = 0.0003 s"),
    # --- campaign, sweep, identify and stability follow the run-directory rule -----------------
    Case("campaign-into-foreign-dir", (*CAMP, "--out", "{tmp}/c"), code=2,
         fragment="already holds files (notes.txt)", setup=_foreign_dir("c"),
         files={"c/notes.txt": True, "c/campaign.json": False}),
    Case("campaign-overwrite-foreign", (*CAMP, "--out", "{tmp}/c", "--overwrite"), code=2,
         fragment="not a flexbed campaign's (notes.txt)", setup=_foreign_dir("c"),
         files={"c/notes.txt": True}),
    Case("campaign-overwrite-other-campaign", (*CAMP, "--set", "kp=5000", "--out", "{tmp}/c",
                                               "--overwrite"), fragment="success",
         setup=lambda tmp: _campaign_dir(tmp), files={"c/summary.json": True}),
    Case("campaign-work-limit-advice", (*CAMP, "--set", "dt=1e-9", "--duration", "100", "--out",
                                        "{tmp}/c"), code=2, fragment="(--set dt=...)",
         files={"c": False}),
    Case("sweep-into-earlier-sweep", (*SWEEP[:3], "kp=1,3", *SWEEP[4:], "--out", "{tmp}/w"),
         code=2, fragment="holds a different campaign", setup=_sweep_done),
    Case("sweep-overwrite", (*SWEEP[:3], "kp=1,3", *SWEEP[4:], "--out", "{tmp}/w",
                             "--overwrite"), fragment="2 ok", setup=_sweep_done),
    Case("sweep-into-foreign-dir", (*SWEEP, "--out", "{tmp}/w"), code=2,
         fragment="already holds files (notes.txt)", setup=_foreign_dir("w")),
    Case("sweep-duplicate-grid-value", (*SWEEP[:3], "kp=1,1.0", *SWEEP[4:], "--out", "{tmp}/w"),
         code=2, fragment="1 and 1.0 are both 1.0", files={"w": False}),
    Case("sweep-unknown-metric-first", (*SWEEP, "--metrics", "nosuch", "--out", "{tmp}/w"), code=2,
         fragment="unknown metric(s) nosuch for joint.pd; it has:", files={"w": False}),
    Case("identify-twice", (*IDENT, "--out", "{tmp}/id"), code=2, fragment="already holds files",
         setup=_identified, files={"id/identified.json": True}),
    Case("identify-overwrite", (*IDENT, "--out", "{tmp}/id", "--overwrite"),
         fragment="identified linear", setup=_identified),
    Case("identify-into-foreign-dir", (*IDENT, "--out", "{tmp}/id"), code=2,
         fragment="already holds files (notes.txt)",
         setup=lambda tmp: (_identify_data()(tmp), _foreign_dir("id")(tmp))),
    Case("stability-twice", ("stability", *STAB, "--out", "{tmp}/s"), code=2,
         fragment="already holds files", setup=_stability_done),
    Case("stability-overwrite", ("stability", *STAB, "--out", "{tmp}/s", "--overwrite"),
         fragment="wrote", setup=_stability_done),
    # --- user errors that were raw exceptions ---------------------------------------------------
    Case("stability-tiny-L", ("stability", *STAB, "--set", "L=1e-308", "--out", "{tmp}/s"), code=2,
         fragment="n_sweep=3, L=1e-308 (OverflowError", files={"s": False}),
    Case("identify-tiny-data", (*IDENT, "--out", "{tmp}/id"), code=2,
         fragment="has magnitude 3.33e-301", setup=_identify_data(scale=3.33e-299),
         files={"id": False}),
    Case("identify-huge-data", (*IDENT, "--out", "{tmp}/id"), code=2,
         fragment="rescale the data", setup=_identify_data(scale=1e300), files={"id": False}),
    Case("identify-string-column", ("identify", "{tmp}/data.npz", "--law", "linear", "--input",
                                    "label", "--output", "tau", "--out", "{tmp}/id"), code=2,
         fragment="holds values that are not numbers", setup=_identify_data(text_column=True)),
    Case("identify-delay-beyond-record", (*IDENT, "--delay", "100000", "--out", "{tmp}/id"),
         code=2, fragment="--delay 100000 is not shorter than the record (401 rows)",
         setup=_identify_data()),
    Case("identify-initial-input-inf", (*IDENT, "--delay", "1", "--initial-input", "inf",
                                        "--out", "{tmp}/id"), code=2,
         fragment="need a finite --initial-input", setup=_identify_data()),
    Case("replay-corrupt-metadata-json", ("replay", "{tmp}/meta.rrd"), code=2,
         fragment="meta.rrd has corrupt flexbed metadata", setup=_corrupt_metadata("{not json")),
    Case("replay-corrupt-metadata-list", ("replay", "{tmp}/meta.rrd"), code=2,
         fragment="meta.rrd has corrupt flexbed metadata", setup=_corrupt_metadata("[1, 2]")),
    Case("replay-corrupt-parameters", ("replay", "{tmp}/meta.rrd"), code=2,
         fragment="parameters is a str", setup=_corrupt_metadata(
             '{"scenario": "joint.pd", "parameters": "kp=1"}')),
    Case("campaign-bad-status-row", (*CAMP, "--out", "{tmp}/c"), code=2,
         fragment='results.jsonl line 1 is not a result row ("status" is 5, not str)',
         setup=_bad_status_log),
    Case("connect-not-a-url", ("run", "joint.pd", "--connect", "notaurl", *RUN), code=2,
         fragment="bad --connect 'notaurl'", files={"r": False}),
    # --- API ----------------------------------------------------------------------------------
    Case("api-overrides-as-text", call=_api_run("joint.pd", "H=0.5"), code=2,
         fragment="overrides must be a mapping of parameter names to values (e.g. {'H': ...})"),
    Case("api-seed-text", call=_api_run("joint.pd", seed="abc"), code=2,
         fragment="need an integer seed >= 0 (a numpy seed), got 'abc' of type str"),
    Case("api-seed-float", call=_api_run("joint.pd", seed=1.5), code=2,
         fragment="got 1.5 of type float"),
    Case("api-seed-float-out", call=_api_run_out("joint.pd", seed=1.5), code=2,
         fragment="got 1.5 of type float", files={"r": False}),
    Case("api-duration-nan", call=_api_run("joint.pd", duration=float("nan")), code=2,
         fragment="need a duration > 0"),
    Case("gym-step-nan-terminates", call=_gym_nan,
         fragment="terminated=True: the action [nan] is not finite: MuJoCo would zero every "
         "control (mjWARN_BADCTRL)"),
    Case("pytest-plugin-rtol-nan", call=_regression_rtol_nan, code=2,
         fragment="need a finite rtol >= 0, got nan"),
    # --- a robot joint's electric drive (actuator = FILE, electrics) -------------------------
    *(
        Case(f"robot-electrics-{key}", ("run", "robot.posture", "--set",
                                        "actuators={tmp}/act.toml", *RUN), code=2,
             fragment=fragment, setup=_actuators(text), files={"r": False})
        for key, text, fragment in (
            ("not-bool", '[joint.shoulder]\nactuator = "tree_orange_80"\nelectrics = "yes"\n',
             "electrics = 'yes'; give true or false"),
            ("no-file", "[joint.shoulder]\nelectrics = true\n",
             "electrics = true needs an actuator file"),
            ("motor-override", '[joint.shoulder]\nactuator = "tree_orange_80"\ngear_ratio = 50\n',
             "gear_ratio = 50.0 differs from the actuator file's 80"),
        )
    ),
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
    TRACES[:] = [root]
    return root


def test_the_table_has_at_least_60_cases_over_every_command():
    assert len(CASES) >= 60 and len({c.id for c in CASES}) == len(CASES)
    commands = {c.argv[0] for c in CASES if c.argv}
    assert {"list", "params", "run", "replay", "diff", "bench", "stability", "campaign",
            "identify", "sweep"} <= commands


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
    assert case.fragment.replace("{tmp}", str(tmp_path)) in text, text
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
