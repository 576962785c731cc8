"""Commands, bench: ``ctgen bench SPEC [--calls N] [--quick]``."""

from __future__ import annotations

import argparse

from ctgen.analysis import bench
from ctgen.commands import options

HELP = "ns per call of each generated function, timed in C; closed-loop steps/s in the C runtime and MuJoCo"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    parser.add_argument("--calls", type=options.positive_int, default=200000, help="calls per timing (default 200000)")
    parser.add_argument("--quick", action="store_true",
                        help="only the generated functions and the closed loop in both plants: no other formulation, "
                             "Pinocchio or generation timing")


def run(args) -> int:
    spec = options.load_spec(args)
    report = bench.run(spec, calls=args.calls, compare=not args.quick, load=lambda: options.load_spec(args))
    print(report.table())
    return 0
