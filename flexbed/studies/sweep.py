"""Parameter sweeps: a scenario over the full grid of ``--grid KEY=v1,v2,...`` × seeds.

A sweep is a campaign (:mod:`flexbed.studies.campaign`: workers, Ray, resume, ``results.jsonl``,
``results.csv``, ``summary.json``) whose samples are the grid points instead of random draws.
Sample ``i`` is grid point ``i // seeds`` (the last key varies fastest) with the run seed
``seed + i % seeds``; its overrides are the point's values on top of ``--set``. So a sweep
sample is exactly ``flexbed run SCENARIO --seed S --set ... --set KEY=v ...`` (the rerun
command in ``summary.json`` says so).

Plots and a table, once the sweep is complete: ``sweep_<key>.png`` for every swept key, one
panel per chosen metric against that key, one line per combination of the other keys (mean over
seeds), a band from the minimum to the maximum over the seeds; ``sweep_table.md``, per grid
point the mean over seeds of each chosen metric with its min–max over seeds.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flexbed import scenarios
from flexbed.deprecation import renamed
from flexbed.scenarios import Scenario
from flexbed.studies.campaign import (
    Backend,
    CampaignError,
    CampaignResult,
    CampaignSpec,
    Sample,
    run_campaign,
)
from flexbed.studies.sweep_report import plot_sweep

__all__ = ["SweepSpec", "parse_grid", "plot_sweep", "run_sweep"]

Grid = tuple[tuple[str, tuple[str, ...]], ...]


def parse_grid(items: Sequence[str]) -> Grid:
    """``["L=3,10", "delay=0,1"]`` → ``(("L", ("3", "10")), ("delay", ("0", "1")))``."""
    out: dict[str, tuple[str, ...]] = {}
    for item in items:
        key, sep, values = item.partition("=")
        key = key.strip()
        vals = tuple(v.strip() for v in values.split(","))
        if not sep or not key or not all(vals):
            raise CampaignError(f"malformed --grid '{item}': write KEY=v1,v2,..., e.g. L=3,10,30")
        if key in out:
            raise CampaignError(f"--grid {key} given twice; put all its values in one --grid")
        if len(set(vals)) != len(vals):
            raise CampaignError(f"--grid {key} repeats a value: {values}")
        out[key] = vals
    if not out:
        raise CampaignError("a sweep needs at least one --grid KEY=v1,v2,...")
    return tuple(out.items())


@dataclass(frozen=True)
class SweepSpec(CampaignSpec):
    """A campaign over ``grid`` × ``seeds``; ``samples`` is their product (set by :meth:`of`)."""

    grid: Grid = ()
    seeds: int = 1

    @classmethod
    def of(
        cls,
        scenario: str,
        grid: Grid,
        seeds: int = 1,
        seed: int = 0,
        overrides: Mapping[str, str] | None = None,
        duration: float | None = None,
    ) -> SweepSpec:
        if seeds < 1:
            raise CampaignError(f"need --seeds >= 1, got {seeds}")
        points = math.prod(len(v) for _, v in grid)
        clash = sorted(set(dict(grid)) & set(overrides or {}))
        if clash:
            raise CampaignError(f"{', '.join(clash)} is both --set and --grid; keep one")
        return cls(
            scenario, points * seeds, seed, False, tuple((overrides or {}).items()), duration,
            grid=tuple((k, tuple(v)) for k, v in grid), seeds=seeds,
        )  # fmt: skip

    def to_json(self) -> dict[str, Any]:
        out = super().to_json()
        out["grid"] = {k: list(v) for k, v in self.grid}
        return out

    def target(self) -> Scenario:
        return scenarios.get(self.scenario)

    def points(self) -> list[dict[str, str]]:
        keys = [k for k, _ in self.grid]
        return [
            dict(zip(keys, combo, strict=True))
            for combo in itertools.product(*(v for _, v in self.grid))
        ]

    def plan(self) -> list[Sample]:
        out = []
        for p, point in enumerate(self.points()):
            for s in range(self.seeds):
                name = ",".join(f"{k}={v}" for k, v in point.items()) + f",seed={self.seed + s}"
                out.append(Sample(p * self.seeds + s, "grid", name, self.seed + s, point))  # type: ignore[arg-type]
        return out


def _validate_points(spec: SweepSpec) -> None:
    """Every grid point's overrides must resolve: a bad key or value fails before any run."""
    from flexbed.runner import resolve

    seen: dict[tuple[str, Any], str] = {}
    for point in spec.points():
        _, params = resolve(spec.scenario, {**dict(spec.overrides), **point}, spec.duration)
        for key, text in point.items():
            value = getattr(params, key, text)
            other = seen.setdefault((key, repr(value)), text)
            if other != text:
                raise CampaignError(
                    f"--grid {key} gives the same value twice ({other} and {text} are both "
                    f"{value!r}): each point would run twice; list distinct values"
                )


