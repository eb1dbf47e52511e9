"""Running a campaign's samples on Ray (a local instance or a cluster)."""

from __future__ import annotations

import json
import socket
from collections.abc import Iterator, Mapping
from typing import Any

from flexbed.studies.campaign_plan import CampaignError, CampaignSpec, Row, Sample
from flexbed.studies.campaign_pool import Task, _died_row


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
