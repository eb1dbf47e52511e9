"""The ``flexbed`` command line.

Exit status: 0 success; 1 the simulation failed (diverged, a MuJoCo warning, an error inside
the loop); 2 bad input (unknown scenario, malformed override, invalid parameter, unusable
``--out``); 130/143/129 interrupted by SIGINT/SIGTERM/SIGHUP. Errors print one line on stderr,
without a traceback; :func:`flexbed.errors.report` is the one place that decides both, so every
command inherits it (see docs/errors.md).
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from collections.abc import Sequence

from flexbed import scenarios, signals
from flexbed.errors import CheckFailed, FlexbedError, OverrideError, report
from flexbed.limits import MAX_STEPS, MAX_TRACE_BYTES
from flexbed.overrides import parse_assignments
from flexbed.studies import benchmark_cli, sweep

__all__ = ["main"]

DEFAULT_SCENARIO = "vts.hyst_grav"

_CONTROLLER_HELP = "run this controller plug-in instead of the scenario's (see docs/plugins.md)"


class UsageError(FlexbedError):
    """A command line argparse rejects (one line instead of its usage block)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse's usage block + message → one line, exit 2
        arg, sep, rest = message.partition(": need ")
        if sep and arg.startswith("argument "):  # from _number: "need --steps >= 1, got '0'"
            message = f"need {arg.removeprefix('argument ').split('/')[-1]} {rest}"
        raise UsageError(f"{self.prog}: {message} (see {self.prog} --help)")


def _number(kind: str, *, low: float | None = None, strict: bool = False, integer: bool = False):
    """An argparse type: a finite number (an integer if ``integer``) >= ``low`` (> if strict)."""

    def parse(text: str):
        try:
            value = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {kind}, got {text!r}") from None
        bad = not math.isfinite(value) or (
            low is not None and (value <= low if strict else value < low)
        )
        if bad:
            rel = ">" if strict else ">="
            need = f"{rel} {low:g}" if low is not None else "a finite value"
            raise argparse.ArgumentTypeError(f"need {need}, got {text}")
        return value

    return parse


_TOL = _number("number", low=0)
_DURATION = _number("number", low=0, strict=True)
_SEED = _number("integer", low=0, integer=True)
_COUNT = _number("integer", low=1, integer=True)


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="flexbed", description="MuJoCo testbed for flexible robot joints with hysteresis."
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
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
    run.add_argument("--duration", type=_DURATION, help="simulated time [s]")
    run.add_argument("--seed", type=_SEED, default=0, help="random seed >= 0 (default 0)")
    run.add_argument("--out", help="run directory (default runs/<name>-<time>)")
    run.add_argument(
        "--overwrite", action="store_true", help="replace the run already in --out (its files)"
    )
    run.add_argument(
        "--max-steps", type=_COUNT, default=MAX_STEPS, help=f"refuse longer runs ({MAX_STEPS})"
    )
    run.add_argument(
        "--max-trace-mb",
        type=_DURATION,
        default=MAX_TRACE_BYTES / 2**20,
        help=f"refuse runs whose trace would be larger ({MAX_TRACE_BYTES // 2**20} MiB)",
    )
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
    live.add_argument(
        "--viewer-exit", action="store_true",
        help="with --viewer: close the window when the run ends (default: it stays open "
        "until you close it)",
    )  # fmt: skip

    rep = sub.add_parser(
        "replay", help="feed a trace's sensors through the current controller and compare"
    )
    rep.add_argument("trace", help="a trace.rrd written by flexbed run")
    rep.add_argument("--check", action="store_true", help="exit 1 if any channel deviates")
    rep.add_argument("--resimulate", action="store_true", help="re-run the whole closed loop")
    rep.add_argument("--atol", type=_TOL, default=1e-9, help="absolute tolerance (1e-9)")
    rep.add_argument("--rtol", type=_TOL, default=1e-9, help="relative tolerance (1e-9)")
    rep.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="replay with a changed parameter",
    )
    rep.add_argument("--out", help="run directory for --resimulate (default: a temporary one)")
    rep.add_argument("--overwrite", action="store_true", help="replace the run already in --out")

    diff = sub.add_parser("diff", help="per-channel comparison of two traces")
    diff.add_argument("a")
    diff.add_argument("b")
    diff.add_argument("--atol", type=_TOL, default=1e-9)
    diff.add_argument("--rtol", type=_TOL, default=1e-9)
    diff.add_argument("--check", action="store_true", help="exit 1 if any channel deviates")

    bench = sub.add_parser("bench", help="per-step cost of each paper scenario vs bare MuJoCo")
    bench.add_argument("names", nargs="*", help="scenarios (default: every paper scenario)")
    bench.add_argument("--steps", type=_COUNT, default=20_000, help="steps timed per variant")
    bench.add_argument("--out", default="runs/bench", help="output directory (bench.json)")
    bench.add_argument(
        "--check", action="store_true",
        help="exit 1 if a target (docs/performance.md) is not met: per step, rrd, campaign",
    )  # fmt: skip
    bench.add_argument(
        "--campaign", type=_COUNT, metavar="SAMPLES",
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
        "--overwrite", action="store_true", help="replace an earlier analysis in --out"
    )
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
    camp.add_argument("--samples", type=_COUNT, required=True, help="number of random draws")
    camp.add_argument("--workers", type=_COUNT, help="parallel workers (default: all CPUs)")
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
    camp.add_argument("--duration", type=_DURATION, help="simulated time per sample [s]")
    camp.add_argument("--seed", type=_SEED, default=0, help="campaign seed >= 0 (default 0)")
    camp.add_argument("--out", required=True, help="campaign directory (rerun to resume)")
    camp.add_argument(
        "--overwrite", action="store_true",
        help="replace an earlier campaign or sweep in --out instead of resuming or refusing",
    )  # fmt: skip
    camp.add_argument("--controller", metavar="PKG.MODULE:FACTORY", help=_CONTROLLER_HELP)
    from flexbed.analysis.identify.cli import add_parser as add_identify_parser

    add_identify_parser(sub)
    sweep.add_parser(sub)
    benchmark_cli.add_parser(sub)
    from flexbed.analysis import actuator_datasheet

    actuator_datasheet.add_parser(sub)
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
    from flexbed.plugins import OVERRIDE_KEY

    return {**overrides, OVERRIDE_KEY: spec} if spec else overrides


