"""The zoo's entries as controller plug-in factories (``flexbed.studies.benchmark_entries:NAME``).

Every built-in entry of the benchmark runs through the same plug-in path as a user's
``--controller PKG.MOD:FACTORY``, so both are wired, recorded and scored alike. The factory reads
what a design may know from the scenario's parameters (:class:`controllers.zoo.JointDesign`: the
motor, the torsion law, the control period and the fed-forward load, not the link inertia H)
and builds :func:`controllers.zoo.build`. The factory for entry ``pd+vts`` is ``pd_vts``
(``+`` and ``-`` become ``_``).
"""

from __future__ import annotations

from typing import Any

from controllers.base import Controller
from controllers.zoo import ENTRIES, JointDesign, build

__all__ = ["FACTORIES", "design_of", "spec_of_entry"]

MODULE = __name__


def design_of(params: Any, control_period: float) -> JointDesign:
    """The :class:`JointDesign` of a single-joint scenario's parameters."""
    law = getattr(params, "law", None)
    if law is None or not hasattr(params, "k_stick"):
        raise TypeError(f"the zoo controls one flexible joint; {type(params).__name__} is not one")
    if getattr(params, "gravity_ff", False):
        u_ff = float(params.g)
    else:
        u_ff = float(getattr(params, "u_ff", 0.0))
    return JointDesign(
        J=params.J,
        k=params.k,
        p=params.p if law != "linear" else 0.0,
        c=params.c if law == "hysteretic" else 0.0,
        k_stick=params.k_stick,
        D=params.D,
        B=params.B,
        T=control_period,
        u_ff=u_ff,
        theta_ref=float(getattr(params, "theta_ref", 0.0)),
    )


def factory_name(entry: str) -> str:
    return entry.replace("+", "_").replace("-", "_")


def spec_of_entry(entry: str) -> str:
    """The plug-in import path of zoo entry ``entry``."""
    if entry not in ENTRIES:
        raise ValueError(f"unknown zoo entry {entry!r}; choose one of {', '.join(ENTRIES)}")
    return f"{MODULE}:{factory_name(entry)}"


def _factory(entry: str):
    def make(params: Any, plant: Any) -> Controller:
        return build(entry, design_of(params, plant.control_period))

    make.__name__ = make.__qualname__ = factory_name(entry)
    make.__doc__ = f"Zoo entry ``{entry}`` (controllers.zoo)."
    return make


FACTORIES = {entry: _factory(entry) for entry in ENTRIES}
globals().update({factory_name(e): f for e, f in FACTORIES.items()})
