"""The first compile after an install is announced in one line, or overlapped with the run.

Each case runs a fresh interpreter against its own numba cache directory (``NUMBA_CACHE_DIR``
in a temporary folder), so "cold" really is an empty cache.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

_SELECT = """
import sys
from flexbed.scenarios import get
from flexbed.sim.backends import select_loop
name, backend, steps = sys.argv[1], sys.argv[2], int(sys.argv[3])
s = get(name).build(get(name).defaults, 0)
loop, ran = select_loop(s.loop, backend, steps=steps or None)
with loop.callback_installed():
    loop.start()
    loop.run(5, None)
print(ran)
"""
NOTICE = "compiling kernels, once after an install"
BACKGROUND = "compiling kernels in the background, once after an install"


def _select(cache: Path, name: str, backend: str, steps: int = 0, mode: str | None = None):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    env.pop("FLEXBED_COMPILE", None)
    if mode:
        env["FLEXBED_COMPILE"] = mode
    out = subprocess.run(
        [sys.executable, "-c", _SELECT, name, backend, str(steps)],
        capture_output=True, text=True, env=env, timeout=900, check=True,
    )  # fmt: skip
    return out.stdout.strip(), out.stderr


def test_the_ready_marker_follows_the_sources_and_the_cache_dir(tmp_path, monkeypatch):
    from flexbed.sim import kernel_cache

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "a"))
    assert not kernel_cache.ready()
    kernel_cache.mark_ready(1.0)
    assert kernel_cache.ready()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "b"))  # another cache: cold
    assert not kernel_cache.ready()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "a"))
    edited = tmp_path / "kernels.py"
    edited.write_text(Path(kernel_cache.SOURCES[0]).read_text() + "\n# edited\n")
    sources = (str(edited), *kernel_cache.SOURCES[1:])
    assert kernel_cache.stamp(sources) != kernel_cache.stamp()


def test_a_cold_cache_overlaps_a_one_off_auto_run_and_says_so(tmp_path):
    """backend=auto for one run on a cold cache: one line, the run on python, a background
    warm-up holding the lock (stopped here by its pid, so the test compiles nothing)."""
    cache = tmp_path / "cache"
    ran, err = _select(cache, "vts.hyst_grav", "auto", 50_000, mode="background")
    assert ran == "python"
    lines = [ln for ln in err.splitlines() if "compiling kernels" in ln]
    assert len(lines) == 1 and BACKGROUND in lines[0], err
    (lock,) = cache.glob("flexbed-kernels-*.lock")
    pid = int(lock.read_text().split()[0])
    try:  # a second run meanwhile starts no second warm-up
        ran, err = _select(cache, "vts.hyst_grav", "auto", 50_000, mode="background")
        assert ran == "python" and BACKGROUND in err
        assert int(lock.read_text().split()[0]) == pid
    finally:
        os.kill(pid, 15)
    for _ in range(100):
        try:
            os.kill(pid, 0)
        except OSError:
            break
        time.sleep(0.1)


@pytest.mark.slow
def test_a_cold_cache_announces_the_compile_and_a_warm_one_does_not(tmp_path):
    cache = tmp_path / "cache"
    ran, err = _select(cache, "smc.fig3", "compiled")  # not a terminal: in the process
    assert ran == "compiled"
    lines = [ln for ln in err.splitlines() if "compiling kernels" in ln]
    assert len(lines) == 1 and NOTICE in lines[0], err
    for name, backend, steps, want in (
        ("smc.fig3", "compiled", 0, "compiled"),
        ("vts.hyst_grav", "hybrid", 0, "hybrid"),
        ("vts.hyst_grav", "auto", 50_000, "compiled"),
    ):
        ran, err = _select(cache, name, backend, steps, mode="background")
        assert ran == want
        assert "compiling kernels" not in err, err


@pytest.mark.parametrize(
    ("out", "needle"),
    [("/proc/forbidden", "cannot write to output directory"), ("used", "already holds files")],
)
def test_a_bad_out_fails_before_a_cold_compile(tmp_path, out, needle):
    """An unwritable or used --out is refused in one line before the first compile would start
    (a cold cache, foreground: it would otherwise compile for minutes and then refuse)."""
    if out == "used":
        (tmp_path / "used").mkdir()
        (tmp_path / "used" / "run.json").write_text("{}")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cold"), "FLEXBED_COMPILE": "foreground"}
    proc = subprocess.run(
        [sys.executable, "-m", "flexbed.cli", "run", "joint.pd", "--out", out],
        capture_output=True, text=True, env=env, cwd=tmp_path, timeout=60, check=False,
    )  # fmt: skip
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and needle in lines[0], proc.stderr
    assert not (tmp_path / "cold").exists() or not any((tmp_path / "cold").rglob("*.nbi"))
    if out == "used":
        assert (tmp_path / "used" / "run.json").read_text() == "{}"  # nothing lost


def test_the_warm_up_child_runs_this_flexbed_not_one_in_its_working_directory(tmp_path):
    """A source tree in the working directory (CI runs the installed package from its checkout)
    must not be what the warm-up child imports: it would warm that tree's cache, not this one's."""
    from flexbed.sim.kernel_cache import module_command

    decoy = tmp_path / "flexbed"
    decoy.mkdir()
    (decoy / "__init__.py").write_text("")
    (decoy / "cli.py").write_text("import sys\nprint('decoy')\nsys.exit(3)\n")
    proc = subprocess.run(module_command("flexbed.cli", "list"), capture_output=True, text=True,
                          cwd=tmp_path, timeout=120, check=False)  # fmt: skip
    assert proc.returncode == 0 and "vts.hyst_grav" in proc.stdout, proc.stdout + proc.stderr
