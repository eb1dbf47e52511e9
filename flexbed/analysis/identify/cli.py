"""The ``flexbed identify`` sub-command (parser and dispatch; the work is in :mod:`.core`)."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_parser", "run"]

def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "identify",
        help="fit a law's parameters to a measured input/output record",
        description="Fit the parameters of a hysteresis or joint law to measured data (see "
        "docs/identification.md). Writes DIR/identified.json and DIR/fit.png.",
    )
    p.add_argument("data", help="a flexbed trace.rrd, or a CSV/NPZ file with named columns")
    from flexbed.analysis.identify.laws import LAWS

    p.add_argument("--law", required=True, help=f"the law to fit: {', '.join(LAWS)}")
    p.add_argument(
        "--input", required=True, metavar="CHANNEL",
        help="input channel: entity/name in a trace (plant/sensors/torsion), a column in a file",
    )  # fmt: skip
    p.add_argument("--output", required=True, metavar="CHANNEL", help="output channel")
    p.add_argument(
        "--velocity", metavar="CHANNEL",
        help="input rate for laws with damping D (default: INPUT_velocity if present, "
        "else the numerical derivative)",
    )  # fmt: skip
    for name, text in (
        ("fix", "hold a parameter (or set a structure option: plays, r_max, radii, elements)"),
        ("init", "initial value of a free parameter"),
    ):
        p.add_argument(
            f"--{name}", action="append", default=[], metavar="KEY=VALUE",
            help=f"{text} (repeatable)",
        )  # fmt: skip
    p.add_argument(
        "--validate", type=float, default=0.25, metavar="FRACTION",
        help="final fraction of the record held out for validation (default 0.25)",
    )  # fmt: skip
    p.add_argument(
        "--delay", type=int, metavar="ROWS",
        help="output row k responds to input row k-ROWS (default: 1 for a controller/command "
        "input and a plant output, else 0)",
    )  # fmt: skip
    p.add_argument(
        "--initial-input", type=float, default=0.0, metavar="VALUE",
        help="input before the record when --delay > 0 (default 0: a flexbed actuator at rest)",
    )  # fmt: skip
    p.add_argument("--units", metavar="IN,OUT", help="units of input and output for the report")
    p.add_argument("--starts", type=int, metavar="N", help="starts of the nonlinear fit (4)")
    from flexbed.analysis.identify.core import TIME_LIMIT

    p.add_argument(
        "--time-limit", type=float, default=TIME_LIMIT, metavar="SECONDS",
        help="stop the nonlinear multi-start search here and report the best completed start, "
        f"marked TIME-LIMITED (default {TIME_LIMIT:g})",
    )  # fmt: skip
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument(
        "--overwrite", action="store_true",
        help="replace an earlier identification in --out (identified.json, fit.png)",
    )  # fmt: skip


#: What ``flexbed identify`` writes (``--overwrite`` removes only these).
OUTPUT_FILES = ("identified.json", "fit.png")


def run(args: argparse.Namespace) -> int:
    from flexbed import signals
    from flexbed.analysis.identify.core import Request, identify
    from flexbed.analysis.identify.data import IdentifyInputError
    from flexbed.analysis.identify.report import to_document, write_report
    from flexbed.overrides import parse_assignments
    from flexbed.traces.rundir import claim_output_dir, files_named

    units = ("", "")
    if args.units:
        parts = [x.strip() for x in args.units.split(",")]
        if len(parts) != 2:
            raise IdentifyInputError(f"bad --units {args.units!r}; write IN,OUT e.g. rad,N m")
        units = (parts[0], parts[1])
    if args.starts is not None and args.starts < 1:
        raise IdentifyInputError(f"need --starts >= 1, got {args.starts}")
    req = Request(
        Path(args.data), args.law, args.input, args.output, args.velocity,
        parse_assignments(args.fix), parse_assignments(args.init), args.validate, args.delay,
        args.initial_input, args.starts, args.time_limit,
    )  # fmt: skip
    import numpy as np

    try:
        result = identify(req)
    except (np.linalg.LinAlgError, ArithmeticError) as exc:
        raise IdentifyInputError(
            f"the fit of {args.law} failed numerically ({type(exc).__name__}: {exc}); check "
            "that input and output are of a physical magnitude and vary enough"
        ) from None
    out = Path(args.out)
    held, _ = claim_output_dir(out, args.overwrite, "identify", files_named(*OUTPUT_FILES))
    try:
        path = write_report(result, out, units)
    finally:
        held.release()
    signals.note_saved(f"the identification had finished: {out} holds it")
    doc = to_document(result, units)
    print(f"identified {doc['law']} from {len(result.series)} samples: {doc['method']}")
    for name, p in doc["parameters"].items():
        err = "fixed" if p["fixed"] else f"± {p['stderr']:.3g}"
        print(f"  {name:<10} = {p['value']:<14.8g} {err:<12} {p['unit']}")
    for part in ("fit", "validation"):
        st = doc[part]
        if st:
            norm = "n/a" if st["normalised"] is None else f"{st['normalised']:.3g}"
            print(f"  {part:<10} rms = {st['rms']:.4g} (normalised {norm}, {st['samples']} rows)")
    if doc["scenario"]:
        print(f"  run with: --params-from {path}  (or {doc['scenario']['set']})")
    print(f"wrote {path} and {out / 'fit.png'}")
    return 0
