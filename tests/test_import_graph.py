"""Imports flow one way: no cycle and no upward arrow between the layers of flexbed/,
hysteresis/ and controllers/.

The graph is built from the sources (ast: every ``import`` and ``from … import``, at the top
of a module and inside functions), one node per module; ``from package import name`` is an
arrow to the submodule when ``name`` is one. A package's ``__init__`` is a node like any other
(importing ``a.b`` runs ``a/__init__`` too, but that is not an arrow of ``a.b``'s), except
that a module importing the package it belongs to is not an arrow: that is the package's
public face re-exporting its own modules.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("hysteresis", "controllers", "flexbed")

#: Lowest first; a module belongs to the layer of its longest listed prefix.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("hysteresis",),
    ("controllers",),
    # what the simulation itself records into and raises, below it (leaves)
    ("flexbed.errors", "flexbed.signals", "flexbed.limits", "flexbed.traces.recording",
     "flexbed.traces.channels", "flexbed.deprecation"),
    ("flexbed.sim",),
    # scenarios, their runs (runner, plugins) and what is built on runs
    ("flexbed.traces", "flexbed.analysis", "flexbed.studies", "flexbed.scenarios",
     "flexbed.overrides", "flexbed.vts_table", "flexbed.glossary", "flexbed.runner",
     "flexbed.plugins", "flexbed.resolve"),
    ("flexbed",),  # the front ends: cli, api, entry, gym_env, viewers, the pytest plugin
)  # fmt: skip

#: Known arrows another change removes (each with its reason); nothing else may be added.
KNOWN_EXCEPTIONS: set[tuple[str, str]] = {
    # plugins.py's function-level ``from flexbed.runner import resolve`` closes the
    # runner <-> plugins cycle (issue 23, front-end part: being removed separately)
    ("flexbed.plugins", "flexbed.runner"),
}


def modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
            out[".".join(parts)] = path
    return out


def graph() -> dict[str, set[str]]:
    mods = modules()
    edges: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text())):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[: len(base) - node.level + 1]
                    origin = ".".join([*base, node.module] if node.module else base)
                else:
                    origin = node.module or ""
                subs = [f"{origin}.{a.name}" for a in node.names if f"{origin}.{a.name}" in mods]
                targets = subs if len(subs) == len(node.names) else [origin, *subs]
            for t in targets:
                while t and t not in mods:  # ``import a.b.c`` of a non-module name
                    t = t.rpartition(".")[0]
                if not t or t == name or name.startswith(t + "."):
                    continue  # a module importing its own package's face: a re-export
                edges[name].add(t)
    return edges


def layer(module: str) -> int:
    best, at = -1, -1
    for i, prefixes in enumerate(LAYERS):
        for p in prefixes:
            if (module == p or module.startswith(p + ".")) and len(p) > best:
                best, at = len(p), i
    assert at >= 0, f"{module} is in no layer of tests/test_import_graph.py"
    return at


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
            if (v, w) in KNOWN_EXCEPTIONS:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def test_the_graph_sees_function_level_and_relative_imports():
    edges = graph()
    assert "hysteresis.kernels" in edges["hysteresis.joint_law"]  # from . import kernels as K
    assert "flexbed.sim.compiled" in edges["flexbed.sim.backends"]  # inside select_loop


def test_no_import_cycle():
    found = cycles(graph())
    assert not found, f"import cycles: {found}"


def test_no_upward_import():
    edges = graph()
    upward = sorted(
        (a, b)
        for a, targets in edges.items()
        for b in targets
        if layer(b) > layer(a) and (a, b) not in KNOWN_EXCEPTIONS
    )
    assert not upward, f"imports that run up the layers: {upward}"


def test_the_check_finds_a_cycle_and_an_upward_arrow():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert layer("flexbed.sim.plant") < layer("flexbed.scenarios.smc") < layer("flexbed.cli")
    assert layer("hysteresis.kernels") < layer("controllers.kernels") < layer("flexbed.sim")
