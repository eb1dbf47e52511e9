"""``flexbed bench``: per-step cost of each paper scenario as ratios to a bare MuJoCo loop.

For every scenario, measured side by side in one process (best of ``repeats``, interleaved,
so machine load affects all variants alike):

* ``bare``: a Python loop of ``mj_step`` on the same model, integrator and time step, with the
  compliant joint replaced by MuJoCo's native linear spring–damper (no callback, no control),
  as it runs by default — with the profiling clock the Python bindings install — and ``bare†``,
  the same loop with that clock off, as flexbed's runs have it
  (:func:`flexbed.sim.callbacks.profiling_timers_off`); ratios are given to both;
* ``python``: the closed loop with the Python backend (callback + controller + recording);
* ``hybrid``: the Python loop and controller with the compiled plant callbacks
  (``backend=hybrid``, what a plug-in Python controller gets);
* ``compiled``: the same with ``backend=compiled`` (every part's kernel compiled);
* the split of the Python loop: physics (``bare``), callback (``mj_step`` with the Python
  callback minus ``bare``), controller (its ``step`` over the recorded sensor stream), and
  logging (the loop with a recorder minus the loop without) and the Rerun file writing
  (``send_columns`` of every chunk into an ``.rrd``, per step);
* for the VTS scenarios without hysteresis, the wall time of the whole scenario against a
  scipy ``solve_ivp`` (DOP853) integration of the same closed-loop equations at an accuracy
  comparable to the testbed's (rtol 1e-8).

With ``--campaign N`` it also times whole ``flexbed campaign`` processes (``backend=auto`` and
``backend=python``, one after the other) against the campaign's physics floor (runs × steps ×
bare† ÷ workers), and with ``--fresh`` whole ``flexbed run`` processes (a
compiled run after a first one has filled the kernel cache, against a Python run).

Timings are wall-clock on a shared machine: read the ratios, not the microseconds.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path
from typing import Any

import mujoco

from flexbed import scenarios
from flexbed.studies.bench_timing import bare_model, best_of, time_bare, time_loop
from flexbed.traces.golden import paper_scenarios
from hysteresis.kernels import cubic_inverse

__all__ = ["bench_params", "bench_scenario", "run_bench", "summary", "unmet_targets"]


def _time_callback(name: str, params, n: int) -> float:
    setup = scenarios.get(name).build(params, 0)
    m, d = setup.plant.model, setup.plant.data
    with setup.plant.callback_installed():
        mujoco.mj_forward(m, d)
        t0 = time.perf_counter()
        for _ in range(n):
            mujoco.mj_step(m, d)
        return (time.perf_counter() - t0) / n


def _recorded(name: str, params, n: int):
    """A scenario's setup and the recorder of its first ``n`` steps (Python backend)."""
    setup = scenarios.get(name).build(params, 0)
    rec = setup.loop.new_recorder()
    with setup.loop.callback_installed():
        setup.loop.start()
        setup.loop.run(n, rec)
    return setup, rec


def _time_controller(name: str, params, n: int) -> float:
    setup, rec = _recorded(name, params, n)
    loop = setup.loop
    traj = rec.trajectory()
    names = traj.groups["plant/sensors"]
    cols = [names.index(s) for s in loop.controller.sensors]
    ys = traj.values["plant/sensors"][:, cols]
    ctl = loop.controller
    state = ctl.initial_state(ys[0])
    t0 = time.perf_counter()
    for i in range(len(ys)):
        _, state, _ = ctl.step(traj.time[i], ys[i], state)
    return (time.perf_counter() - t0) / len(ys)


def _time_rerun(name: str, params, n: int):
    """The cost of streaming a recorded run into an .rrd file: the whole, and its fixed part
    per file (:func:`flexbed.traces.rrd_cost.trace_write_cost`)."""
    from flexbed.traces.rrd_cost import trace_write_cost

    setup, rec = _recorded(name, params, n)
    return trace_write_cost(list(rec._done), rec.all_groups, {"scenario": name},
                            model=setup.plant.model, loops=setup.loops)  # fmt: skip


