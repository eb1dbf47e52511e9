"""``flexbed benchmark``: every entry of the zoo (and any plug-in) on the fixed suite.

The suite (:mod:`flexbed.studies.benchmark_suite`) is run as one campaign per scenario
(:func:`flexbed.studies.campaign.run_campaign`: local process pool or Ray) whose samples are
grade × entry × payload × seed, each scored by :func:`flexbed.studies.benchmark_metrics
.bench_sample`. The output directory holds

* ``results.json``: suite version, flexbed version, the cases and entries, every run's scores
  and, per scenario × grade × entry × metric, the mean and the worst case over payloads and
  seeds; written with sorted keys and no timings, so the same command gives the same bytes;
* ``leaderboard.md`` and ``score_vs_grade.png``, ``score_vs_payload.png``
  (:mod:`flexbed.studies.benchmark_report`);
* ``campaigns/<scenario>/``: the campaigns' own files (``results.jsonl`` with wall times, …);
* ``benchmark.json``: which benchmark this is (suite version, ``quick``, plug-ins) and how far
  it got (``running``, ``complete`` with its files, ``failed`` with where and why). It is the
  directory's marker: a rerun of the same command resumes it, ``--overwrite`` replaces only
  these files, and ``flexbed run --overwrite`` refuses the directory (not a run's).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flexbed.errors import RUN_FAILED, FlexbedError
from flexbed.studies.benchmark_metrics import METRICS, bench_sample
from flexbed.studies.benchmark_suite import GRADES, SUITE_VERSION, Case, suite
from flexbed.studies.campaign import CampaignError, CampaignSpec, Sample, run_campaign
from flexbed.traces.rundir import (
    claim_output_dir,
    files_named,
    remove_if_empty,
    write_atomic,
    write_json_atomic,
)

__all__ = ["BenchmarkSpec", "BenchmarkStopped", "aggregate", "run_benchmark"]

FORMAT = 1


@dataclass(frozen=True)
class BenchmarkSpec(CampaignSpec):
    """A campaign over explicit runs: ``runs[i] = (name, overrides, seed)``."""

    runs: tuple[tuple[str, tuple[tuple[str, str], ...], int], ...] = ()

    def to_json(self) -> dict[str, Any]:
        out = super().to_json()
        out["runs"] = [[n, dict(o), s] for n, o, s in self.runs]
        return out

    def plan(self) -> list[Sample]:
        return [
            Sample(i, "grid", name, seed, dict(ovr))  # type: ignore[arg-type]
            for i, (name, ovr, seed) in enumerate(self.runs)
        ]


def _run_name(case: Case, entry: str, payload: str, seed: int) -> str:
    return f"{case.grade}|{entry}|{case.payload_key}={payload}|seed={seed}"


def scenario_specs(cases: Sequence[Case], duration: float) -> dict[str, BenchmarkSpec]:
    """One campaign per scenario: common overrides as its base, the rest per run."""
    out: dict[str, BenchmarkSpec] = {}
    for scenario in dict.fromkeys(c.scenario for c in cases):
        mine = [c for c in cases if c.scenario == scenario]
        common = set(mine[0].base).intersection(*(set(c.base) for c in mine))
        runs = []
        for case in mine:
            own = tuple(kv for kv in case.base if kv not in common)
            for entry in case.entries:
                for payload in case.payloads:
                    for seed in range(case.seeds):
                        ovr = (*own, *entry.overrides, (case.payload_key, payload))
                        runs.append((_run_name(case, entry.name, payload, seed), ovr, seed))
        base = tuple(sorted(common))
        out[scenario] = BenchmarkSpec(
            scenario, len(runs), 0, False, base, duration, runs=tuple(runs)
        )
    return out


def _mean(xs: list[float]) -> float | None:
    return math.fsum(xs) / len(xs) if xs else None


def aggregate(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Per metric: mean and worst (largest) over the ok runs; counts of runs and failures."""
    ok = [r for r in rows if r["status"] == "ok"]
    out: dict[str, Any] = {
        "runs": len(rows),
        "failed": len(rows) - len(ok),
        "saturated_runs": sum(1 for r in ok if r["metrics"].get("saturated")),
    }
    for m in METRICS:
        vals = [r["metrics"].get(m) for r in ok if m in r["metrics"]]
        if not vals:
            continue
        finite = [float(v) for v in vals if v is not None]
        out[m] = {
            "mean": _mean(finite),
            "worst": max(finite) if finite else None,
            "undefined": len(vals) - len(finite),
        }
    return out


def _versions() -> dict[str, str]:
    from flexbed import __version__

    return {"flexbed": __version__}


#: What a benchmark directory holds (``--overwrite`` removes only these, and PNGs).
MARKER = "benchmark.json"
OURS = files_named(
    MARKER, "results.json", "leaderboard.md", "campaigns", f".{MARKER}.tmp", ".results.json.tmp",
    ".leaderboard.md.tmp", patterns=("*.png", ".*.png.tmp"),
)  # fmt: skip


class BenchmarkStopped(FlexbedError):
    """A benchmark that stopped part-way (exit 1); its ``benchmark.json`` says where."""

    exit_code = RUN_FAILED


def _identity(quick: bool, plugins: Sequence[str]) -> dict[str, Any]:
    """What makes two benchmark commands the same work (a rerun of it resumes)."""
    return {"suite_version": SUITE_VERSION, "quick": quick, "plugins": list(plugins)}


