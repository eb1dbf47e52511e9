"""pytest plugin (installed with flexbed, entry point ``pytest11``): regression tests of a
controller on flexbed's scenarios, stored with ``pytest-regressions``.

Fixtures:

* ``flexbed_run`` – :func:`flexbed.run` (in memory unless ``out`` is given);
* ``flexbed_regression`` – a :class:`FlexbedRegression`: ``check(result)`` compares a run's
  downsampled signals and its metrics with the ``.npz`` stored next to the test
  (``<test dir>/<test module>/<basename>.npz``, pytest-regressions' ``ndarrays_regression``);
  ``run_and_check(scenario, controller=..., ...)`` does both.

Stored: ``time`` and every channel of ``groups`` at every ``stride``-th row
(``stride = max(1, rows_run // rows)``), and each metric as ``metrics/<name>`` (NaN for
undefined). Tolerance per signal ``s``: ``|new − stored| ≤ rtol · max(max|s|, floor)`` (absolute,
scaled by the signal's own peak, so a signal that is small everywhere is not held to a looser
relative bound near its zeros); the same for each metric with its own value. ``time`` must match
exactly. ``tolerances={"plant/sensors/link_angle": {"atol": 1e-4}}`` overrides a key.

Accept an intended change with ``pytest --force-regen`` (rewrites the failing files) and commit
them. Needs ``pytest-regressions`` (``pip install 'flexbed[pytest]'``).

Stored data stay valid when flexbed adds keys (a new metric, a new channel of a stored group):
only the keys of the stored file are compared, and the new ones are reported as one
:class:`NewRegressionKeys` warning (``--force-regen`` stores them). A stored key that the run
no longer has still fails.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from flexbed.traces.channels import COMMAND_GROUP

__all__ = [
    "DEFAULT_GROUPS",
    "FlexbedRegression",
    "NewRegressionKeys",
    "regression_data",
    "regression_tolerances",
]


class NewRegressionKeys(UserWarning):
    """A run has keys (metrics, channels) the stored regression data predate: not compared."""

#: The groups stored by default: what the controller saw, what it did and what it computed.
DEFAULT_GROUPS = ("plant/sensors", COMMAND_GROUP, "controller/internals")
RTOL = 1e-6
FLOOR = 1e-3
ROWS = 500


def regression_data(
    result: Any, groups: Iterable[str] = DEFAULT_GROUPS, rows: int = ROWS
) -> dict[str, np.ndarray]:
    """A run's stored form: ``time``, each channel of ``groups`` downsampled, each metric."""
    groups = tuple(groups)
    stride = max(1, len(result.time) // rows)
    pick = np.arange(0, len(result.time), stride)
    data = {"time": np.asarray(result.time)[pick]}
    for key, values in result.signals.items():
        if key.rsplit("/", 1)[0] in groups:
            data[key] = np.asarray(values, dtype=float)[pick]
    for name, value in result.metrics.items():
        data[f"metrics/{name}"] = np.array(math.nan if value is None else float(value))
    return data


def regression_tolerances(
    data: Mapping[str, np.ndarray], rtol: float = RTOL, floor: float = FLOOR
) -> dict[str, dict[str, float]]:
    """``atol = rtol · max(max|value|, floor)`` per key (``rtol`` of numpy's isclose zero);
    ``time`` exact."""
    out = {"time": {"atol": 0.0, "rtol": 0.0}}
    for key, values in data.items():
        if key != "time":
            finite = np.abs(values[np.isfinite(values)])
            peak = float(finite.max(initial=0.0))
            out[key] = {"atol": rtol * max(peak, floor), "rtol": 0.0}
    return out


class FlexbedRegression:
    """Compare flexbed runs with data stored by ``ndarrays_regression``."""

    def __init__(self, ndarrays_regression: Any) -> None:
        self._nd = ndarrays_regression

    def check(
        self,
        result: Any,
        *,
        groups: Iterable[str] = DEFAULT_GROUPS,
        rows: int = ROWS,
        rtol: float = RTOL,
        floor: float = FLOOR,
        tolerances: Mapping[str, Mapping[str, float]] | None = None,
        basename: str | None = None,
        fullpath: str | Path | None = None,
    ) -> None:
        """Fail if ``result`` (a :class:`flexbed.api.Result`) differs from the stored data."""
        __tracebackhide__ = True
        if not result.ok:
            pytest.fail(f"flexbed run of {result.scenario} ended {result.status}: {result.error}")
        for what, value in (("rtol", rtol), ("floor", floor)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                from flexbed.errors import InvalidParameterError  # a ValueError

                raise InvalidParameterError(f"need a finite {what} >= 0, got {value!r}")
        data = regression_data(result, groups, rows)
        stored = self._stored_keys(basename, fullpath)
        if stored is not None and not self._regenerating():
            new = sorted(k for k in data if k not in stored)
            if new:
                import warnings

                warnings.warn(
                    NewRegressionKeys(
                        f"flexbed: {len(new)} key(s) not in the stored regression data, not "
                        f"compared: {', '.join(new)} (pytest --force-regen stores them)"
                    ),
                    stacklevel=2,
                )
                data = {k: v for k, v in data.items() if k in stored}
        tol = regression_tolerances(data, rtol, floor)
        for key, given in (tolerances or {}).items():
            tol[key] = {"atol": 0.0, "rtol": 0.0, **given}
        self._nd.check(data, basename=basename, fullpath=fullpath, tolerances=tol)

    def _regenerating(self) -> bool:
        config = self._nd.request.config
        return bool(config.getoption("force_regen") or config.getoption("regen_all"))

    def _stored_keys(self, basename: str | None, fullpath: str | Path | None) -> set[str] | None:
        """The keys of the stored ``.npz`` this check compares with (None: none stored yet, or
        pytest-regressions resolves paths differently)."""
        try:
            from pytest_regressions.common import resolve_check_paths

            paths = resolve_check_paths(
                datadir=self._nd.datadir, original_datadir=self._nd.original_datadir,
                request=self._nd.request, extension=".npz", basename=basename, fullpath=fullpath,
            )  # fmt: skip
            if not Path(paths.expected).is_file():
                return None
            with np.load(paths.expected) as stored:
                return set(stored.files)
        except (ImportError, AttributeError, TypeError, OSError, ValueError):
            return None

    def run_and_check(
        self,
        scenario: str,
        *,
        controller: Any = None,
        overrides: Mapping[str, Any] | None = None,
        duration: float | None = None,
        seed: int = 0,
        **check: Any,
    ) -> Any:
        """Run ``scenario`` (with the plug-in ``controller``) in memory and :meth:`check` it."""
        __tracebackhide__ = True
        from flexbed.api import run

        result = run(scenario, overrides, controller, duration, seed)
        self.check(result, **check)
        return result


@pytest.fixture
def flexbed_run():
    """:func:`flexbed.run`."""
    from flexbed.api import run

    return run


@pytest.fixture
def flexbed_regression(request: pytest.FixtureRequest) -> FlexbedRegression:
    """A :class:`FlexbedRegression` storing its data next to the requesting test."""
    try:
        nd = request.getfixturevalue("ndarrays_regression")
    except pytest.FixtureLookupError:
        pytest.fail(
            "flexbed_regression needs pytest-regressions: pip install 'flexbed[pytest]'",
            pytrace=False,
        )
    return FlexbedRegression(nd)