def _scipy_vts(params) -> tuple[float, float]:
    """Wall time of solve_ivp on the VTS closed loop without hysteresis, and its final q."""
    from scipy.integrate import solve_ivp

    J, H, B, D, k, p, g, L = (params.J, params.H, params.B, params.D, params.k, params.p,
                              params.g, params.L)  # fmt: skip
    u_ff = g if params.gravity_ff else 0.0
    fb = params.torsion_feedback

    def h_inv(r):
        return cubic_inverse(k, p, r)

    def rhs(t, y):
        th, thd, q, qd, r = y
        x, xd = th - q, thd - qd
        tau = k * x + p * x**3 + D * xd
        x_fb = {"none": 0.0, "vts": h_inv(r), "encoder": x}[fb]
        u = u_ff + params.kp * (-th + x_fb) - params.kd * thd
        return [thd, (u - tau - B * thd) / J, qd, (tau - g) / H, L * (tau - r)]

    y0 = [params.theta0, 0.0, params.theta0, 0.0, 0.0]
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, params.duration), y0, method="DOP853", rtol=1e-8, atol=1e-10)
    return time.perf_counter() - t0, float(sol.y[2, -1])


def bench_params(name: str, steps: int):
    """The scenario's default parameters, lengthened to ``steps`` steps if its duration is
    shorter (every variant then times exactly ``steps`` steps); :class:`WorkLimitError` if
    the recorded variants would hold more than the trace limit in memory."""
    from flexbed.limits import check_work

    scenario = scenarios.get(name)
    params = scenario.defaults
    if steps * params.dt > params.duration:
        params = dataclasses.replace(params, duration=steps * params.dt)
    width = sum(len(v) for v in scenario.build(params, 0).loop.channel_groups().values()) + 2
    try:
        check_work(steps * params.dt, params.dt, width)
    except Exception as exc:
        raise type(exc)(
            f"bench {name} --steps {steps}: {str(exc).split(': shorten')[0]}; lower --steps"
        ) from None
    return params


def bench_scenario(name: str, steps: int = 20_000, repeats: int = 3) -> dict[str, Any]:
    scenario = scenarios.get(name)
    params = bench_params(name, steps)
    n = steps
    setup = scenario.build(params, 0)
    bare = bare_model(setup)
    from flexbed.sim.backends import UnsupportedBackendError, select_loop

    ok = {}
    for backend in ("hybrid", "compiled"):
        try:
            select_loop(setup.loop, backend)
            time_loop(name, dataclasses.replace(params), 10, backend, True)  # JIT warm-up
            ok[backend] = True
        except UnsupportedBackendError:
            ok[backend] = False
    variants = ("bare", "bare_off", "python", "python_norec", "cb", "hybrid", "compiled",
                "compiled_nolaws")  # fmt: skip
    rows: dict[str, list[float]] = {k: [] for k in variants}
    for _ in range(repeats):
        rows["bare"].append(time_bare(bare, n))
        rows["bare_off"].append(time_bare(bare, n, clock=False))
        rows["python"].append(time_loop(name, params, n, "python", True))
        rows["python_norec"].append(time_loop(name, params, n, "python", False))
        rows["cb"].append(_time_callback(name, params, n))
        for backend in ("hybrid", "compiled"):
            if ok[backend]:
                rows[backend].append(time_loop(name, params, n, backend, True))
        if ok["compiled"]:
            rows["compiled_nolaws"].append(time_loop(name, params, n, "compiled", True, False))
    best = {k: min(v) if v else None for k, v in rows.items()}
    ctl = best_of(lambda: _time_controller(name, params, min(n, 5000)), repeats)
    rerun = min((_time_rerun(name, params, n) for _ in range(repeats)), key=lambda c: c.total_s)
    rerun_cost = rerun.mean_s
    bare, bare_off = best["bare"], best["bare_off"]

    def ratios(key: str) -> dict[str, float | None]:
        v = best[key]
        return {f"{key}_us": v * 1e6 if v else None, f"{key}_ratio": v / bare if v else None,
                f"{key}_ratio_clock_off": v / bare_off if v else None}  # fmt: skip

    out: dict[str, Any] = {
        "scenario": name,
        "steps": n,
        "integrator": params.integrator,
        "dt": params.dt,
        "bare_us": bare * 1e6,
        "bare_clock_off_us": bare_off * 1e6,
        **ratios("python"),
        **ratios("hybrid"),
        **ratios("compiled"),
        "split_us": {
            "physics": bare_off * 1e6,
            "callback": max(best["cb"] - bare_off, 0.0) * 1e6,
            "controller": ctl * 1e6,
            "logging": max(best["python"] - best["python_norec"], 0.0) * 1e6,
            "rerun_file": rerun_cost * 1e6,
            "rerun_file_per_step": rerun.per_step_s * 1e6,  # of the best whole write
            "rerun_file_fixed_ms": rerun.fixed_s * 1e3,
        },
    }
    if best["compiled"] and best["compiled_nolaws"]:  # the compiled loop, split
        out["split_us"]["compiled_loop"] = best["compiled_nolaws"] * 1e6
        out["split_us"]["compiled_laws"] = max(best["compiled"] - best["compiled_nolaws"], 0) * 1e6
    if name.startswith("vts.nohyst"):
        params = scenario.defaults  # the whole scenario, as written
        wall_scipy, q_scipy = min(_scipy_vts(params) for _ in range(repeats))
        full = round(params.duration / params.dt)
        out["scenario_wall_s"] = {
            "scipy_dop853": wall_scipy,
            "python": best["python"] * full,
            "compiled": best["compiled"] * full if best["compiled"] else None,
            "q_final_scipy": q_scipy,
        }
    return out


