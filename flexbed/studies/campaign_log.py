"""A campaign directory's description and resume log: ``campaign.json`` and ``results.jsonl``
(validated row by row, appended and fsynced)."""

from __future__ import annotations

import dataclasses
import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from flexbed.errors import one_line
from flexbed.scenarios import Scenario
from flexbed.studies.campaign_plan import FORMAT, CampaignError, CampaignSpec, Row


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
