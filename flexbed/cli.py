"""The ``flexbed`` command line.

Exit status: 0 success; 1 the simulation failed (diverged, or an error inside the loop);
2 bad input (unknown scenario, malformed override, invalid parameter, unwritable ``--out``);
130 interrupted. Errors print one line on stderr, without a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from . import scenarios, sweep
from .errors import DivergenceError, FlexbedError, InvalidParameterError, OverrideError
from .overrides import parse_assignments

__all__ = ["main"]

DEFAULT_SCENARIO = "vts.hyst_grav"

_CONTROLLER_HELP = "run this controller plug-in instead of the scenario's (see docs/plugins.md)"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="flexbed", description="MuJoCo testbed for flexible robot joints with hysteresis."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the registered scenarios")
    run = sub.add_parser("run", help="run a scenario headless and write its run directory")
    run.add_argument("name", nargs="?", default=DEFAULT_SCENARIO, help="scenario name (see list)")
    run.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario parameter (repeatable); unknown keys are errors",
    )
    run.add_argument("--duration", type=float, help="simulated time [s]")
    run.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    run.add_argument("--out", help="run directory (default runs/<name>-<time>)")
    run.add_argument(
        "--params-from",
        metavar="IDENTIFIED_JSON",
        help="run with a law fitted by flexbed identify (--set still overrides it)",
    )
    run.add_argument("--controller", metavar="PKG.MODULE:FACTORY", help=_CONTROLLER_HELP)
    viewer = run.add_argument_group("Rerun (the .rrd file is always written)")
    viewer.add_argument("--spawn", action="store_true", help="also stream to a new local viewer")
    viewer.add_argument("--connect", metavar="URL", help="also stream to a viewer at URL")
    viewer.add_argument("--serve", action="store_true", help="also serve the stream over gRPC")
    live = run.add_argument_group("MuJoCo's interactive viewer")
    live.add_argument(
        "--viewer",
        action="store_true",
        help="watch the run in MuJoCo's viewer at real-time pace; push a body with Ctrl + "
        "right-drag (recorded in the trace)",
    )
    live.add_argument(
        "--slowdown", type=float, default=1.0, metavar="FACTOR",
        help="with --viewer: run FACTOR times slower than real time (default 1)",
    )  # fmt: skip

    rep = sub.add_parser(
        "replay", help="feed a trace's sensors through the current controller and compare"
    )
    rep.add_argument("trace", help="a trace.rrd written by flexbed run")
    rep.add_argument("--check", action="store_true", help="exit 1 if any channel deviates")
    rep.add_argument("--resimulate", action="store_true", help="re-run the whole closed loop")
    rep.add_argument("--atol", type=float, default=1e-9, help="absolute tolerance (1e-9)")
    rep.add_argument("--rtol", type=float, default=1e-9, help="relative tolerance (1e-9)")
    rep.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="replay with a changed parameter",
    )
    rep.add_argument("--out", help="run directory for --resimulate (default: a temporary one)")

    diff = sub.add_parser("diff", help="per-channel comparison of two traces")
    diff.add_argument("a")
    diff.add_argument("b")
    diff.add_argument("--atol", type=float, default=1e-9)
    diff.add_argument("--rtol", type=float, default=1e-9)
    diff.add_argument("--check", action="store_true", help="exit 1 if any channel deviates")

    bench = sub.add_parser("bench", help="per-step cost of each paper scenario vs bare MuJoCo")
    bench.add_argument("names", nargs="*", help="scenarios (default: every paper scenario)")
    bench.add_argument("--steps", type=int, default=20_000, help="steps timed per variant")
    bench.add_argument("--out", default="runs/bench", help="output directory (bench.json)")
    bench.add_argument(
        "--campaign", type=int, metavar="SAMPLES",
        help="also time smc.fig3 campaigns of SAMPLES, backend=auto vs python",
    )  # fmt: skip
    bench.add_argument(
        "--fresh", action="store_true",
        help="also time whole runs in fresh processes, compiled vs python",
    )  # fmt: skip
    bench.add_argument("--controller", metavar="PKG.MODULE:FACTORY", help=_CONTROLLER_HELP)

    stab = sub.add_parser("stability", help="VTS stability analysis (eqs. 35-38, Popov plots)")
    stab.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override an analysis parameter, e.g. H=0.5",
    )
    stab.add_argument("--out", default="runs/stability", help="output directory")
    stab.add_argument(
        "--arm",
        action="store_true",
        help="per-joint analysis of the 2-joint arm at its Hmin/Hmax (--set takes arm.regulate "
        "parameters)",
    )
    show = sub.add_parser("params", help="print a scenario's parameters and defaults")
    show.add_argument("name")

    camp = sub.add_parser(
        "campaign", help="Monte-Carlo campaign over a scenario's uncertainty set (resumable)"
    )
    camp.add_argument("name", help="scenario with an uncertainty set (e.g. vts.hyst_grav)")
    camp.add_argument("--samples", type=int, required=True, help="number of random draws")
    camp.add_argument("--workers", type=int, help="parallel workers (default: all CPUs)")
    camp.add_argument("--backend", choices=("local", "ray"), default="local")
    camp.add_argument("--address", help="Ray cluster address (with --backend ray)")
    camp.add_argument(
        "--runtime-env", help='Ray runtime environment as JSON, e.g. \'{"working_dir": "."}\''
    )
    camp.add_argument(
        "--corners",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="also run the named corners once each (default on)",
    )
    camp.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario parameter in every sample (repeatable)",
    )
    camp.add_argument("--duration", type=float, help="simulated time per sample [s]")
    camp.add_argument("--seed", type=int, default=0, help="campaign seed (default 0)")
    camp.add_argument("--out", required=True, help="campaign directory (rerun to resume)")
    camp.add_argument("--controller", metavar="PKG.MODULE:FACTORY", help=_CONTROLLER_HELP)
    from .identify.cli import add_parser as add_identify_parser

    add_identify_parser(sub)
    sweep.add_parser(sub)
    return parser


class _Progress:
    """A tqdm bar on a terminal, shown only once a run has lasted a second."""

    def __init__(self) -> None:
        self._bar = None

    def __call__(self, t: float, total: float) -> None:
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(
                total=round(total, 6),
                unit="sim-s",
                delay=1.0,
                leave=False,
                disable=not sys.stderr.isatty(),
                bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} s [{elapsed}<{remaining}]",
            )
        self._bar.update(round(t, 6) - self._bar.n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def _with_controller(overrides: dict[str, str], spec: str | None) -> dict[str, str]:
    """``--controller X`` travels with the overrides (see :data:`flexbed.plugins.OVERRIDE_KEY`)."""
    from .plugins import OVERRIDE_KEY

    return {**overrides, OVERRIDE_KEY: spec} if spec else overrides


def _cmd_list() -> int:
    width = max(len(n) for n in scenarios.names())
    for name in scenarios.names():
        print(f"{name:<{width}}  {scenarios.get(name).description}")
    return 0


def _cmd_params(name: str) -> int:
    from .glossary import format_params

    scenario = scenarios.get(name)
    print(format_params(scenario.defaults, f"{name}: {scenario.description}"))
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from .runner import run_scenario
    from .trace import Viewer

    overrides = _with_controller(parse_assignments(args.overrides), args.controller)
    if args.params_from:
        from .identify.apply import params_from

        overrides = {**params_from(args.name, args.params_from), **overrides}
    progress = _Progress()
    live = None
    if args.viewer:
        from .live_viewer import LiveViewer

        try:
            live = LiveViewer(slowdown=args.slowdown)
        except ValueError as exc:
            raise OverrideError(f"--slowdown: {exc}") from None
    try:
        result = run_scenario(
            args.name,
            overrides,
            seed=args.seed,
            out_dir=args.out,
            duration=args.duration,
            progress=progress,
            viewer=Viewer(spawn=args.spawn, connect=args.connect, serve=args.serve),
            live=live,
        )
    finally:
        progress.close()
    if live is not None:
        print(_live_summary(live), file=sys.stderr if live.error else sys.stdout)
    if result.viewer_error:
        print(f"flexbed: warning: live viewer: {result.viewer_error}", file=sys.stderr)
    files = sorted(p.name for p in result.out_dir.iterdir() if p.is_file())
    print(f"wrote {result.out_dir}: {', '.join(files)}")
    for key, value in (result.metrics or {}).items():
        print(f"  {key} = {value:.6g}" if isinstance(value, float) else f"  {key} = {value}")
    _print_settling(args.name, result)
    print(f"look at the trace: rerun {result.out_dir / 'trace.rrd'}")
    return 0


def _live_summary(live) -> str:
    if live.error:
        return f"flexbed: warning: --viewer: {live.error}"
    pace = f"{live.achieved:.2f}x real time" if live.achieved else "unknown pace"
    return f"viewer: ran at {pace} (asked 1/{live.slowdown:g}); {live.pushes} pushes recorded"


def _print_settling(name: str, result) -> None:
    import json

    from .diagnosis import not_settled

    info = json.loads((result.out_dir / "run.json").read_text())
    line = not_settled(name, info["parameters"], result.metrics or {}, info["simulated_duration"])
    if line:
        print(f"note: {line}")


def _cmd_replay(args: argparse.Namespace) -> int:
    from .plugins import change_note
    from .replay import format_report, replay_controller, resimulate

    overrides = parse_assignments(args.overrides)
    if args.resimulate:
        deviations, meta, out = resimulate(args.trace, overrides, args.atol, args.rtol, args.out)
        print(f"re-simulated {meta['scenario']} into {out}")
    else:
        deviations, meta = replay_controller(args.trace, overrides, args.atol, args.rtol)
        print(f"replayed {meta['scenario']} through the current controller")
    note = change_note(meta)
    if note:
        print(note)
    print(format_report(deviations))
    return 1 if args.check and not all(d.ok for d in deviations) else 0


def _cmd_diff(args: argparse.Namespace) -> int:
    from .replay import compare, format_report
    from .trace import read_trace

    _, a = read_trace(args.a)
    _, b = read_trace(args.b)
    deviations, unmatched = compare(a, b, args.atol, args.rtol)
    print(format_report(deviations))
    for item in unmatched:
        print(f"unmatched: {item}")
    failed = unmatched or not all(d.ok for d in deviations)
    return 1 if args.check and failed else 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from contextlib import ExitStack
    from pathlib import Path

    from .bench import format_table, run_bench
    from .plugins import substituted
    from .runner import prepare_out_dir

    if args.steps < 1:
        raise OverrideError(f"need --steps >= 1, got {args.steps}")
    for name in args.names:
        scenarios.get(name)  # unknown names fail before anything is timed
    if args.controller and not args.names:
        raise OverrideError("bench --controller needs the scenario names to run it on")
    with ExitStack() as stack:
        for name in args.names if args.controller else ():
            stack.enter_context(substituted(name, args.controller))
        prepare_out_dir(Path(args.out))
        report = run_bench(
            Path(args.out), args.names or None, args.steps, args.campaign, args.fresh
        )
    print(format_table(report))
    print(f"wrote {Path(args.out) / 'bench.json'}")
    return 0


def _cmd_stability(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .runner import prepare_out_dir
    from .stability import run_stability

    out = Path(args.out)
    overrides = parse_assignments(args.overrides)
    prepare_out_dir(out)
    if args.arm:
        import json

        from .arm_stability import stability_report
        from .overrides import apply_overrides

        params = apply_overrides(scenarios.get("arm.regulate").defaults, overrides)
        doc = stability_report(params, out)
        print(json.dumps({k: doc[k] for k in ("inertia_bounds", "coupled_linear")}, indent=1))
        return 0
    report = run_stability(overrides, out)
    print(f"wrote {out / 'stability.json'} and the Popov plots")
    for label in ("result", "H_min", "H_max"):
        r = report[label]
        H = float(r["params"]["H"])
        g, d = r["gamma_loop_G"], r["delta_loop_sG"]
        print(
            f"  {label:<6} H={H:<5g} Hurwitz={r['hurwitz']} "
            f"max Re(eig)={float(r['max_real_eigenvalue']):.4g}"
            f"  G·γ: k2_max={float(g['k2_max']):.4g} circle={float(g['circle_k2']):.4g}"
            f"  G·s·δ: in RHP={d['rhp']} k2_max={float(d['k2_max']):.4g}"
        )
    rhp = report["sG_right_half_plane"]
    print(
        f"  G(s)·s in the right half-plane for all H in [Hmin, Hmax]: {rhp['holds_for_all_H']}"
        f" (critical H: {', '.join(f'{h:.4f}' for h in rhp['H_critical']) or 'none'})"
    )
    return 0


def _cmd_campaign(args: argparse.Namespace) -> int:
    from .campaign import CampaignSpec, parse_runtime_env, run_campaign

    overrides = _with_controller(parse_assignments(args.overrides), args.controller)
    spec = CampaignSpec(
        args.name, args.samples, args.seed, args.corners, tuple(overrides.items()), args.duration
    )
    try:
        result = run_campaign(
            spec, args.out, workers=args.workers, backend=args.backend, address=args.address,
            runtime_env=parse_runtime_env(args.runtime_env), progress=True,
        )  # fmt: skip
    except KeyboardInterrupt:
        print(
            f"flexbed: interrupted; finished samples are saved in {args.out}; "
            "rerun the same command to resume",
            file=sys.stderr,
        )
        return 130
    s = result.summary
    counts = ", ".join(f"{n} {k}" for k, n in s["status_counts"].items())
    print(
        f"wrote {result.out_dir} (results.csv, results.jsonl, summary.json; when complete: "
        "report.md, histograms.png, sensitivity.png)"
    )
    print(f"  {s['samples_done']} samples ({s['corners']} corners, {s['random']} random): {counts}")
    print(f"  success {s['success']}/{s['samples_done']} ({100 * (s['success_rate'] or 0):.1f} %)")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "list":
            return _cmd_list()
        if args.command == "params":
            return _cmd_params(args.name)
        if args.command == "replay":
            return _cmd_replay(args)
        if args.command == "diff":
            return _cmd_diff(args)
        if args.command == "stability":
            return _cmd_stability(args)
        if args.command == "bench":
            return _cmd_bench(args)
        if args.command == "campaign":
            return _cmd_campaign(args)
        if args.command == "identify":
            from .identify.cli import run as run_identify

            return run_identify(args)
        if args.command == "sweep":
            return sweep.command(args)
        return _cmd_run(args)
    except DivergenceError as exc:
        print(f"flexbed: error: {exc} (trace kept up to t={exc.time:.6g} s)", file=sys.stderr)
        return 1
    except (FlexbedError, InvalidParameterError) as exc:
        print(f"flexbed: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("flexbed: interrupted; the trace up to this point is saved", file=sys.stderr)
        return 130
    except Exception as exc:  # a failure inside the simulation: one line, the trace is kept
        print(f"flexbed: error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
