"""Absolute-stability (Popov / circle) analysis of VTS torsion feedback, VTS paper Section V.

* :mod:`.model` – the linear part: :class:`StabilityParams` (Table I defaults), A, b, c of
  eqs. (35)–(36), G(s) and s·G(s), the frequency response;
* :mod:`.criteria` – the Popov test (38) and the circle criterion on both loops, eigenvalues,
  controllability/observability, the H sweep of the right-half-plane claim;
* :mod:`.report` – ``flexbed stability``: the analyses at the given H and at H_min/H_max, the
  Popov plots and ``stability.json``.

See docs/vts-stability.md for the derivation and the results.
"""

from flexbed.analysis.stability.criteria import (
    LoopData,
    LoopResult,
    StabilityResult,
    analyze,
    loop_data,
    popov_loop,
    rhp_sweep,
)
from flexbed.analysis.stability.model import (
    LoopName,
    ObserverModel,
    StabilityParams,
    build_A,
    build_b,
    build_c,
    frequency_response,
    loop_output_vector,
    state_space,
    transfer_function,
)
from flexbed.analysis.stability.report import (
    StabilityReport,
    build_report,
    params_from_overrides,
    popov_figure,
    report_figures,
    rhp_figure,
    run_stability,
    write_stability,
)

__all__ = [
    "LoopData",
    "LoopName",
    "LoopResult",
    "ObserverModel",
    "StabilityParams",
    "StabilityReport",
    "StabilityResult",
    "analyze",
    "build_A",
    "build_b",
    "build_c",
    "build_report",
    "frequency_response",
    "loop_data",
    "loop_output_vector",
    "params_from_overrides",
    "popov_figure",
    "popov_loop",
    "report_figures",
    "rhp_figure",
    "rhp_sweep",
    "run_stability",
    "state_space",
    "transfer_function",
    "write_stability",
]