def _wall(cmd: list[str]) -> float:
    import subprocess
    import sys

    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "flexbed.cli", *cmd], check=True, capture_output=True)
    return time.perf_counter() - t0


def campaign_floor_step(name: str, steps: int = 20_000, repeats: int = 3) -> float:
    """bare† per step of ``name``'s model [s] (the physics floor's unit; best of ``repeats``)."""
    scenario = scenarios.get(name)
    bare = bare_model(scenario.build(scenario.defaults, 0))
    return best_of(lambda: time_bare(bare, steps, clock=False), repeats)


def bench_campaign(out_dir: Path, name: str, samples: int, workers: int = 2) -> dict[str, Any]:
    """Whole-process wall time of ``flexbed campaign`` with ``backend=auto`` and ``python``,
    against the **physics floor**: runs × steps a run × bare† per step ÷ workers (bare† of the
    scenario's model measured before, between and after the two campaigns; the best of those).

    Also times the report of the auto campaign in this process (``report_s``: the figures and
    ``report.md`` of its rows, matplotlib's import included)."""
    import shutil

    from flexbed.studies.campaign_plan import CampaignSpec

    scenario = scenarios.get(name)
    runs = len(CampaignSpec(name, samples).plan())  # the corners run too
    steps = round(scenario.defaults.duration / scenario.defaults.dt)
    bare = [campaign_floor_step(name)]
    times: dict[str, float] = {}
    for backend in ("auto", "python"):  # one after the other, in the same bench run
        out = out_dir / f"campaign-{backend}"
        shutil.rmtree(out, ignore_errors=True)
        times[backend] = _wall([
            "campaign", name, "--samples", str(samples), "--workers", str(workers),
            "--set", f"backend={backend}", "--out", str(out),
        ])  # fmt: skip
        bare.append(campaign_floor_step(name))
    same = (out_dir / "campaign-auto" / "results.csv").read_text() == (
        out_dir / "campaign-python" / "results.csv"
    ).read_text()
    floor = runs * steps * min(bare) / workers
    return {"scenario": name, "samples": samples, "runs": runs, "steps_per_run": steps,
            "workers": workers, "auto_s": times["auto"], "python_s": times["python"],
            "ratio": times["auto"] / times["python"],
            "python_over_auto": times["python"] / times["auto"],
            "bare_clock_off_us": min(bare) * 1e6, "floor_s": floor,
            "auto_over_floor": times["auto"] / floor,
            "report_s": _report_time(out_dir / "campaign-auto", name, samples),
            "tables_equal": same}  # fmt: skip


def _report_time(out: Path, name: str, samples: int) -> float:
    """Wall time of writing a finished campaign's report again (into a scratch directory)."""
    import tempfile

    from flexbed.studies.campaign import rerun_command, success_criterion, summarize
    from flexbed.studies.campaign_log import _read_log
    from flexbed.studies.campaign_plan import CampaignSpec
    from flexbed.studies.campaign_report import write_report
    from flexbed.studies.campaign_table import _scored

    spec = CampaignSpec(name, samples)
    done = _read_log(out / "results.jsonl")
    crit = success_criterion(spec.target())
    rows = [_scored(done[s.id], crit) for s in spec.plan() if s.id in done]
    counts = summarize(spec, rows, len(rows))
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        write_report(spec, rows, counts, Path(tmp), rerun_command)
        return time.perf_counter() - t0


