"""Monte-Carlo campaigns over a scenario's uncertainty set, on a process pool or on Ray.

A campaign runs the scenario's named corners (once each) and ``samples`` random draws. Random
draw ``i`` gets the seed ``SeedSequence(seed).spawn(samples)[i].generate_state(1)[0]``; its
overrides are ``uncertainty.sample(that seed)`` and the run's own seed is that seed too. Corners
run with ``seed``. A sample's result depends only on the campaign arguments and its id, never on
the worker count, the backend or the completion order.

The output directory holds:

* ``campaign.json`` – the arguments (:class:`CampaignSpec`), resolved base parameters, versions;
* ``results.jsonl`` – one JSON object per finished sample, appended and fsynced row by row in
  completion order (the resume log);
* ``results.csv`` – the same rows sorted by sample id, floats written exactly (``repr``);
* ``summary.json`` – counts, success rate, per-metric quantiles and extremes with their seeds;
* ``histograms.png``, ``sensitivity.png``, ``report.md`` – outcome histograms, outcomes against
  the drawn inputs and a one-page report (:mod:`flexbed.studies.campaign_report`; written once the
  campaign is complete).

Restarting with the same arguments reads ``results.jsonl``, checks ``campaign.json`` and runs
only the missing samples. A sample that diverges or raises is recorded with its error.

Modules by job: :mod:`.campaign_plan` (spec, samples, seeds), :mod:`.campaign_pool` (local
workers), :mod:`.campaign_ray` (Ray), :mod:`.campaign_log` (``campaign.json`` and the resume
log), :mod:`.campaign_table` (``results.csv``, ``summary.json``); this module runs a campaign
and keeps every public name importable from ``flexbed.studies.campaign``.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from flexbed.deprecation import renamed
from flexbed.studies.campaign_log import _append, _open_campaign
from flexbed.studies.campaign_plan import (
    FORMAT,
    Backend,
    CampaignError,
    CampaignResult,
    CampaignSpec,
    Row,
    Sample,
    plan_samples,
    sample_seeds,
    success_criterion,
)
from flexbed.studies.campaign_pool import Task, _run_local, run_sample
from flexbed.studies.campaign_ray import _run_ray, parse_runtime_env
from flexbed.studies.campaign_table import (
    QUANTILES,
    SUCCESS_RULE,
    _scored,
    rerun_command,
    summarize,
    write_table,
)
from flexbed.traces.rundir import claim_output_dir, files_named, remove_if_empty, write_atomic

__all__ = [
    "FORMAT",
    "QUANTILES",
    "SUCCESS_RULE",
    "Backend",
    "CampaignError",
    "CampaignResult",
    "CampaignSpec",
    "Row",
    "Sample",
    "Task",
    "parse_runtime_env",
    "plan_samples",
    "rerun_command",
    "run_campaign",
    "run_sample",
    "sample_seeds",
    "success_criterion",
    "summarize",
    "write_table",
]

# ----------------------------------------------------------------------------- campaign
@renamed(out_dir="out")
def run_campaign(spec: CampaignSpec, out: str | Path, **kwargs: Any) -> CampaignResult:
    """Run (or resume) ``spec`` into ``out_dir``, holding an advisory lock on it (a second
    process on the same directory is refused with :class:`~flexbed.errors.OutputBusyError`);
    the keyword arguments are those of :func:`_run_campaign`, and ``overwrite``.

    ``out_dir`` follows the run-directory rule: a directory holding files that are not this
    campaign's (no ``campaign.json``) is refused unless ``overwrite=True``, which first removes
    an earlier campaign's or sweep's files (and refuses anything else)."""
    out = Path(out)
    overwrite = bool(kwargs.pop("overwrite", False))
    spec.target()  # bad input fails before a directory appears (a campaign needs a set)
    _validate_inputs(spec)
    held, created = claim_output_dir(
        out, overwrite, "campaign", OURS, resumable=lambda d: (d / "campaign.json").exists()
    )
    try:
        return _run_campaign(spec, out, **kwargs)
    except BaseException:
        if created:
            remove_if_empty(out)
        raise
    finally:
        held.release()


#: What a campaign or sweep directory holds (``--overwrite`` removes only these).
OURS = files_named(
    "campaign.json", "campaign.tmp", "results.jsonl", "results.csv", "summary.json", "report.md",
    "sweep_table.md", ".results.csv.tmp", ".summary.json.tmp", patterns=("*.png",),
)  # fmt: skip


def _run_campaign(
    spec: CampaignSpec,
    out_dir: str | Path,
    *,
    workers: int | None = None,
    backend: Backend = "local",
    address: str | None = None,
    runtime_env: Mapping[str, Any] | None = None,
    progress: bool = False,
    limit: int | None = None,
    plots: bool = True,
    task: Task = run_sample,
) -> CampaignResult:
    """Run (or resume) ``spec`` into ``out_dir`` and write the table, summary and plots.

    ``workers`` defaults to the CPU count (local) or the cluster's CPUs (Ray); ``limit`` runs at
    most that many new samples in this call (the rest stay for a restart); ``task`` is the
    per-sample function (module-level, picklable; tests swap it). Ctrl-C stops after saving the
    finished rows and the partial table and summary, then re-raises.
    """
    if backend not in ("local", "ray"):
        raise CampaignError(f"unknown backend '{backend}'; choose local or ray")
    if address is not None and backend != "ray":
        raise CampaignError("--address needs --backend ray")
    if runtime_env is not None and backend != "ray":
        raise CampaignError("--runtime-env needs --backend ray")
    if workers is not None and workers < 1:
        raise CampaignError(f"need --workers >= 1, got {workers}")
    scenario = spec.target()
    plan = spec.plan()
    _validate_inputs(spec)
    out = Path(out_dir)
    done = _open_campaign(spec, out, scenario)
    todo = [s for s in plan if s.id not in done]
    if limit is not None:
        todo = todo[: max(0, limit)]
    crit = success_criterion(scenario)
    bar = None
    if progress and todo:
        from tqdm import tqdm

        bar = tqdm(
            total=len(plan),
            initial=sum(s.id in done for s in plan),
            unit="sample",
            dynamic_ncols=True,
            disable=not sys.stderr.isatty(),
        )
    try:
        if todo:
            n = workers or (os.cpu_count() or 1)
            rows_iter = (
                _run_local(spec, todo, min(n, len(todo)), task)
                if backend == "local"
                else _run_ray(spec, todo, workers, address, task, runtime_env)
            )
            try:
                with (out / "results.jsonl").open("a", encoding="utf-8") as log:
                    for row in rows_iter:
                        _append(log, out / "results.jsonl", row, len(done))
                        done[row["sample"]] = row
                        if bar is not None:
                            bar.update(1)
            finally:
                rows_iter.close()  # stops the workers at once if this ends early
    finally:
        if bar is not None:
            bar.close()
        rows = [_scored(done[s.id], crit) for s in plan if s.id in done]
        summary = summarize(spec, rows, len(plan))
        try:
            write_table(rows, out / "results.csv")
            write_atomic(
                out / "summary.json",
                (json.dumps(summary, indent=2, allow_nan=False) + "\n").encode(),
            )
        except OSError as exc:
            raise CampaignError(
                f"cannot write {exc.filename}: {exc.strerror or exc}; the {len(rows)} finished "
                f"samples are kept in {out / 'results.jsonl'}: free space and rerun the same "
                "command to resume (it rewrites the table and summary)"
            ) from None
        if plots and summary["complete"]:
            from flexbed.studies.campaign_report import write_report

            desc = scenario.uncertainty.description if scenario.uncertainty else ""
            write_report(spec, rows, summary, out, rerun_command, desc)
    return CampaignResult(out, rows, summary, summary["complete"])


def _validate_inputs(spec: CampaignSpec) -> None:
    """Bad ``--set`` keys or values fail here, before any worker starts; a drawn value the
    scenario rejects is recorded as that sample's failure instead."""
    from flexbed.errors import WorkLimitError
    from flexbed.limits import check_work
    from flexbed.plugins import check
    from flexbed.runner import build, resolve

    scenario, params = resolve(spec.scenario, dict(spec.overrides), spec.duration)
    check(spec.scenario, dict(spec.overrides), spec.duration)  # a bad plug-in: one line
    try:
        setup = build(scenario, params, spec.seed, dict(spec.overrides))  # compile errors too
        check_work(setup.duration, setup.plant.model.opt.timestep)
    except WorkLimitError as exc:  # a campaign has no --max-steps: give the advice it takes
        raise WorkLimitError(
            str(exc).replace(", or pass --max-steps N", "").replace(
                "shorten --duration, raise dt", "shorten --duration or raise dt (--set dt=...)"
            )
        ) from None
