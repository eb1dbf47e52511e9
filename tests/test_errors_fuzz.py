"""Fuzzing ``--set`` values of every scenario parameter (docs/errors.md clauses 1-3).

Values are finite, huge, tiny, negative or NaN (and, for choices and flags, valid or not).
Each run either exits 0 with finite (or undefined) metrics, or exits 1 or 2 with one line;
bad input found before the run starts is always 2. Runs go through the same path as
``flexbed run`` in-process (``evaluate``: same parameter parsing, build, work limits and
checks, no trace), plus a command-line variant; durations are a few steps and the step limit
is lowered so that no drawn value can make a run long. Deterministic (derandomised).
"""

from __future__ import annotations

import json
import math
import typing
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flexbed import scenarios
from flexbed.cli import main
from flexbed.errors import exit_status
from flexbed.overrides import field_types
from flexbed.runner import evaluate

SPECIAL_FLOATS = ("1e300", "-1e300", "1e-300", "-1e-300", "-1", "0", "nan", "-nan", "inf")
SPECIAL_INTS = ("-1", "0", "1" + "0" * 30, "nan", "2.5")


def _values(kind) -> st.SearchStrategy[str]:
    if typing.get_origin(kind) is typing.Literal:
        return st.sampled_from([str(c) for c in typing.get_args(kind)] + ["bogus"])
    if kind is bool:
        return st.sampled_from(["true", "false", "maybe"])
    if kind is int:
        return st.one_of(st.sampled_from(SPECIAL_INTS), st.integers(-5, 50).map(str))
    return st.one_of(
        st.sampled_from(SPECIAL_FLOATS),
        st.floats(-1e4, 1e4, allow_nan=False).map(repr),
        st.floats(1e-12, 1e-3).map(repr),
    )


def _assignments(name: str) -> st.SearchStrategy[tuple[str, str]]:
    fields = field_types(type(scenarios.get(name).defaults))
    return st.sampled_from(sorted(fields)).flatmap(
        lambda key: st.tuples(st.just(key), _values(fields[key]))
    )


def _check_evaluate(name: str, key: str, value: str) -> int:
    """Run one override in-process; assert the outcome keeps the contract; return the status."""
    duration = None if key == "duration" else 0.002
    try:
        ev = evaluate(name, {key: value}, duration=duration, max_steps=20_000)
    except Exception as exc:  # bad input, refused before anything ran
        assert exit_status(exc) == 2, f"{key}={value}: {type(exc).__name__}: {exc}"
        assert "\n" not in str(exc) and str(exc)
        return 2
    if ev.status == "ok":
        assert ev.error is None
        assert all(v is None or math.isfinite(v) for v in ev.metrics.values()), ev.metrics
        return 0
    assert ev.status in ("failed", "diverged"), ev.status
    assert ev.error and "\n" not in ev.error, ev.error
    return 1


FAMILIES = {  # representative of each parameter family, examples in the fast run
    "joint.pd": 80,
    "vts.hyst_grav": 80,
    "smc.fig3": 50,
    "arm.regulate": 30,
}
FAST = settings(
    derandomize=True, database=None, deadline=None, suppress_health_check=list(HealthCheck)
)


@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_fuzz_set_values(name):
    @settings(FAST, max_examples=FAMILIES[name])
    @given(_assignments(name))
    def check(assignment):
        _check_evaluate(name, *assignment)

    check()


@pytest.mark.slow
@pytest.mark.parametrize("name", scenarios.names())
def test_fuzz_every_parameter_of_every_scenario(name):
    """Every parameter, each class of value (finite, huge, tiny, negative, NaN) once at least."""
    fields = field_types(type(scenarios.get(name).defaults))
    for key, kind in sorted(fields.items()):
        if kind is float:
            for value in ("1.5", "1e300", "1e-300", "-1", "nan"):
                _check_evaluate(name, key, value)

    @settings(FAST, max_examples=4 * len(fields))
    @given(_assignments(name))
    def check(assignment):
        _check_evaluate(name, *assignment)

    check()


@settings(FAST, max_examples=20)
@given(assignment=_assignments("joint.pd"))
def test_fuzz_on_the_command_line(assignment, tmp_path_factory, capsys):
    """The same through ``flexbed run``: status, one line, and the files it leaves."""
    key, value = assignment
    out = Path(tmp_path_factory.mktemp("fuzz")) / "r"
    argv = ["run", "joint.pd", "--set", f"{key}={value}", "--out", str(out), "--max-steps", "20000"]
    if key != "duration":
        argv += ["--duration", "0.002"]
    capsys.readouterr()
    code = main(argv)
    _, err = capsys.readouterr()
    if code == 0:
        assert err == ""
        metrics = json.loads((out / "metrics.json").read_text())
        assert all(v is None or math.isfinite(v) for v in metrics.values())
        return
    assert code in (1, 2), (code, err)
    assert len(err.splitlines()) == 1 and err.startswith("flexbed: error: "), err
    if code == 2:
        assert not out.exists()  # bad input: nothing written
    else:
        info = json.loads((out / "run.json").read_text())
        assert info["status"] in ("failed", "diverged") and not (out / "metrics.json").exists()
