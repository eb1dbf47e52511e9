"""Golden regression data: a downsampled trace plus metrics for every paper scenario.

``tests/golden/<scenario>.npz`` holds, every ``stride``-th row, the groups in
:data:`GROUPS`; ``tests/golden/<scenario>.json`` holds the metrics and the per-signal
tolerances. Regenerate with ``python tools/regenerate_golden.py`` after an intended change.

Tolerance per channel: ``atol = RTOL · max(|signal|)`` (plus a floor for all-zero signals).
Runs are deterministic on one machine (bit-identical); the slack covers other BLAS/libm builds.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np

from . import scenarios
from .recording import Trajectory
from .runner import run_scenario

__all__ = ["GOLDEN_DIR", "GROUPS", "RTOL", "compare_golden", "paper_scenarios", "write_golden"]

GOLDEN_DIR = Path(__file__).resolve().parent.parent / "tests" / "golden"
GROUPS = ("plant/sensors", "controller/command", "controller/internals", "hysteresis/segment")
RTOL = 1e-6
ROWS = 500


def paper_scenarios() -> list[str]:
    return [n for n in scenarios.names() if "paper" in scenarios.get(n).tags]


def _run(name: str) -> tuple[Trajectory, dict]:
    with tempfile.TemporaryDirectory(prefix="flexbed-golden-") as tmp:
        result = run_scenario(name, {}, seed=0, out_dir=Path(tmp))
    return result.trajectory, dict(result.metrics or {})


def _sample(traj: Trajectory) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    stride = max(1, len(traj) // ROWS)
    rows = np.arange(0, len(traj), stride)
    out = {}
    for g in GROUPS:
        if g in traj.groups:
            for j, name in enumerate(traj.groups[g]):
                out[f"{g}/{name}"] = traj.values[g][rows, j]
    return traj.time[rows], out


def write_golden(name: str, directory: Path = GOLDEN_DIR) -> Path:
    traj, metrics = _run(name)
    t, channels = _sample(traj)
    directory.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(directory / f"{name}.npz", time=t, **channels)
    tolerances = {k: RTOL * max(float(np.max(np.abs(v))), 1e-3) for k, v in channels.items()}
    doc = {"scenario": name, "metrics": metrics, "tolerances": tolerances, "rtol": RTOL}
    path = directory / f"{name}.json"
    path.write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n")
    return path


def compare_golden(name: str, directory: Path = GOLDEN_DIR) -> list[str]:
    """Run ``name`` and list every channel or metric outside its golden tolerance."""
    doc = json.loads((directory / f"{name}.json").read_text())
    stored = np.load(directory / f"{name}.npz")
    traj, metrics = _run(name)
    t, channels = _sample(traj)
    problems = []
    if len(t) != len(stored["time"]) or not np.array_equal(t, stored["time"]):
        return [f"{name}: time grid changed ({len(t)} vs {len(stored['time'])} rows)"]
    for key, tol in doc["tolerances"].items():
        if key not in channels:
            problems.append(f"{name}: channel {key} is no longer recorded")
            continue
        dev = float(np.max(np.abs(channels[key] - stored[key])))
        if not dev <= tol:
            problems.append(f"{name}: {key} deviates by {dev:.3e} > {tol:.3e}")
    for key, ref in doc["metrics"].items():
        new = metrics.get(key)
        if ref is None or new is None:
            if (ref is None) != (new is None):
                problems.append(f"{name}: metric {key} = {new}, golden {ref}")
        elif abs(new - ref) > RTOL * max(abs(ref), 1e-3):
            problems.append(f"{name}: metric {key} = {new:.9g}, golden {ref:.9g}")
    return problems
