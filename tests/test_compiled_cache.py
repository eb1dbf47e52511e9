"""The numba cache never serves code compiled from other sources (flexbed/sim/compiled/jit.py).

Every value numba freezes into the compiled code must come from a stamped source
(``jit.SOURCES``) or reach the code at run time through the wiring table; the stamp also holds
the MuJoCo and numba versions. The slow test edits a temporary copy of the package, with its
own warm cache, and sees the cache miss and the changed behaviour.
"""

from __future__ import annotations

import ast
import enum
import importlib
import importlib.util
import os
import shutil
import subprocess
import sys
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: The modules whose functions are compiled (jit_module, njit, cfunc).
COMPILED_MODULES = (
    "hysteresis.kernels",
    "controllers.kernels",
    "flexbed.sim.plant_kernels",
    "flexbed.sim.compiled.wiring",
    "flexbed.sim.compiled.loop",
    "flexbed.sim.compiled.callbacks",
    "flexbed.sim.compiled.jit",
)


def _frozen(value) -> bool:
    """A value numba would freeze into compiled code as a constant."""
    if isinstance(value, enum.Enum | bool | int | float | str):
        return True
    return isinstance(value, tuple) and all(_frozen(v) for v in value)


def _project_file(module_name: str) -> str | None:
    if module_name.split(".")[0] not in ("flexbed", "hysteresis", "controllers"):
        return None
    return os.path.abspath(importlib.import_module(module_name).__file__)


#: Modules compiled whole by jit_module; in the others only the decorated functions are.
WHOLE = ("hysteresis.kernels", "controllers.kernels", "flexbed.sim.plant_kernels",
         "flexbed.sim.compiled.wiring")  # fmt: skip


def _compiled_bodies(name: str, tree: ast.Module) -> list[ast.AST]:
    out = []
    for node in tree.body:
        if not isinstance(node, ast.FunctionDef):
            continue
        marks = {ast.unparse(d).split("(")[0] for d in node.decorator_list}
        if name in WHOLE or marks & {"njit", "cfunc", "intrinsic"}:
            out.append(node)
    return out


def test_every_constant_the_compiled_code_reads_is_stamped():
    """A name a compiled function reads that was imported (``from X import NAME`` of a frozen
    value, or ``X.NAME`` of an imported project module ``X``): ``X`` must be a stamped source."""
    from flexbed.sim.compiled.jit import SOURCES

    unstamped = []
    for name in COMPILED_MODULES:
        module = importlib.import_module(name)
        tree = ast.parse(Path(module.__file__).read_text())
        assert os.path.abspath(module.__file__) in SOURCES, name
        imported: dict[str, str] = {}  # local name -> module it was imported from
        modules: dict[str, str] = {}  # local name -> module it is
        for node in tree.body:
            if isinstance(node, ast.ImportFrom):
                origin = importlib.util.resolve_name(
                    "." * node.level + (node.module or ""), module.__package__
                )
                for alias in node.names:
                    local = alias.asname or alias.name
                    if isinstance(getattr(module, local, None), types.ModuleType):
                        modules[local] = getattr(module, local).__name__
                    else:
                        imported[local] = origin
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    local = alias.asname or alias.name.split(".")[0]
                    modules[local] = alias.name if alias.asname else local
        for body in _compiled_bodies(name, tree):
            for node in ast.walk(body):
                if isinstance(node, ast.Name) and node.id in imported:
                    source = _project_file(imported[node.id])
                    value = getattr(module, node.id)
                    if source and _frozen(value) and source not in SOURCES:
                        unstamped.append(f"{name}: {node.id} from {imported[node.id]}")
                elif (
                    isinstance(node, ast.Attribute)
                    and isinstance(node.value, ast.Name)
                    and node.value.id in modules
                ):
                    target = modules[node.value.id]
                    source = _project_file(target)
                    value = getattr(importlib.import_module(target), node.attr, None)
                    if source and _frozen(value) and source not in SOURCES:
                        unstamped.append(f"{name}: {target}.{node.attr}")
    assert not unstamped, f"constants frozen from unstamped sources: {unstamped}"


def test_the_check_sees_a_constant_frozen_from_an_unstamped_source():
    """The check above, on a module of the shape of the stale case (a compiled function
    reading a constant imported from plant.py)."""
    tree = ast.parse(
        "from flexbed.sim.plant import BAD_WARNING_INDICES\n"
        "@njit(cache=True)\ndef f(w):\n    return w[BAD_WARNING_INDICES[0]]\n"
    )
    (body,) = _compiled_bodies("flexbed.sim.compiled.loop", tree)
    names = {n.id for n in ast.walk(body) if isinstance(n, ast.Name)}
    from flexbed.sim.compiled.jit import SOURCES
    from flexbed.sim.plant import BAD_WARNING_INDICES

    assert "BAD_WARNING_INDICES" in names and _frozen(BAD_WARNING_INDICES)
    assert _project_file("flexbed.sim.plant") not in SOURCES