def _validate_metrics(spec: SweepSpec, metrics: Sequence[str]) -> None:
    """``--metrics`` names the scenario's metrics: checked on a two-step run of the base
    parameters, before the grid runs."""
    from flexbed.runner import evaluate, resolve

    if not metrics:
        return
    _, params = resolve(spec.scenario, dict(spec.overrides), spec.duration)
    dt = float(getattr(params, "dt", 0.0) or 0.0)
    probe = evaluate(spec.scenario, dict(spec.overrides), duration=2 * dt if dt else None)
    known = set(probe.metrics)
    if not known:
        return  # the probe could not score: the sweep's own rows will say why
    unknown = [m for m in metrics if m not in known]
    if unknown:
        raise CampaignError(
            f"unknown metric(s) {', '.join(unknown)} for {spec.scenario}; it has: "
            f"{', '.join(sorted(known))}"
        )


@renamed(out_dir="out")
def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    workers: int | None = None,
    backend: Backend = "local",
    address: str | None = None,
    runtime_env: Mapping[str, Any] | None = None,
    metrics: Sequence[str] = (),
    progress: bool = False,
    overwrite: bool = False,
) -> CampaignResult:
    """Run (or resume) the sweep into ``out``; plot ``metrics`` (all when empty).
    ``overwrite``: replace an earlier campaign or sweep there (see :func:`run_campaign`)."""
    _validate_points(spec)
    _validate_metrics(spec, metrics)
    result = run_campaign(
        spec, out, workers=workers, backend=backend, address=address,
        runtime_env=runtime_env, progress=progress, plots=False, overwrite=overwrite,
    )  # fmt: skip
    if result.complete:
        plot_sweep(spec, result.rows, Path(out), _chosen(spec, result.rows, metrics))
        write_sweep_table(spec, result.rows, Path(out) / "sweep_table.md", metrics)
    return result


def _chosen(spec: SweepSpec, rows: list[dict[str, Any]], metrics: Sequence[str]) -> list[str]:
    ok = [r for r in rows if r["status"] == "ok"]
    names = list(metrics) or list(dict.fromkeys(m for r in ok for m in r["metrics"]))
    unknown = [m for m in names if ok and all(m not in r["metrics"] for r in ok)]
    if unknown:
        raise CampaignError(f"unknown metric(s) {', '.join(unknown)} for {spec.scenario}")
    return names


