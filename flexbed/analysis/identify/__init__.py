"""Identification: fit the parameters of a library law to a measured input/output record.

``flexbed identify DATA --law LAW --input CHANNEL --output CHANNEL --out DIR`` (see
``docs/identification.md``): :mod:`.data` loads and aligns the channels, :mod:`.laws` says how
each law is simulated by :mod:`hysteresis` and which scenario parameters it maps to, :mod:`.fit`
fits (linear or nonlinear least squares) and computes the statistics, :mod:`.eiv` handles a
quantised or noisy input (errors in variables), :mod:`.report` writes
``identified.json`` and ``fit.png``, :mod:`.apply` reads them back for ``flexbed run
--params-from``.
"""

from flexbed.analysis.identify.core import Request, Result, identify
from flexbed.analysis.identify.data import IdentifyInputError
from flexbed.analysis.identify.fit import NotIdentifiableError, TimeLimitError
from flexbed.analysis.identify.laws import LAWS

__all__ = [
    "LAWS",
    "IdentifyInputError",
    "NotIdentifiableError",
    "Request",
    "Result",
    "TimeLimitError",
    "identify",
]