def bench_fresh(out_dir: Path, name: str, repeats: int = 3) -> dict[str, Any]:
    """Whole-process ``flexbed run``: compiled once to fill the cache, then compiled, python
    and auto alternated ``repeats`` times (best of each), and the backend auto chose."""
    import shutil

    args = ["run", name, "--overwrite", "--out"]
    first = _wall([*args, str(out_dir / "fresh-c1"), "--set", "backend=compiled"])
    best: dict[str, float] = {}
    for _ in range(repeats):
        for b in ("compiled", "python", "auto"):
            t = _wall([*args, str(out_dir / f"fresh-{b}"), "--set", f"backend={b}"])
            best[b] = min(best.get(b, t), t)
    ran = json.loads((out_dir / "fresh-auto" / "run.json").read_text())["backend"]
    for b in ("c1", "compiled", "python", "auto"):
        shutil.rmtree(out_dir / f"fresh-{b}", ignore_errors=True)
    return {"scenario": name, "compiled_first_s": first, "compiled_s": best["compiled"],
            "python_s": best["python"], "auto_s": best["auto"], "auto_ran": ran,
            "ratio": best["compiled"] / best["python"]}  # fmt: skip


def run_bench(
    out_dir: Path,
    names: list[str] | None = None,
    steps: int = 20_000,
    campaign: int | None = None,
    fresh: bool = False,
) -> dict:
    """Benchmark ``names`` (default: every paper scenario); write ``out_dir/bench.json``."""
    import sys

    from tqdm import tqdm

    names = names or paper_scenarios()
    from flexbed.studies.bench_robot import ROBOT_BENCHES  # robot.posture: on pusher

    timed = [n for n in names if n not in ROBOT_BENCHES]
    for n in timed:  # every --steps is checked before anything is timed
        bench_params(n, steps)
    results = []
    with tqdm(timed, unit="scenario", leave=False, disable=not sys.stderr.isatty()) as bar:
        for n in bar:
            bar.set_description(n)
            results.append(bench_scenario(n, steps))
    out_dir.mkdir(parents=True, exist_ok=True)
    report: dict[str, Any] = {
        "results": results, "note": "ratios to a bare mj_step loop measured in the same run"
    }
    report["robot"] = [ROBOT_BENCHES[n](steps) for n in names if n in ROBOT_BENCHES]
    if campaign:
        report["campaign"] = bench_campaign(out_dir, "smc.fig3", campaign)
    if fresh:
        report["fresh"] = [bench_fresh(out_dir, n) for n in ("smc.fig3", "vts.hyst_grav")]
    report["summary"] = summary(report)
    (out_dir / "bench.json").write_text(json.dumps(report, indent=2) + "\n")
    return report


#: The per-step targets ``flexbed bench`` checks (docs/performance.md): backend -> at most ×bare.
TARGETS = {"compiled": 1.10, "hybrid": 3.0}
#: Writing the trace (``rrd``) costs at most this many bare† steps a step.
RRD_TARGET = 1.0
#: The ``--campaign`` targets: its wall time at most this many physics floors, and at least
#: this many times faster than the same campaign with ``backend=python``.
CAMPAIGN_FLOOR_TARGET, CAMPAIGN_SPEEDUP_TARGET = 1.5, 8.0


def summary(report: dict) -> dict[str, Any]:
    """The three ratios of the targets, from one report: the campaign's wall time ÷ its
    physics floor and python ÷ auto (with ``--campaign``), and per scenario ``rrd`` ÷ bare† and
    compiled ÷ bare† (each with its target and whether it is met)."""
    out: dict[str, Any] = {}
    if "campaign" in report:
        c = report["campaign"]
        out["campaign_over_floor"] = _verdict(c["auto_over_floor"], CAMPAIGN_FLOOR_TARGET, "≤")
        out["campaign_python_over_auto"] = _verdict(
            c["python_over_auto"], CAMPAIGN_SPEEDUP_TARGET, "≥"
        )
        out["campaign_tables_equal"] = c["tables_equal"]
    out["rrd_over_bare_clock_off"] = {
        r["scenario"]: _verdict(r["split_us"]["rerun_file"] / r["bare_clock_off_us"], RRD_TARGET)
        for r in report["results"] if "split_us" in r  # a row without the split has no rrd
    }  # fmt: skip
    out["compiled_over_bare_clock_off"] = {
        r["scenario"]: _verdict(r["compiled_ratio_clock_off"], TARGETS["compiled"])
        for r in report["results"] if r.get("compiled_ratio_clock_off") is not None
    }  # fmt: skip
    return out