def _cmd_list() -> int:
    width = max(len(n) for n in scenarios.names())
    for name in scenarios.names():
        print(f"{name:<{width}}  {scenarios.get(name).description}")
    return 0


def _cmd_params(name: str) -> int:
    from flexbed.glossary import format_params

    scenario = scenarios.get(name)
    print(format_params(scenario.defaults, f"{name}: {scenario.description}"))
    return 0


#: What ``--connect`` takes: Rerun's gRPC URL schemes, a host, and the ``/proxy`` path.
CONNECT_URL = r"^rerun(\+https?)?://[^/\s]+/proxy$"


def _check_connect(url: str | None) -> None:
    import re

    if url is not None and not re.match(CONNECT_URL, url):
        raise UsageError(
            f"flexbed run: bad --connect {url!r}: give a Rerun URL such as "
            "rerun+http://127.0.0.1:9876/proxy (scheme rerun://, rerun+http:// or rerun+https://)"
        )


def _cmd_run(args: argparse.Namespace) -> int:
    from flexbed.runner import run_scenario
    from flexbed.traces.trace import Viewer

    _check_connect(args.connect)

    overrides = _with_controller(parse_assignments(args.overrides), args.controller)
    if args.params_from:
        from flexbed.analysis.identify.apply import params_from

        overrides = {**params_from(args.name, args.params_from), **overrides}
    progress = _Progress()
    live = None
    if args.viewer:
        from flexbed.live_viewer import LiveViewer

        try:
            keep = 0.0 if args.viewer_exit else math.inf
            live = LiveViewer(slowdown=args.slowdown, keep_open=keep)
        except ValueError as exc:
            raise OverrideError(f"--slowdown: {exc}") from None
    try:
        result = run_scenario(
            args.name,
            overrides,
            seed=args.seed,
            out=args.out,
            duration=args.duration,
            progress=progress,
            viewer=Viewer(spawn=args.spawn, connect=args.connect, serve=args.serve),
            overwrite=args.overwrite,
            max_steps=args.max_steps,
            max_trace_bytes=args.max_trace_mb * 2**20,  # a float: 1e308 MiB is "no limit"
            live=live,
        )
    finally:
        progress.close()
    if live is not None:
        print(_live_summary(live), file=sys.stderr if live.error else sys.stdout)
    if result.viewer_error:
        print(f"flexbed: warning: live viewer: {result.viewer_error}", file=sys.stderr)
    files = sorted(p.name for p in result.out.iterdir() if p.is_file())
    print(f"wrote {result.out}: {', '.join(files)}")
    if result.note:
        print(result.note)
    for key, value in (result.metrics or {}).items():
        print(f"  {key} = {value:.6g}" if isinstance(value, float) else f"  {key} = {value}")
    _print_settling(args.name, result)
    print(f"look at the trace: rerun {result.out / 'trace.rrd'}")
    return 0


def _live_summary(live) -> str:
    if live.error:
        return f"flexbed: warning: --viewer: {live.error}"
    pace = f"{live.achieved:.2f}x real time" if live.achieved else "unknown pace"
    return f"viewer: ran at {pace} (asked 1/{live.slowdown:g}); {live.pushes} pushes recorded"


