"""Cost of hysteresis updates, relative to reference operations measured in the same run.

Not a test. For every operator it times

* one scalar update ``advance(u, state)`` (what the plant does per joint and step), as a ratio to
  an empty Python function call and to one bare numpy call (``np.add`` on 1-element arrays);
* one batched update ``advance_batch(u, states)`` over ``--batch`` elements, per element, as a
  ratio to ``np.add`` on arrays of that size, per element.

Run::

    .venv/bin/python benchmarks/bench_hysteresis.py [--batch 10000] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hysteresis import (
    BoucWen,
    Dahl,
    ExtendedHysteresis,
    HysteresisOperator,
    MaxwellSlip,
    Parallel,
    Play,
    Polynomial,
    PrandtlIshlinskii,
    Stop,
)

OPERATORS: dict[str, HysteresisOperator] = {
    "Polynomial": Polynomial(1.0, 0.5),
    "Play": Play(0.2),
    "Stop": Stop(10.0, 0.5),
    "Parallel(spring+stop)": Parallel((Polynomial(1.0, 0.5), Stop(100.0, 0.5))),
    "ExtendedHysteresis": ExtendedHysteresis(),
    "PrandtlIshlinskii(10)": PrandtlIshlinskii.uniform(10, 1.0),
    "MaxwellSlip(10)": MaxwellSlip(tuple(np.linspace(1, 10, 10)), tuple(np.linspace(0.1, 1, 10))),
    "Dahl": Dahl(10.0, 1.0, 1.0),
    "BoucWen(n=1, exact)": BoucWen(n=1.0),
    "BoucWen(n=2, RK4)": BoucWen(n=2.0, max_substep=0.01),
}

U_NEXT = 0.105  # the next input: a small step from the memory's 0.1, as in a simulation


def best_time(fn: Callable[[], object], number: int, repeat: int = 5) -> float:
    """Best per-call time in seconds over ``repeat`` runs of ``number`` calls."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def measure(batch: int, number: int) -> dict[str, object]:
    rng = np.random.default_rng(0)

    def empty() -> None:
        return None

    a1, b1 = np.ones(1), np.ones(1)
    an, bn = rng.normal(size=batch), rng.normal(size=batch)
    t_empty = best_time(empty, number * 10)
    t_np1 = best_time(lambda: np.add(a1, b1), number * 10)
    t_npn = best_time(lambda: np.add(an, bn), max(10, number // 10)) / batch

    rows = []
    for name, op in OPERATORS.items():
        s = op.initial_state(0.0)
        for u in (0.3, -0.2, 0.1):  # a non-virgin memory
            s = op.advance(u, s)
        t_scalar = best_time(lambda op=op, s=s: op.advance(U_NEXT, s), number)
        states = np.tile(s, (batch, 1))
        u_batch = U_NEXT + 1e-3 * rng.normal(size=batch)
        t_batch = best_time(
            lambda op=op, st=states, ub=u_batch: op.advance_batch(ub, st), max(5, number // 200)
        )
        rows.append(
            {
                "operator": name,
                "scalar_us": t_scalar * 1e6,
                "scalar_per_empty_call": t_scalar / t_empty,
                "scalar_per_numpy_call": t_scalar / t_np1,
                "batch_ns_per_element": t_batch / batch * 1e9,
                "batch_per_numpy_element": t_batch / batch / t_npn,
            }
        )
    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": platform.machine(),
        "batch": batch,
        "empty_call_ns": t_empty * 1e9,
        "numpy_call_ns": t_np1 * 1e9,
        "numpy_add_ns_per_element": t_npn * 1e9,
        "rows": rows,
    }


def print_table(res: dict[str, object]) -> None:
    print(
        f"python {res['python']}, numpy {res['numpy']}, {res['machine']}; "
        f"empty call {res['empty_call_ns']:.0f} ns, np.add(1) {res['numpy_call_ns']:.0f} ns, "
        f"np.add({res['batch']}) {res['numpy_add_ns_per_element']:.2f} ns/element"
    )
    head = (
        f"{'operator':<24} {'scalar µs':>10} {'/empty':>8} {'/np call':>9} "
        f"{'batch ns/el':>12} {'/np el':>8}"
    )
    print(head)
    print("-" * len(head))
    for r in res["rows"]:  # type: ignore[union-attr]
        print(
            f"{r['operator']:<24} {r['scalar_us']:>10.2f} {r['scalar_per_empty_call']:>8.0f} "
            f"{r['scalar_per_numpy_call']:>9.1f} {r['batch_ns_per_element']:>12.1f} "
            f"{r['batch_per_numpy_element']:>8.1f}"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=10_000, help="elements per batched update")
    parser.add_argument("--number", type=int, default=2_000, help="scalar calls per timing run")
    parser.add_argument("--json", type=Path, default=None, help="also write the results here")
    args = parser.parse_args(argv)
    res = measure(args.batch, args.number)
    print_table(res)
    if args.json is not None:
        args.json.write_text(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
