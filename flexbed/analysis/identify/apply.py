"""``flexbed run SCENARIO --params-from DIR/identified.json``: an identified law as overrides.

The law must be one the scenario takes (its parameter dataclass has every key of the law's
overrides); anything else is bad input, said in one line. Scenarios with per-joint laws (the arm:
``law_1``, ``k_1``, …) take ``FILE:J``, the law for joint J.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from flexbed import scenarios
from flexbed.analysis.identify.data import IdentifyInputError
from flexbed.analysis.identify.laws import LAWS
from flexbed.analysis.identify.report import FORMAT

__all__ = ["params_from"]


def _split_joint(spec: str | Path) -> tuple[Path, int | None]:
    """``FILE`` or ``FILE:J`` (an existing file's name is never split)."""
    text = str(spec)
    head, sep, tail = text.rpartition(":")
    if sep and tail.isdigit() and not Path(text).exists():
        return Path(head), int(tail)
    return Path(text), None


def params_from(scenario: str, spec: str | Path) -> dict[str, str]:
    """The ``--set`` overrides stored in ``spec`` (``FILE`` or ``FILE:J``), checked against
    ``scenario``'s parameters."""
    path, joint = _split_joint(spec)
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
    per_joint = sorted(f for f in fields if f.startswith("law_"))
    if joint is not None:
        if f"law_{joint}" not in fields:
            joints = ", ".join(p[4:] for p in per_joint)
            where = f"its joints: {joints}" if per_joint else f"write --params-from {path}"
            raise IdentifyInputError(f"scenario '{scenario}' has no joint {joint} ({where})")
        overrides = {f"{k}_{joint}": v for k, v in overrides.items()}
    elif per_joint and "law" not in fields:
        raise IdentifyInputError(
            f"scenario '{scenario}' has a law per joint ({', '.join(per_joint)}): name the joint, "
            f"e.g. --params-from {path}:{per_joint[0][4:]}"
        )
    missing = sorted(set(overrides) - fields)
    if missing:
        raise IdentifyInputError(
            f"scenario '{scenario}' cannot take law '{law}' (it has no parameter "
            f"{', '.join(missing)}); this law is for a {entry.get('kind', 'different scenario')}"
        )
    return overrides