def write_sweep_table(
    spec: SweepSpec, rows: list[dict[str, Any]], path: Path, metrics: Sequence[str] = ()
) -> Path:
    """``sweep_table.md``: per grid point, the mean over its ok seeds of each metric (and the
    min–max over seeds when there are several), plus how many seeds ran ok."""
    names = _chosen(spec, rows, metrics)
    keys = [k for k, _ in spec.grid]
    lines = [
        "| " + " | ".join([*keys, "ok runs", *names]) + " |",
        "|" + "---|" * (len(keys) + 1 + len(names)),
    ]
    for point in spec.points():
        mine = [r for r in rows if r["overrides"] == point]
        ok = [r for r in mine if r["status"] == "ok"]
        cells = [*point.values(), f"{len(ok)}/{spec.seeds}"]
        for m in names:
            ys = [r["metrics"].get(m) for r in ok]
            ys = [float(y) for y in ys if isinstance(y, (int, float)) and math.isfinite(y)]
            if not ys:
                cells.append("–")
            elif len(ys) == 1:
                cells.append(f"{ys[0]:.4g}")
            else:
                cells.append(f"{sum(ys) / len(ys):.4g} [{min(ys):.3g}, {max(ys):.3g}]")
        lines.append("| " + " | ".join(cells) + " |")
    path.write_text("\n".join(lines) + "\n")
    return path


# ----------------------------------------------------------------------------- command line
def add_parser(sub: Any) -> None:
    """Register ``flexbed sweep`` on the CLI's subparsers."""
    sw = sub.add_parser("sweep", help="run a scenario over a parameter grid x seeds (resumable)")
    sw.add_argument("name", help="scenario name (see list)")
    sw.add_argument(
        "--grid", action="append", default=[], metavar="KEY=v1,v2,...",
        help="a swept parameter and its values (repeatable: the full grid is run)",
    )  # fmt: skip
    sw.add_argument("--seeds", type=int, default=1, help="seeds per grid point: seed..seed+N-1")
    sw.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    sw.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
        help="override a scenario parameter in every run (repeatable)",
    )  # fmt: skip
    sw.add_argument("--metrics", help="comma-separated metrics to plot (default: all)")
    sw.add_argument("--duration", type=float, help="simulated time per run [s]")
    sw.add_argument("--workers", type=int, help="parallel workers (default: all CPUs)")
    sw.add_argument("--backend", choices=("local", "ray"), default="local")
    sw.add_argument("--address", help="Ray cluster address (with --backend ray)")
    sw.add_argument("--runtime-env", help="Ray runtime environment as JSON (as for campaign)")
    sw.add_argument("--out", required=True, help="sweep directory (rerun to resume)")
    sw.add_argument(
        "--overwrite", action="store_true",
        help="replace an earlier sweep or campaign in --out instead of resuming or refusing",
    )  # fmt: skip


def command(args: Any) -> int:
    """``flexbed sweep``: run, then print where the table, summary and plots are."""

    from flexbed.overrides import parse_assignments
    from flexbed.studies.campaign import parse_runtime_env

    spec = SweepSpec.of(
        args.name, parse_grid(args.grid), args.seeds, args.seed,
        parse_assignments(args.overrides), args.duration,
    )  # fmt: skip
    metrics = [m.strip() for m in args.metrics.split(",")] if args.metrics else []
    from flexbed.resolve import duration_note_for

    note = duration_note_for(args.name, parse_assignments(args.overrides), args.duration)
    if note:
        print(note)
    try:
        result = run_sweep(
            spec, args.out, workers=args.workers, backend=args.backend, address=args.address,
            runtime_env=parse_runtime_env(args.runtime_env), metrics=metrics, progress=True,
            overwrite=args.overwrite,
        )  # fmt: skip
    except KeyboardInterrupt as exc:  # SIGINT/SIGTERM/SIGHUP: flexbed.errors.report says it
        exc.saved = f"finished runs are saved in {args.out}; rerun the same command to resume"
        raise
    s = result.summary
    counts = ", ".join(f"{n} {k}" for k, n in s["status_counts"].items())
    plots = ", ".join([*(f"sweep_{k}.png" for k, _ in spec.grid), "sweep_table.md"])
    print(f"wrote {result.out} (results.csv, results.jsonl, summary.json, {plots})")
    print(f"  {s['samples_done']} runs ({spec.samples // spec.seeds} points x {spec.seeds} seeds)"
          f": {counts}")  # fmt: skip
    return 0
