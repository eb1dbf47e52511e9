"""Golden regression data of flexbed's own paper scenarios: what is stored and how closely.

``tests/test_golden.py`` runs every paper scenario and compares it, through the pytest plugin's
``flexbed_regression`` fixture (:mod:`flexbed.pytest_plugin`, on pytest-regressions), with
``tests/test_golden/<scenario>.npz``: the groups in :data:`GROUPS` every ``stride``-th row
(about :data:`ROWS` rows) and the metrics. Tolerance per channel and metric:
``atol = RTOL · max(max|value|, 1e-3)``. Runs are deterministic on one machine (bit-identical);
the slack covers other BLAS/libm builds.

The data live in the source tree only, never in an installed package: regenerate them from a
checkout with ``python tools/regenerate_golden.py`` after an intended change.
"""

from __future__ import annotations

from flexbed import scenarios
from flexbed.traces.channels import COMMAND_GROUP

__all__ = ["GROUPS", "ROWS", "RTOL", "paper_scenarios"]

GROUPS = ("plant/sensors", COMMAND_GROUP, "controller/internals", "hysteresis/segment")
RTOL = 1e-6
ROWS = 500


def paper_scenarios() -> list[str]:
    return [n for n in scenarios.names() if "paper" in scenarios.get(n).tags]
