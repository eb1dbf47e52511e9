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
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import csv
import dataclasses
import functools
import io
import json
import math
import multiprocessing
import os
import shlex
import signal
import socket
import sys
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from flexbed import scenarios, signals
from flexbed.deprecation import deprecated_alias, renamed
from flexbed.errors import FlexbedError, one_line
from flexbed.scenarios import Metrics, Scenario
from flexbed.traces.rundir import (
    claim_output_dir,
    files_named,
    remove_if_empty,
    write_atomic,
)

__all__ = [
    "CampaignError",
    "CampaignResult",
    "CampaignSpec",
    "Sample",
    "plan_samples",
    "run_campaign",
    "sample_seeds",
]

FORMAT = 1
QUANTILES = (0.0, 0.05, 0.5, 0.95, 1.0)
SUCCESS_RULE = (
    "status ok and the scenario's success criterion holds; without a criterion, status ok "
    "and every metric a finite number or null (null: undefined, e.g. never settled)"
)
Backend = Literal["local", "ray"]
Row = dict[str, Any]


class CampaignError(FlexbedError, ValueError):
    """Bad campaign arguments, or an output directory holding a different campaign."""


@dataclass(frozen=True)
class CampaignSpec:
    """Everything that determines a campaign's results (workers and backend do not)."""

    scenario: str
    samples: int
    seed: int = 0
    corners: bool = True
    overrides: tuple[tuple[str, str], ...] = ()
    duration: float | None = None

    def __post_init__(self) -> None:
        if self.samples < 1:
            raise CampaignError(f"need --samples >= 1, got {self.samples}")
        if self.duration is not None and not (math.isfinite(self.duration) and self.duration > 0):
            raise CampaignError(f"need --duration > 0, got {self.duration}")
        object.__setattr__(self, "overrides", tuple(sorted(dict(self.overrides).items())))

    def to_json(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["overrides"] = dict(self.overrides)
        return out

    def target(self) -> Scenario:
        """The scenario this campaign runs (it needs an uncertainty set)."""
        return _scenario_with_uncertainty(self.scenario)

    def plan(self) -> list[Sample]:
        """The samples, in id order (see :func:`plan_samples`; a sweep plans its grid)."""
        return plan_samples(self)


@dataclass(frozen=True)
class Sample:
    """One run of a campaign: ``id`` (corners first), ``kind``, ``name``, seed and overrides."""

    id: int
    kind: Literal["corner", "random"]
    name: str
    seed: int
    overrides: Mapping[str, str]


@dataclass(frozen=True)
class CampaignResult:
    out: Path
    rows: list[Row]
    summary: dict[str, Any]
    complete: bool

    out_dir = deprecated_alias("out", "out_dir")


def _scenario_with_uncertainty(name: str) -> Scenario:
    scenario = scenarios.get(name)
    if scenario.uncertainty is None:
        with_set = [n for n in scenarios.names() if scenarios.get(n).uncertainty is not None]
        raise CampaignError(
            f"scenario '{name}' has no uncertainty set to sample; "
            f"scenarios with one: {', '.join(with_set) or 'none'}"
        )
    return scenario


def sample_seeds(seed: int, n: int) -> list[int]:
    """One int seed per random draw, spawned from ``SeedSequence(seed)``."""
    return [int(child.generate_state(1)[0]) for child in np.random.SeedSequence(seed).spawn(n)]


def plan_samples(spec: CampaignSpec) -> list[Sample]:
    """The campaign's samples in id order: the corners (if on), then the random draws."""
    unc = _scenario_with_uncertainty(spec.scenario).uncertainty
    assert unc is not None
    out: list[Sample] = []
    if spec.corners:
        for name, overrides in unc.corners.items():
            out.append(Sample(len(out), "corner", name, spec.seed, dict(overrides)))
    for i, s in enumerate(sample_seeds(spec.seed, spec.samples)):
        out.append(Sample(len(out), "random", f"random-{i}", s, dict(unc.sample(s))))
    return out


def success_criterion(scenario: Scenario) -> Callable[[Metrics], bool] | None:
    """The scenario's own success test, if it defines one (``success`` on it or its set)."""
    crit = getattr(scenario, "success", None) or getattr(scenario.uncertainty, "success", None)
    return crit if callable(crit) else None


def _finite_or_null(v: Any) -> bool:
    return v is None or (isinstance(v, (int, float)) and math.isfinite(v))


# ----------------------------------------------------------------------------- workers
def _worker_init(parent: int | None = None) -> None:
    """Leave Ctrl-C to the parent (it cancels and saves), let SIGTERM end the worker, watch
    the parent (a worker whose campaign died, e.g. by ``kill -9``, exits within
    :data:`PARENT_POLL_S`), and import the simulation stack once."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if parent is not None:
        import threading

        def watch() -> None:
            while os.getppid() == parent:
                time.sleep(PARENT_POLL_S)
            os._exit(1)  # the campaign is gone: nobody will read this worker's result

        threading.Thread(target=watch, name="flexbed-parent-watch", daemon=True).start()
    from flexbed import runner  # noqa: F401


#: How often a campaign worker checks that its parent is alive [s].
PARENT_POLL_S = 0.5
#: How long a stopping campaign waits for a terminated worker before killing it [s].
STOP_GRACE_S = 2.0


def _stop_workers(pool: cf.ProcessPoolExecutor) -> None:
    """End a pool at once (a signal, an error in the parent): SIGTERM every worker, SIGKILL
    the ones still alive after :data:`STOP_GRACE_S`; never waits on a sample in flight (a
    plug-in that blocks would hold the campaign for ever)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    deadline = time.monotonic() + STOP_GRACE_S
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(max(0.0, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()
                p.join(1.0)
    with contextlib.suppress(Exception):
        pool.shutdown(wait=False, cancel_futures=True)


def run_sample(
    scenario: str,
    base: Mapping[str, str],
    sample: Sample,
    duration: float | None,
) -> Row:
    """Run one sample in this process and return its result row (never raises on failure)."""
    from flexbed.runner import evaluate

    t0 = time.perf_counter()
    try:
        ev = evaluate(scenario, {**base, **sample.overrides}, seed=sample.seed, duration=duration)
        status, error, metrics = ev.status, ev.error, ev.metrics
    except Exception as exc:  # a drawn value the scenario rejects, or a build error
        status, error, metrics = "failed", f"{type(exc).__name__}: {exc}", {}
    return {
        "sample": sample.id,
        "kind": sample.kind,
        "name": sample.name,
        "seed": sample.seed,
        "overrides": dict(sample.overrides),
        "status": status,
        "error": error,
        "metrics": metrics,
        "wall_s": time.perf_counter() - t0,
    }


def _died_row(scenario: str, sample: Sample, why: str) -> Row:
    return {
        "sample": sample.id,
        "kind": sample.kind,
        "name": sample.name,
        "seed": sample.seed,
        "overrides": dict(sample.overrides),
        "status": "failed",
        "error": f"worker process died running {scenario} ({why})",
        "metrics": {},
        "wall_s": None,
    }


Task = Callable[[str, Mapping[str, str], Sample, "float | None"], Row]


#: Thread pools of the numerical libraries, one thread each in a worker (unless set by the
#: user): the workers already use every core, and idle BLAS threads spin on them.
_ONE_THREAD = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


@contextmanager
def _single_threaded_children() -> Iterator[None]:
    """Processes spawned within the block start with one BLAS/OpenMP thread each."""
    added = [k for k in _ONE_THREAD if k not in os.environ]
    os.environ.update({k: "1" for k in added})
    try:
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)


def _run_local(spec: CampaignSpec, todo: list[Sample], workers: int, task: Task) -> Iterator[Row]:
    """Rows as samples finish on a spawn-context process pool (one sample per process at once).

    A worker that dies breaks the pool: the samples then in flight are re-run one at a time in
    a fresh single-worker pool, so the one that kills its process is recorded as failed. Workers
    that die before any sample has finished abort the campaign instead (a start-up failure).
    """
    with _single_threaded_children():
        yield from _run_pool(spec, todo, workers, task)


def _run_pool(spec: CampaignSpec, todo: list[Sample], workers: int, task: Task) -> Iterator[Row]:
    ctx = multiprocessing.get_context("spawn")
    base = dict(spec.overrides)
    queue = list(reversed(todo))
    window = 2 * workers
    finished = 0
    init = functools.partial(_worker_init, os.getpid())
    while queue:
        suspects: list[Sample] = []
        pool = cf.ProcessPoolExecutor(workers, mp_context=ctx, initializer=init)
        stopped = True
        try:
            inflight: dict[cf.Future[Row], Sample] = {}
            broken = False
            while (queue or inflight) and not broken:
                while queue and len(inflight) < window:
                    s = queue.pop()
                    try:
                        # submit may spawn a worker: a signal must not cut that in half (the
                        # child would die reading its start-up data and print a traceback)
                        with signals.deferred():
                            future = pool.submit(task, spec.scenario, base, s, spec.duration)
                        inflight[future] = s
                    except cf.process.BrokenProcessPool:
                        queue.append(s)
                        broken = True
                        break
                if broken:
                    break
                done, _ = cf.wait(inflight, return_when=cf.FIRST_COMPLETED)
                for fut in done:
                    s = inflight.pop(fut)
                    try:
                        row = fut.result()
                    except cf.process.BrokenProcessPool:
                        suspects.append(s)
                        broken = True
                    else:
                        finished += 1
                        yield row
            if broken:
                suspects += list(inflight.values())
            stopped = False
        finally:
            if stopped:  # a signal or an error: do not wait for the samples in flight
                _stop_workers(pool)
            else:
                pool.shutdown(wait=True, cancel_futures=True)
        for s in sorted(suspects, key=lambda s: s.id):
            solo = cf.ProcessPoolExecutor(1, mp_context=ctx, initializer=init)
            try:
                try:
                    with signals.deferred():
                        future = solo.submit(task, spec.scenario, base, s, spec.duration)
                    row = future.result()
                except cf.process.BrokenProcessPool as exc:
                    if not finished:
                        raise CampaignError(
                            "worker processes die before finishing any sample (does flexbed "
                            "import in a fresh process? a script that calls run_campaign needs "
                            "an `if __name__ == '__main__':` guard); nothing was recorded"
                        ) from None
                    row = _died_row(spec.scenario, s, str(exc) or "pool broken")
            except BaseException:
                _stop_workers(solo)
                raise
            solo.shutdown(wait=True)
            finished += 1
            yield row


def _run_ray(
    spec: CampaignSpec,
    todo: list[Sample],
    workers: int | None,
    address: str | None,
    task: Task,
    runtime_env: Mapping[str, Any] | None = None,
) -> Iterator[Row]:
    """Rows as samples finish on Ray (a local instance, or the cluster at ``address``), every
    task in the Ray ``runtime_env`` if one is given."""
    try:
        import ray
    except ImportError:
        raise CampaignError(
            "the ray backend needs ray: pip install 'flexbed[ray]' (or use --backend local)"
        ) from None
    started = not ray.is_initialized()
    if started:
        _check_reachable(address)
        try:
            ray.init(
                address=address,
                include_dashboard=False,
                log_to_driver=False,
                runtime_env=dict(runtime_env) if runtime_env else None,
            )
        except (ConnectionError, ValueError, RuntimeError, TypeError) as exc:
            what = " with --runtime-env" if runtime_env else ""
            raise CampaignError(
                f"cannot connect to Ray at {address or 'local'}{what}: {exc}"
            ) from None
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(task)
        window = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        base = dict(spec.overrides)
        queue = list(reversed(todo))
        inflight: dict[Any, Sample] = {}
        while queue or inflight:
            while queue and len(inflight) < window:
                s = queue.pop()
                inflight[remote.remote(spec.scenario, base, s, spec.duration)] = s
            ready, _ = ray.wait(list(inflight), num_returns=1)
            for ref in ready:
                s = inflight.pop(ref)
                try:
                    yield ray.get(ref)
                except ray.exceptions.RayError as exc:  # worker crash, OOM kill, node loss
                    yield _died_row(spec.scenario, s, type(exc).__name__)
    finally:
        if started:
            ray.shutdown()


def parse_runtime_env(text: str | None) -> dict[str, Any] | None:
    """``--runtime-env JSON``: a Ray runtime environment, e.g. ``{"working_dir": "."}``."""
    if text is None:
        return None
    try:
        env = json.loads(text)
    except json.JSONDecodeError as exc:
        raise CampaignError(f"--runtime-env is not valid JSON ({exc}): {text!r}") from None
    if not isinstance(env, dict):
        raise CampaignError(
            f'--runtime-env must be a JSON object such as {{"working_dir": "."}}, got {text!r}'
        )
    return env


def _check_reachable(address: str | None) -> None:
    """Fail fast on a ``HOST:PORT`` where nothing listens (``ray.init`` would retry for
    minutes); ``auto``, ``local``, ``ray://`` and ``RAY_ADDRESS`` are left to Ray."""
    host, _, port = (address or "").rpartition(":")
    if not host or "://" in host or not port.isdigit():
        return
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=10).close()
    except OSError as exc:
        raise CampaignError(
            f"cannot connect to Ray at {address}: {exc.strerror or exc} (is a head node "
            f"started there with `ray start --head --port {port}`?)"
        ) from None


# ----------------------------------------------------------------------------- files
def _read_log(path: Path) -> dict[int, Row]:
    """Finished rows by sample id; a torn last line (killed mid-write) is cut off."""
    if not path.exists():
        return {}
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        with path.open("r+b") as f:
            f.truncate(cut)
        data = data[:cut]
    rows: dict[int, Row] = {}
    for number, line in enumerate(data.splitlines(), start=1):
        if line.strip():
            try:
                row = json.loads(line)
                _check_row(row)
                rows.setdefault(int(row["sample"]), row)
            except (ValueError, KeyError, TypeError) as exc:
                raise CampaignError(
                    f"{path} line {number} is not a result row ({one_line(exc)}); delete that "
                    "line to rerun its sample, or choose another --out"
                ) from None
    return rows


#: The statuses a result row can have.
STATUSES = ("ok", "diverged", "failed")


def _check_row(row: Any) -> None:
    """A result row as :func:`run_sample` writes it (``ValueError`` naming what is wrong)."""
    if not isinstance(row, dict):
        raise ValueError(f"a {type(row).__name__}, not an object")
    kinds = {"sample": int, "kind": str, "name": str, "seed": int, "overrides": dict,
             "status": str, "metrics": dict}  # fmt: skip
    for key, kind in kinds.items():
        if key not in row:
            raise ValueError(f'no "{key}"')
        value = row[key]
        if isinstance(value, bool) or not isinstance(value, kind):
            raise ValueError(f'"{key}" is {value!r}, not {kind.__name__}')
    if row["status"] not in STATUSES:
        raise ValueError(f'"status" is {row["status"]!r}, not one of {", ".join(STATUSES)}')
    for name, value in row["metrics"].items():
        if not (value is None or isinstance(value, (int, float))):
            raise ValueError(f'metric "{name}" is {value!r}, not a number or null')


def _open_campaign(spec: CampaignSpec, out: Path, scenario: Scenario) -> dict[int, Row]:
    """Create ``out`` with ``campaign.json``, or check that it holds this same campaign."""
    from flexbed.plugins import plugin_changed, plugin_record
    from flexbed.runner import resolve, versions

    meta_path = out / "campaign.json"
    if meta_path.exists():
        try:
            stored = json.loads(meta_path.read_text()).get("spec")
        except (ValueError, AttributeError) as exc:
            raise CampaignError(
                f"{meta_path} is not a campaign description ({one_line(exc)}); choose another "
                "--out"
            ) from None
        if stored != spec.to_json():
            diff = [
                f"{k}: {stored.get(k)!r} there, {v!r} now"
                for k, v in spec.to_json().items()
                if not isinstance(stored, dict) or stored.get(k) != v
            ]
            raise CampaignError(
                f"{out} holds a different campaign ({'; '.join(diff)}); "
                "rerun with its arguments to resume, pass --overwrite to replace it, or choose "
                "another --out"
            )
        plugin_changed(json.loads(meta_path.read_text()), out)
        return _read_log(out / "results.jsonl")
    if (out / "results.jsonl").exists():
        raise CampaignError(f"{out} has results.jsonl but no campaign.json; choose another --out")
    _, params = resolve(spec.scenario, dict(spec.overrides), spec.duration)
    try:
        out.mkdir(parents=True, exist_ok=True)
        meta = {
            "format": FORMAT,
            "spec": spec.to_json(),
            "uncertainty": scenario.uncertainty.description if scenario.uncertainty else "",
            "parameters": dataclasses.asdict(params),
            "versions": versions(),
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            **plugin_record(dict(spec.overrides)),
        }
        tmp = meta_path.with_suffix(".tmp")
        tmp.write_text(json.dumps(meta, indent=2, default=str) + "\n")
        tmp.replace(meta_path)
        (out / "results.jsonl").touch()  # a campaign stopped before its first row has one too
    except OSError as exc:
        raise CampaignError(
            f"cannot write to output directory {out}: {exc.strerror or exc}; choose another --out"
        ) from None
    return {}


def _csv_value(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def write_table(rows: list[Row], path: Path) -> None:
    """``results.csv``: one row per sample in id order; ``set.<key>`` columns for the draws."""
    keys: dict[str, None] = {}
    mets: dict[str, None] = {}
    for r in rows:
        keys.update(dict.fromkeys(r["overrides"]))
        mets.update(dict.fromkeys(r["metrics"]))
    head = ["sample", "kind", "name", "seed", "status", "success", "error"]
    f = io.StringIO()
    w = csv.writer(f, lineterminator="\n")
    w.writerow(head + [f"set.{k}" for k in keys] + list(mets))
    for r in rows:
        w.writerow(
            [_csv_value(r[h]) for h in head]
            + [r["overrides"].get(k, "") for k in keys]
            + [_csv_value(r["metrics"].get(m)) for m in mets]
        )
    write_atomic(path, f.getvalue().encode())


def rerun_command(spec: CampaignSpec, row: Row) -> str:
    """The ``flexbed run`` command that reproduces one sample with its trace."""
    parts = ["flexbed", "run", spec.scenario, "--seed", str(row["seed"])]
    for k, v in {**dict(spec.overrides), **row["overrides"]}.items():
        parts += ["--set", f"{k}={v}"]
    if spec.duration is not None:
        parts += ["--duration", repr(spec.duration)]
    return shlex.join(parts)


def summarize(spec: CampaignSpec, rows: list[Row], total: int) -> dict[str, Any]:
    """Counts, success rate, per-metric quantiles and extremes (with seeds and rerun commands)."""
    statuses: dict[str, int] = {}
    for r in rows:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    n_ok = sum(r["success"] for r in rows)

    def ref(r: Row, value: float) -> dict[str, Any]:
        return {
            "value": value,
            "sample": r["sample"],
            "name": r["name"],
            "seed": r["seed"],
            "overrides": r["overrides"],
            "rerun": rerun_command(spec, r),
        }

    metrics: dict[str, Any] = {}
    names: dict[str, None] = {}
    for r in rows:
        names.update(dict.fromkeys(r["metrics"]))
    for m in names:
        vals = [(r, r["metrics"].get(m)) for r in rows if r["status"] == "ok"]
        finite = [(r, float(v)) for r, v in vals if v is not None and math.isfinite(v)]
        entry: dict[str, Any] = {"n": len(finite), "undefined": len(vals) - len(finite)}
        if finite:
            xs = np.array([v for _, v in finite])
            q = np.quantile(xs, QUANTILES)
            entry["quantiles"] = {
                f"{round(p * 100)}%": float(x) for p, x in zip(QUANTILES, q, strict=True)
            }
            entry["mean"] = float(xs.mean())
            entry["min"] = ref(*min(finite, key=lambda t: (t[1], t[0]["sample"])))
            entry["max"] = ref(*max(finite, key=lambda t: (t[1], -t[0]["sample"])))
            entry["worst"] = ref(*max(finite, key=lambda t: (abs(t[1]), -t[0]["sample"])))
        metrics[m] = entry
    failures = [
        {**ref(r, math.nan), "status": r["status"], "error": r["error"]}
        for r in rows
        if r["status"] != "ok"
    ]
    for f in failures:
        del f["value"]
    return {
        "scenario": spec.scenario,
        "complete": len(rows) == total,
        "samples_total": total,
        "samples_done": len(rows),
        "corners": sum(r["kind"] == "corner" for r in rows),
        "random": sum(r["kind"] == "random" for r in rows),
        "status_counts": dict(sorted(statuses.items())),
        "success": n_ok,
        "success_rate": n_ok / len(rows) if rows else None,
        "success_rule": SUCCESS_RULE,
        "worst_rule": "worst = largest |value| (errors, peaks, times); min and max also given",
        "failures": failures,
        "metrics": metrics,
    }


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


def _append(log, path: Path, row: Row, kept: int) -> None:
    """Append ``row`` to the resume log and fsync it; on a write error (a full disk) the torn
    line is cut off again and a :class:`CampaignError` says what is kept."""
    start = log.tell()
    try:
        log.write(json.dumps(row, allow_nan=False, default=_plain) + "\n")
        log.flush()
        os.fsync(log.fileno())
    except OSError as exc:
        try:
            log.truncate(start)
        except OSError:
            pass  # a torn last line is cut off when the log is next read
        raise CampaignError(
            f"cannot write {path}: {exc.strerror or exc}; the {kept} samples finished before "
            "are kept there: free space and rerun the same command to resume"
        ) from None


def _plain(o: Any) -> Any:
    """numpy scalars in metrics as plain numbers."""
    return o.item() if isinstance(o, np.generic) else str(o)


def _scored(row: Row, crit: Callable[[Metrics], bool] | None) -> Row:
    ok = row["status"] == "ok" and bool(row["metrics"])
    if ok and crit is not None:
        ok = bool(crit(row["metrics"]))
    elif ok:
        ok = all(_finite_or_null(v) for v in row["metrics"].values())
    return {**row, "success": ok}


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
