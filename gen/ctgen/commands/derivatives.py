"""Commands, derivatives: ``ctgen derivatives SPEC [--samples N] [--seed S] [--json F]``."""

from __future__ import annotations

import argparse
import json

from ctgen.commands import options
from ctgen.common.errors import EXIT_CHECK_FAILED
from ctgen.common.files import write_text
from ctgen.verify import derivatives

HELP = "Jacobians by sympy, CasADi AD, finite differences and generated C"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    options.add_samples(parser, 50)
    parser.add_argument("--json", metavar="F", help="write every check (pair, worst error, tolerance) as JSON")


def run(args) -> int:
    if args.json:
        options.check_output_file(args.json, "--json")
        options.check_not_inputs([("--json", args.json)], [("SPEC", args.spec)])
    report = derivatives.compare(options.load_spec(args), samples=args.samples, seed=args.seed)
    print(report.table())
    if args.json:
        write_text(args.json, json.dumps(report.to_dict(), indent=1) + "\n")
        print(f"wrote {args.json}")
    return 0 if report.passed else EXIT_CHECK_FAILED
