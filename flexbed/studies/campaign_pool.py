"""Running a campaign's samples on a local process pool: the per-sample task, workers that die
with their campaign, and the re-run of the samples of a broken pool."""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import functools
import multiprocessing
import os
import signal
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager

from flexbed import signals
from flexbed.studies.campaign_plan import CampaignError, CampaignSpec, Row, Sample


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


def sample_row(sample: Sample, status: str, error: str | None, metrics, wall_s: float) -> Row:
    """The result row of one sample (one line of ``results.jsonl``)."""
    return {
        "sample": sample.id,
        "kind": sample.kind,
        "name": sample.name,
        "seed": sample.seed,
        "overrides": dict(sample.overrides),
        "status": status,
        "error": error,
        "metrics": metrics,
        "wall_s": wall_s,
    }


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
    return sample_row(sample, status, error, metrics, time.perf_counter() - t0)


def _died_row(scenario: str, sample: Sample, why: str) -> Row:
    error = f"worker process died running {scenario} ({why})"
    return {**sample_row(sample, "failed", error, {}, 0.0), "wall_s": None}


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