def test_the_loop_holds_no_mujoco_constant_of_its_own():
    """MuJoCo's constants reach the compiled step through the wiring table; the warning
    counters read are exactly mjNWARNING (MuJoCo 4.0.1: 7)."""
    import mujoco
    import numpy as np

    from flexbed.scenarios import get
    from flexbed.sim.compiled import loop as L
    from flexbed.sim.plant import BAD_WARNING_INDICES

    setup = get("joint.pd").build(get("joint.pd").defaults, 0)
    wiring = L._Wiring(setup.loop, L.plant_program(setup.plant))
    at = L._AT
    assert wiring.ctx[at["n_warn"]] == int(mujoco.mjtWarning.mjNWARNING) == 7
    assert wiring.ctx[at["stage_vel"]] == int(mujoco.mjtStage.mjSTAGE_VEL)
    bad = np.ctypeslib.as_array(
        (np.ctypeslib.ctypes.c_int64 * int(wiring.ctx[at["n_bad"]])).from_address(
            int(wiring.ctx[at["bad"]])
        )
    )
    assert tuple(bad) == BAD_WARNING_INDICES


def test_the_stamp_holds_every_source_and_the_versions(monkeypatch, tmp_path):
    import numba

    from flexbed.sim.compiled import jit

    base = jit.stamp()
    assert base == jit._STAMP
    monkeypatch.setattr(numba, "__version__", "0.0.0")
    assert jit.stamp() != base
    monkeypatch.undo()
    # an edit to any one stamped source changes the stamp
    for path in jit.SOURCES:
        copy = tmp_path / Path(path).name
        copy.write_bytes(Path(path).read_bytes() + b"\n# edited\n")
        sources = tuple(str(copy) if p == path else p for p in jit.SOURCES)
        assert jit.stamp(sources) != base, path


def test_numba_is_pinned_to_the_tested_range():
    import numba

    from flexbed.sim.compiled.jit import TESTED_NUMBA

    text = (ROOT / "pyproject.toml").read_text()
    assert f'"numba{TESTED_NUMBA}"' in text
    lo, hi = (s.lstrip("<>=") for s in TESTED_NUMBA.split(","))
    have = tuple(int(x) for x in numba.__version__.split(".")[:2])
    assert tuple(int(x) for x in lo.split(".")) <= have < tuple(int(x) for x in hi.split("."))


def test_a_numba_without_the_locator_list_fails_in_one_line_and_auto_runs_python():
    """The private list the stamp relies on, removed in a fresh interpreter: importing the
    compiled backends raises one line; ``auto`` runs python with a note."""
    code = """
import warnings
from numba.core import caching
del caching.CacheImpl._locator_classes
from flexbed.scenarios import get
from flexbed.sim.backends import UnsupportedBackendError, select_loop
setup = get("joint.pd").build(get("joint.pd").defaults, 0)
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    print(select_loop(setup.loop, "auto")[1])
print(len(caught), "numba" in str(caught[0].message))
try:
    select_loop(setup.loop, "compiled")
except UnsupportedBackendError as e:
    print(len(str(e).splitlines()), "_locator_classes" in str(e))
"""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert out.stdout.split() == ["python", "1", "True", "1", "True"], out.stdout + out.stderr


def _copy(tmp: Path) -> Path:
    dst = tmp / "src"
    ignore = shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc")
    for name in ("hysteresis", "controllers", "flexbed", "mjcf"):
        shutil.copytree(ROOT / name, dst / name, ignore=ignore)
    return dst


_DIVERGING_RUN = """
import dataclasses
from flexbed.errors import DivergenceError
from flexbed.scenarios import get
from flexbed.sim.backends import select_loop
from flexbed.sim.compiled import loop as L

scenario = get("joint.pd")
params = dataclasses.replace(
    scenario.defaults, dt=0.01, integrator="euler", law="cubic", duration=1.0
)
rows = []
for backend in ("python", "hybrid"):
    setup = scenario.build(params, 0)
    active, ran = select_loop(setup.loop, backend)
    rec = setup.loop.new_recorder()
    try:
        with active.callback_installed():
            active.start()
            active.run(100, rec)
    except DivergenceError:
        pass
    rows.append(len(rec.trajectory()))
stats = L._hybrid_row.stats
print(rows[0], rows[1], sum(stats.cache_hits.values()), sum(stats.cache_misses.values()))
"""


@pytest.mark.slow
def test_an_edited_frozen_constant_is_a_cache_miss_and_changes_the_compiled_run(tmp_path):
    """A warm cache, then edits in the copy: the divergence rule (plant.py, reaching the
    compiled step at run time) and a stamped source's constant (plant_kernels.py)."""
    src = _copy(tmp_path)
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(tmp_path / "numba"))

    def run() -> list[int]:
        out = subprocess.run(
            [sys.executable, "-c", _DIVERGING_RUN], cwd=src, env=env, capture_output=True,
            text=True, check=True,
        )  # fmt: skip
        return [int(v) for v in out.stdout.split()]

    py, hy, _, _ = run()  # cold: compiles and writes the cache
    assert py == hy < 101  # the run diverges, both backends at the same row
    assert run() == [py, hy, 1, 0]  # warm: served from the cache
    plant = src / "flexbed/sim/plant.py"
    text = plant.read_text()
    old = "".join(f"    mujoco.mjtWarning.mjWARN_BAD{w},\n" for w in ("QACC", "QVEL", "QPOS"))
    assert text.count(old) == 1
    plant.write_text(text.replace(old, ""))  # no warning counts as divergence any more
    assert run() == [101, 101, 1, 0]  # the new rule in both backends, without recompiling
    kernels = src / "flexbed/sim/plant_kernels.py"
    text = kernels.read_text()
    assert text.count("STEP1 = 5") == 1
    kernels.write_text(text.replace("STEP1 = 5", "STEP1 = 6"))  # a frozen code, renumbered
    _, _, hits, misses = run()
    assert (hits, misses) == (0, 1)  # the stamp changed: recompiled, not served stale