def _print_settling(name: str, result) -> None:
    """The run's notes as ``run.json`` stores them (the verdict panel shows the same)."""
    import json

    info = json.loads((result.out / "run.json").read_text())
    for line in info.get("notes", []):
        print(f"note: {line}")


def _cmd_replay(args: argparse.Namespace) -> int:
    from flexbed.plugins import change_note
    from flexbed.traces.replay import (
        format_report,
        replay_controller,
        require_checked,
        resimulate,
    )

    overrides = parse_assignments(args.overrides)
    if args.resimulate:
        deviations, meta, out = resimulate(
            args.trace, overrides, args.atol, args.rtol, args.out, args.overwrite
        )
        print(f"re-simulated {meta['scenario']} into {out}")
    else:
        deviations, meta = replay_controller(args.trace, overrides, args.atol, args.rtol)
        print(f"replayed {meta['scenario']} through the current controller")
    note = change_note(meta)
    if note:
        print(note)
    print(format_report(deviations))
    if args.check:
        require_checked(deviations, meta.get("incomplete"))
        _check(deviations, [])
    elif meta.get("incomplete"):
        print(f"note: {meta['incomplete']}")
    return 0


def _check(deviations, unmatched) -> None:
    """Raise :class:`CheckFailed` if any channel deviates or anything is unmatched."""
    bad = [d for d in deviations if not d.ok]
    if unmatched:
        raise CheckFailed(
            f"the recordings do not hold the same steps and channels ({len(unmatched)} "
            "unmatched, listed above)"
        )
    if bad:
        raise CheckFailed(
            f"{len(bad)} of {len(deviations)} channels deviate beyond atol + rtol·max|b| "
            f"(first: {bad[0].channel}, max |a − b| = {bad[0].max_abs:.3g})"
        )


def _cmd_diff(args: argparse.Namespace) -> int:
    from flexbed.traces.replay import (
        compare,
        format_report,
        incomplete,
        read_trace,
        require_checked,
        require_comparable,
    )

    meta_a, a = read_trace(args.a)
    meta_b, b = read_trace(args.b)
    require_comparable(args.a, meta_a, args.b, meta_b)
    deviations, unmatched = compare(a, b, args.atol, args.rtol)
    print(format_report(deviations))
    for item in unmatched:
        print(f"unmatched: {item}")
    if args.check:
        require_checked(deviations, incomplete(args.a, meta_a, a), incomplete(args.b, meta_b, b))
    # Not the same channels or steps: the comparison is incomplete, with or without --check.
    _check(deviations if args.check else [], unmatched)
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from contextlib import ExitStack
    from pathlib import Path

    from flexbed.plugins import substituted
    from flexbed.studies.bench import format_table, run_bench, unmet_targets
    from flexbed.traces.rundir import make_dir, remove_if_empty

    if args.steps < 1:
        raise OverrideError(f"need --steps >= 1, got {args.steps}")
    for name in args.names:
        scenarios.get(name)  # unknown names fail before anything is timed
    if args.controller and not args.names:
        raise OverrideError("bench --controller needs the scenario names to run it on")
    out = Path(args.out)
    with ExitStack() as stack:
        for name in args.names if args.controller else ():
            stack.enter_context(substituted(name, args.controller))
        created = make_dir(out)  # writable, checked before anything is timed
        try:
            report = run_bench(out, args.names or None, args.steps, args.campaign, args.fresh)
        except BaseException:
            if created:
                remove_if_empty(out)  # a bench stopped before bench.json leaves no directory
            raise
    signals.note_saved(f"the bench had finished: {out / 'bench.json'} holds it")
    print(format_table(report))
    print(f"wrote {out / 'bench.json'}")
    if args.check:
        missed = unmet_targets(report)
        if missed:
            what = "; ".join(missed)
            raise CheckFailed(f"bench --check: {len(missed)} target(s) not met: {what}")
    return 0


def _cmd_stability(args: argparse.Namespace) -> int:
    from pathlib import Path

    from flexbed.analysis.stability import build_report, params_from_overrides, write_stability

    out = Path(args.out)
    overrides = parse_assignments(args.overrides)
    given = ", ".join(f"{k}={v}" for k, v in overrides.items()) or "the defaults"
    if args.arm:
        import json

        from flexbed.analysis.arm_stability import stability_report
        from flexbed.overrides import apply_overrides

        params = apply_overrides(scenarios.get("arm.regulate").defaults, overrides)
        with _staged(out, args.overwrite) as stage:  # computed first: no file in --out on failure
            doc = _numerically("the arm's stability analysis", given,
                               lambda: stability_report(params, stage))  # fmt: skip
        print(json.dumps({k: doc[k] for k in ("inertia_bounds", "coupled_linear")}, indent=1))
        return 0
    built = _numerically(
        "the stability analysis", given, lambda: build_report(params_from_overrides(overrides))
    )
    with _staged(out, args.overwrite) as stage:
        report = _numerically("the stability plots", given,
                              lambda: write_stability(built, overrides, stage))  # fmt: skip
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