def _verdict(value: float, target: float, sense: str = "≤") -> dict[str, Any]:
    met = value <= target if sense == "≤" else value >= target
    return {"value": value, "target": f"{sense} {target:g}", "met": bool(met)}


def unmet_targets(report: dict) -> list[str]:
    """The targets a report misses, one phrase each; empty when all are met: :data:`TARGETS`
    (against the bare loop as flexbed runs it, with the profiling clock off), ``rrd`` ≤ bare†,
    and with ``--campaign`` the campaign's ratios to its floor and to ``backend=python`` and
    its identical tables."""
    out = []
    for key, limit in TARGETS.items():
        for r in report["results"]:
            ratio = r.get(f"{key}_ratio_clock_off")
            if ratio is not None and ratio > limit:
                out.append(f"{key} on {r['scenario']} ×{ratio:.2f} > {limit:.2f}")
    got = summary(report)
    for name, v in got["rrd_over_bare_clock_off"].items():
        if not v["met"]:
            out.append(f"rrd on {name} ×{v['value']:.2f} bare† > {RRD_TARGET:.2f}")
    if "campaign" in report:
        c = report["campaign"]
        if not got["campaign_over_floor"]["met"]:
            out.append(f"campaign {c['scenario']} ×{c['auto_over_floor']:.2f} its physics floor "
                       f"> {CAMPAIGN_FLOOR_TARGET:.2f}")  # fmt: skip
        if not got["campaign_python_over_auto"]["met"]:
            out.append(f"campaign {c['scenario']} python ÷ auto ×{c['python_over_auto']:.2f} "
                       f"< {CAMPAIGN_SPEEDUP_TARGET:.2f}")  # fmt: skip
        if not c["tables_equal"]:
            out.append(f"campaign {c['scenario']}: the auto and python tables differ")
    return out


def format_summary(report: dict) -> list[str]:
    """The summary block: the targets' three ratios as measured in this run."""
    got = summary(report)
    ok = {True: "met", False: "NOT met"}
    lines = ["summary (measured in this run; ratios, not microseconds, are comparable):"]
    if "campaign_over_floor" in got:
        c, f, sp = report["campaign"], got["campaign_over_floor"], got["campaign_python_over_auto"]
        lines += [
            f"  campaign {c['scenario']} ÷ physics floor: ×{f['value']:.2f} (target "
            f"{f['target']}: {ok[f['met']]})",
            f"  campaign python ÷ auto: ×{sp['value']:.2f} (target {sp['target']}: "
            f"{ok[sp['met']]}); tables equal: {c['tables_equal']}",
        ]
    for key, what in (("rrd_over_bare_clock_off", "rrd ÷ bare† a step"),
                      ("compiled_over_bare_clock_off", "compiled ÷ bare†")):  # fmt: skip
        per = got[key]
        if per:
            target = next(iter(per.values()))["target"]
            worst = max(per, key=lambda n: per[n]["value"])
            each = ", ".join(f"{n} {v['value']:.2f}" for n, v in per.items())
            lines.append(
                f"  {what} (target {target}): worst ×{per[worst]['value']:.2f} on {worst} "
                f"({ok[all(v['met'] for v in per.values())]}); {each}"
            )
    return lines


def _pair(r: dict, key: str) -> str:
    if not r.get(f"{key}_us"):
        return f"{'n/a':>8} {'':>11}"
    return f"{r[f'{key}_us']:8.2f} {r[f'{key}_ratio']:5.2f}/{r[f'{key}_ratio_clock_off']:<5.2f}"


