"""Commands, derive: ``ctgen derive SPEC [--latex] [--base-parameters]``, the derived M, V, G, F, N or the base parameters."""

from __future__ import annotations

import argparse

from ctgen.commands import options
from ctgen.common import progress
from ctgen.dynamics.display import base_parameters_text, dynamics_text

HELP = "print the derived M, V, G, F, N"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    parser.add_argument("--latex", action="store_true", help="print LaTeX instead of plain text")
    parser.add_argument("--base-parameters", action="store_true",
                        help="print the base parameters (identifiable combinations of the standard parameters "
                             "of the regressor) instead of the dynamics")


def run(args) -> int:
    robot = options.load_spec(args)
    with progress.stage(f"deriving {robot.name}'s dynamics in sympy"):
        text = (base_parameters_text if args.base_parameters else dynamics_text)(robot, latex=args.latex)
    print(text)
    return 0