def _numerically(what: str, given: str, compute):
    """``compute()``, with numerical failures (overflow, a singular matrix, numpy warnings) as
    one-line bad input naming the ``--set`` values."""
    import numpy as np

    from flexbed.errors import InvalidParameterError

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            return compute()
    except FlexbedError:
        raise
    except (ArithmeticError, ValueError, np.linalg.LinAlgError, RuntimeWarning) as exc:
        if isinstance(exc, InvalidParameterError):
            raise
        raise InvalidParameterError(
            f"{what} cannot be computed with {given} ({type(exc).__name__}: {exc}); choose "
            "values of a physical magnitude (see flexbed params)"
        ) from None


class _staged:
    """Write a command's files into a private directory, then move them into ``out`` once
    everything is written: ``out`` follows the run-directory rule (claimed, refused when it
    holds files unless ``overwrite``), and a failure part-way leaves no file in it."""

    def __init__(self, out, overwrite: bool) -> None:
        self.out, self.overwrite = out, overwrite

    def __enter__(self):
        import tempfile
        from pathlib import Path

        from flexbed.traces.rundir import claim_output_dir, files_named

        self.held, self.created = claim_output_dir(
            self.out, self.overwrite, "stability", files_named("stability.json",
            "arm_stability.json", patterns=("*.png", "joint_*"))
        )  # fmt: skip
        self._tmp = tempfile.TemporaryDirectory(prefix="flexbed-stage-")
        return Path(self._tmp.name)

    def __exit__(self, kind, exc, tb) -> None:
        import shutil
        from pathlib import Path

        from flexbed.traces.rundir import remove_if_empty

        try:
            if kind is None:
                with signals.deferred():
                    for item in sorted(Path(self._tmp.name).iterdir()):
                        shutil.move(str(item), str(self.out / item.name))
                signals.note_saved(f"the analysis had finished: {self.out} holds it")
        finally:
            self._tmp.cleanup()
            if kind is not None and self.created:
                remove_if_empty(self.out)
            self.held.release()


def _cmd_campaign(args: argparse.Namespace) -> int:
    from flexbed.studies.campaign import CampaignSpec, parse_runtime_env, run_campaign

    overrides = _with_controller(parse_assignments(args.overrides), args.controller)
    spec = CampaignSpec(
        args.name, args.samples, args.seed, args.corners, tuple(overrides.items()), args.duration
    )
    from flexbed.resolve import duration_note_for

    note = duration_note_for(args.name, overrides, args.duration)
    if note:
        print(note)
    try:
        result = run_campaign(
            spec, args.out, workers=args.workers, backend=args.backend, address=args.address,
            runtime_env=parse_runtime_env(args.runtime_env), progress=True,
            overwrite=args.overwrite,
        )  # fmt: skip
    except KeyboardInterrupt as exc:
        from pathlib import Path

        if (Path(args.out) / "campaign.json").exists():
            exc.saved = (
                f"finished samples are saved in {args.out}; rerun the same command to resume"
            )
        raise
    s = result.summary
    counts = ", ".join(f"{n} {k}" for k, n in s["status_counts"].items())
    print(
        f"wrote {result.out} (results.csv, results.jsonl, summary.json; when complete: "
        "report.md, histograms.png, sensitivity.png)"
    )
    print(f"  {s['samples_done']} samples ({s['corners']} corners, {s['random']} random): {counts}")
    print(f"  success {s['success']}/{s['samples_done']} ({100 * (s['success_rate'] or 0):.1f} %)")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; any exception becomes an exit status and one line (see module doc)."""
    with signals.handling(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a library's warning is never printed (see runner)
        try:
            try:
                args = _parser().parse_args(argv)
            except SystemExit as exc:  # --help: argparse's own exit
                if exc.code not in (0, None):
                    raise
                return 0
            signals.check()  # a signal whose exception an import swallowed
            code = _dispatch(args)
            signals.check()
            return code
        except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`): say nothing
            import os

            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 128 + 13  # as a shell reports a process ended by SIGPIPE
        except BaseException as exc:
            code, line = report(exc)
            print(line, file=sys.stderr)
            return code


def _dispatch(args: argparse.Namespace) -> int:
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
        from flexbed.analysis.identify.cli import run as run_identify

        return run_identify(args)
    if args.command == "sweep":
        return sweep.command(args)
    if args.command == "benchmark":
        return benchmark_cli.command(args)
    if args.command == "actuator":
        from flexbed.analysis import actuator_datasheet

        return actuator_datasheet.run(args)
    return _cmd_run(args)


if __name__ == "__main__":
    sys.exit(main())
