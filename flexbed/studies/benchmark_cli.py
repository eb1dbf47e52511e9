"""``flexbed benchmark``: the argument parser and the command."""

from __future__ import annotations

from typing import Any

__all__ = ["add_parser", "command"]


def add_parser(sub: Any) -> None:
    """Register ``flexbed benchmark`` on the CLI's subparsers."""
    b = sub.add_parser(
        "benchmark", help="score the observer/controller zoo (and plug-ins) on a fixed suite"
    )
    b.add_argument(
        "--out", required=True, help="output directory: new, empty, or this benchmark's (resumes)"
    )
    b.add_argument(
        "--controller", action="append", default=[], metavar="PKG.MODULE:FACTORY",
        help="a plug-in controller to enter (repeatable); it is scored under its import path",
    )  # fmt: skip
    b.add_argument("--quick", action="store_true", help="the CI subset (under a minute)")
    b.add_argument("--overwrite", action="store_true", help="replace an earlier benchmark in --out")
    b.add_argument("--workers", type=int, help="parallel workers (default: all CPUs)")
    b.add_argument("--backend", choices=("local", "ray"), default="local")
    b.add_argument("--address", help="Ray cluster address (with --backend ray)")


def command(args: Any) -> int:
    from flexbed.studies.benchmark import run_benchmark
    from flexbed.studies.campaign import CampaignError

    if args.workers is not None and args.workers < 1:
        raise CampaignError(f"need --workers >= 1, got {args.workers}")
    run_benchmark(
        args.out, args.controller, quick=args.quick, overwrite=args.overwrite,
        workers=args.workers, backend=args.backend, address=args.address, progress=True,
    )  # fmt: skip
    print(
        f"wrote {args.out}/results.json, leaderboard.md, score_vs_grade.png, score_vs_payload.png"
    )
    return 0
