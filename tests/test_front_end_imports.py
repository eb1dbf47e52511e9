"""The front end of flexbed (command line, API, runner, plug-ins, Gymnasium, pytest plugin,
replay, studies) imports one way: each module only from modules of a lower layer (module-level
and function-level imports alike, read from the source with ``ast``), so there is no cycle."""

from __future__ import annotations

import ast
from pathlib import Path

import flexbed

ROOT = Path(flexbed.__file__).resolve().parent

#: Lower layers first; a module may import from its own layer's predecessors and below.
LAYERS = [
    ["flexbed.signals", "flexbed.deprecation"],
    ["flexbed.errors"],
    ["flexbed.limits", "flexbed.overrides", "flexbed.traces.rundir"],
    ["flexbed.resolve"],
    ["flexbed.plugins"],
    ["flexbed.runner"],
    ["flexbed.traces.replay", "flexbed.studies.campaign_plan"],
    ["flexbed.studies.campaign_pool", "flexbed.studies.campaign_log",
     "flexbed.studies.campaign_table"],
    ["flexbed.studies.campaign_ray"],
    ["flexbed.studies.campaign", "flexbed.api", "flexbed.gym_env"],
    ["flexbed.studies.bench"],  # times whole campaigns
    ["flexbed.studies.sweep", "flexbed.pytest_plugin"],
    ["flexbed.cli"],
    ["flexbed.entry"],
]  # fmt: skip
RANK = {m: i for i, layer in enumerate(LAYERS) for m in layer}


def _imports(module: str) -> set[str]:
    path = ROOT.joinpath(*module.split(".")[1:]).with_suffix(".py")
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out & set(RANK)


def test_every_front_end_module_imports_only_from_lower_layers():
    upward = [
        f"{m} -> {t}" for m in RANK for t in sorted(_imports(m)) if t != m and RANK[t] >= RANK[m]
    ]
    assert not upward, upward