def _same_benchmark(identity: dict[str, Any]):
    def resumable(out: Path) -> bool:
        try:
            record = json.loads((out / MARKER).read_text())
        except (OSError, ValueError):
            return False
        return isinstance(record, dict) and record.get("benchmark") == identity

    return resumable


def _write_marker(out: Path, identity: dict[str, Any], **state: Any) -> None:
    record = {"command": "benchmark", "benchmark": identity, **state}
    write_json_atomic(out / MARKER, record)


def run_benchmark(
    out_dir: str | Path,
    plugins: Sequence[str] = (),
    *,
    quick: bool = False,
    overwrite: bool = False,
    workers: int | None = None,
    backend: str = "local",
    address: str | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Run the suite into ``out_dir`` and write results.json, leaderboard.md and the plots.

    ``out_dir`` follows the run-directory rule (docs/errors.md): new or empty, or the same
    benchmark's (its ``benchmark.json`` names the same suite version, ``quick`` and plug-ins:
    the campaigns resume), or with ``overwrite`` an earlier benchmark's, whose files alone are
    removed; anything else is refused. ``benchmark.json`` records the state: ``running`` (and
    the campaigns complete so far), ``complete`` (with the files written) or ``failed`` (where
    it stopped, and why); a failure raises :class:`BenchmarkStopped` saying so."""
    from flexbed.plugins import load
    from flexbed.studies.benchmark_report import write_report

    plugins = tuple(dict.fromkeys(plugins))
    for spec in plugins:
        load(spec)  # a bad path fails with its one line before anything runs
    cases, duration = suite(quick, plugins)
    specs = scenario_specs(cases, duration)
    out = Path(out_dir)
    identity = _identity(quick, plugins)
    held, created = claim_output_dir(
        out, overwrite, "benchmark", OURS, resumable=_same_benchmark(identity)
    )
    done: list[str] = []
    stage = "start"
    try:
        _write_marker(out, identity, status="running", campaigns_complete=done)
        rows: dict[str, dict[str, Any]] = {}
        for scenario, spec in specs.items():
            stage = f"campaign {scenario}"
            result = run_campaign(
                spec, out / "campaigns" / scenario, workers=workers, backend=backend,
                address=address, progress=progress, plots=False, task=bench_sample,
            )  # fmt: skip
            if not result.complete:
                raise CampaignError(f"benchmark campaign {scenario} did not complete")
            for row in result.rows:
                rows[f"{scenario}|{row['name']}"] = row
            done.append(scenario)
            _write_marker(out, identity, status="running", campaigns_complete=done)
        stage = "results.json"
        results = collect(cases, rows, quick, duration)
        text = json.dumps(results, indent=1, sort_keys=True, allow_nan=False) + "\n"
        write_atomic(out / "results.json", text.encode())
        stage = "the leaderboard and plots"
        write_report(results, out)
        files = sorted(p.name for p in out.iterdir() if p.name != MARKER)
        _write_marker(out, identity, status="complete", campaigns_complete=done, files=files)
    except BaseException as exc:
        where = f"stopped in {stage} ({len(done)} of {len(specs)} campaigns complete)"
        why = str(exc) or type(exc).__name__
        try:
            _write_marker(
                out, identity, status="failed", stopped_in=stage, campaigns_complete=done,
                error=why,
            )  # fmt: skip
        except OSError:
            pass  # the directory cannot be written (a full disk): the message still says it
        if not isinstance(exc, Exception):
            raise  # a signal or an exit: the command line reports it
        raise BenchmarkStopped(
            f"benchmark {where}: {why}; {out / MARKER} records it, rerun the same command to "
            "resume"
        ) from exc
    finally:
        if created and not any(out.iterdir()):
            remove_if_empty(out)
        held.release()
    return results


def collect(
    cases: Sequence[Case], rows: Mapping[str, dict[str, Any]], quick: bool, duration: float
) -> dict[str, Any]:
    """The deterministic content of results.json."""
    runs = []
    scores: dict[str, Any] = {}
    entries: dict[str, Any] = {}
    for case in cases:
        for entry in case.entries:
            entries[entry.name] = {
                "overrides": dict(entry.overrides),
                "observer": entry.observer,
                "plugin": entry.plugin,
            }
            mine = []
            for payload in case.payloads:
                for seed in range(case.seeds):
                    row = rows[f"{case.scenario}|{_run_name(case, entry.name, payload, seed)}"]
                    mine.append(row)
                    runs.append(
                        {
                            "scenario": case.scenario, "grade": case.grade, "entry": entry.name,
                            case.payload_key: float(payload), "seed": seed,
                            "status": row["status"], "error": row["error"],
                            "metrics": row["metrics"],
                        }
                    )  # fmt: skip
            scores.setdefault(case.scenario, {}).setdefault(case.grade, {})[entry.name] = aggregate(
                mine
            )
    return {
        "format": FORMAT,
        "suite_version": SUITE_VERSION,
        "versions": _versions(),
        "quick": quick,
        "duration": duration,
        "grades": {g.name: {"overrides": dict(g.overrides), "description": g.description}
                   for g in GRADES},
        "cases": [
            {"scenario": c.scenario, "grade": c.grade, "base": dict(c.base),
             "payload_key": c.payload_key, "payloads": [float(p) for p in c.payloads],
             "seeds": c.seeds}
            for c in cases
        ],
        "entries": entries,
        "metrics": dict(METRICS),
        "runs": runs,
        "scores": scores,
    }  # fmt: skip