def format_table(report: dict) -> str:
    head = (
        f"{'scenario':<18} {'integ':<6} {'bare µs':>8} {'bare† µs':>8} | {'python':>8} "
        f"{'×bare/†':>11} {'hybrid':>8} {'×bare/†':>11} {'compiled':>8} {'×bare/†':>11} | "
        f"split µs: {'phys†':>6} {'cb':>6} {'ctl':>6} {'log':>6} {'rrd':>6}"
    )
    lines = [head]
    for r in report["results"]:
        s = r["split_us"]
        lines.append(
            f"{r['scenario']:<18} {r['integrator']:<6} {r['bare_us']:8.2f} "
            f"{r['bare_clock_off_us']:8.2f} | {_pair(r, 'python')} {_pair(r, 'hybrid')} "
            f"{_pair(r, 'compiled')} |           {s['physics']:6.2f} {s['callback']:6.2f} "
            f"{s['controller']:6.2f} {s['logging']:6.2f} {s['rerun_file']:6.2f}"
        )
    lines.append(
        "bare: mj_step as it runs by default (the bindings' profiling clock on); bare†: the same "
        "with the clock off, as in flexbed's runs"
    )
    for key, limit in TARGETS.items():
        got = [(r[f"{key}_ratio"], r[f"{key}_ratio_clock_off"], r["scenario"])
               for r in report["results"] if r.get(f"{key}_us")]  # fmt: skip
        if got:
            worst, worst_off = max(g[0] for g in got), max(g[1] for g in got)
            off_name = max(got, key=lambda g: g[1])[2]
            lines.append(
                f"target {key} ≤ {limit:.2f}× bare: worst ×{worst:.2f} "
                f"({'met' if worst <= limit else 'NOT met'}); against bare†: worst "
                f"×{worst_off:.2f} on {off_name} ({'met' if worst_off <= limit else 'NOT met'})"
            )
    for r in report["results"]:
        s = r["split_us"]
        if "rerun_file_per_step" in s:
            lines.append(
                f"{r['scenario']}: rrd {s['rerun_file']:.2f} µs/step = "
                f"{s['rerun_file_per_step']:.2f} µs per step + {s['rerun_file_fixed_ms']:.1f} ms "
                f"per file (blueprint, geometry, metadata) over {r['steps']} steps; "
                f"bare† {r['bare_clock_off_us']:.2f} µs"
            )
    for r in report["results"]:
        s = r["split_us"]
        if "compiled_loop" in s:
            off = r["bare_clock_off_us"]
            lines.append(
                f"{r['scenario']}: compiled ×{r['compiled_ratio_clock_off']:.2f} bare† = the "
                f"loop without the plant's laws ×{s['compiled_loop'] / off:.2f} (MuJoCo, "
                f"controller, recording, stepping) + the laws ×{s['compiled_laws'] / off:.2f} "
                f"(the plant callbacks, at every force evaluation)"
            )
    for r in report["results"]:
        if "scenario_wall_s" in r:
            w = r["scenario_wall_s"]
            comp = f"{w['compiled']:.3f} s" if w["compiled"] else "n/a"
            lines.append(
                f"{r['scenario']}: whole-scenario wall time: "
                f"scipy DOP853 {w['scipy_dop853']:.3f} s, "
                f"python {w['python']:.3f} s, compiled {comp}"
            )
    if "campaign" in report:
        c = report["campaign"]
        lines.append(
            f"campaign {c['scenario']} --samples {c['samples']} ({c['runs']} runs with the "
            f"corners) --workers {c['workers']}: auto {c['auto_s']:.1f} s, python "
            f"{c['python_s']:.1f} s (python ÷ auto ×{c['python_over_auto']:.2f}), tables equal: "
            f"{c['tables_equal']}; physics floor {c['floor_s']:.1f} s ({c['runs']} × "
            f"{c['steps_per_run']} steps × {c['bare_clock_off_us']:.2f} µs bare† ÷ "
            f"{c['workers']}): auto ÷ floor ×{c['auto_over_floor']:.2f}; its report alone "
            f"{c['report_s']:.1f} s"
        )
    for f in report.get("fresh", []):
        lines.append(
            f"fresh process {f['scenario']}: compiled {f['compiled_s']:.2f} s (first after "
            f"install {f['compiled_first_s']:.2f} s), python {f['python_s']:.2f} s "
            f"(×{f['ratio']:.2f}); auto {f['auto_s']:.2f} s (ran {f['auto_ran']})"
        )
    lines += format_summary(report)
    return "\n".join(lines)
