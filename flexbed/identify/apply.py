"""``flexbed run SCENARIO --params-from DIR/identified.json``: an identified law as overrides.

The law must be one the scenario takes (its parameter dataclass has every key of the law's
overrides); anything else is bad input, said in one line.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from .. import scenarios
from .data import IdentifyInputError
from .laws import LAWS
from .report import FORMAT

__all__ = ["params_from"]


def params_from(scenario: str, path: str | Path) -> dict[str, str]:
    """The ``--set`` overrides stored in ``path``, checked against ``scenario``'s parameters."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except OSError as exc:
        raise IdentifyInputError(f"--params-from {path}: {exc.strerror or exc}") from None
    except json.JSONDecodeError as exc:
        raise IdentifyInputError(f"--params-from {path}: not JSON ({exc.msg})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise IdentifyInputError(
            f"--params-from {path}: not an identified.json written by flexbed identify"
        )
    law = doc.get("law")
    entry = doc.get("scenario")
    if not entry:
        takers = ", ".join(n for n, lw in LAWS.items() if lw.scenario is not None)
        raise IdentifyInputError(
            f"--params-from {path}: law '{law}' is not taken by any scenario; scenarios take "
            f"the laws {takers}"
        )
    overrides = {str(k): str(v) for k, v in entry["overrides"].items()}
    target = scenarios.get(scenario)
    fields = {f.name for f in dataclasses.fields(target.defaults)}
    missing = sorted(set(overrides) - fields)
    if missing:
        raise IdentifyInputError(
            f"scenario '{scenario}' cannot take law '{law}' (it has no parameter "
            f"{', '.join(missing)}); this law is for a {entry.get('kind', 'different scenario')}"
        )
    return overrides
