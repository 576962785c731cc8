"""Commands, derive: ``ctgen derive SPEC [--latex]``, the derived M, V, G, F, N."""

from __future__ import annotations

import argparse

from ctgen.commands import options
from ctgen.dynamics.display import dynamics_text

HELP = "print the derived M, V, G, F, N"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    parser.add_argument("--latex", action="store_true", help="print LaTeX instead of plain text")


def run(args) -> int:
    print(dynamics_text(options.load_spec(args), latex=args.latex))
    return 0
