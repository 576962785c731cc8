"""Commands, bench: ``ctgen bench SPEC [--calls N] [--quick] [--pinocchio-casadi]``."""

from __future__ import annotations

import argparse
import sys

from ctgen.bench import timing
from ctgen.commands import options
from ctgen.common import progress

HELP = "ns per call of each generated function, timed in C; closed-loop steps/s in the C runtime and MuJoCo"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    parser.add_argument("--calls", type=options.positive_int, default=200000, help="calls per timing (default 200000)")
    parser.add_argument("--quick", action="store_true",
                        help="only the generated functions and the closed loop in both plants: no other formulation, "
                             "Pinocchio or generation timing")
    parser.add_argument("--pinocchio-casadi", action="store_true",
                        help="also time Pinocchio's own code generation (Pinocchio templated on casadi::SX, C by "
                             "CasADi) for the same model side by side: ct_pd, id, M, fd, N, and CasADi's jacobians of its rnea and aba "
                             "beside id_derivatives and fd_derivatives; needs the 'bench' extra, "
                             "and the first run builds a C++ program (about 2-6 minutes and 4 GB of memory; cached); "
                             "exit 1 if the outputs differ")


def run(args) -> int:
    spec = options.load_spec(args)
    with progress.stage(f"timing {spec.name}'s generated functions" + ("" if args.quick else " and the references")):
        report = timing.run(spec, calls=args.calls, compare=not args.quick, load=lambda: options.load_spec(args),
                            with_pinocchio_casadi=args.pinocchio_casadi)
    print(report.table())
    if report.pinocchio_casadi is not None and not report.pinocchio_casadi.agreed:
        print(f"ctgen bench: Pinocchio->CasADi and ctgen differ in {', '.join(report.pinocchio_casadi.disagreements())}"
              " at the bench state: not the same model", file=sys.stderr)
        return 1
    return 0
