"""Commands, export: ``ctgen export SPEC --mjcf F [--step S]``, the arm as a MuJoCo model."""

from __future__ import annotations

import argparse
import sys

from ctgen.codegen.mjcf import chain_mjcf
from ctgen.commands import options
from ctgen.common.errors import UsageError
from ctgen.common.files import write_text
from ctgen.simulate.example import example_3_4_1
from ctgen.simulate.mujoco_plant import exported_mjcf

HELP = "write the arm as a model for another tool (--mjcf: MuJoCo)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    parser.add_argument("--mjcf", metavar="F",
                        help="write MJCF: for a chain spec one body per joint with its inertial, gravity and "
                             "capsules for looks; for a URDF, MuJoCo's own MJCF of it (needs ctgen[mujoco])")
    parser.add_argument("--step", type=options.positive, default=example_3_4_1().step,
                        help=f"the model's RK4 timestep (s, default {example_3_4_1().step:g})")


def run(args) -> int:
    if not args.mjcf:
        raise UsageError("nothing to export: give --mjcf F")
    options.check_output_file(args.mjcf, "--mjcf", (".xml", ".mjcf"))
    spec = options.load_spec(args)
    warnings = []
    if spec.selection is None:
        text = chain_mjcf(spec, args.step)
    else:
        text, warnings = exported_mjcf(spec, args.step)
    for line in warnings:
        print(f"ctgen export: warning: MuJoCo: {line}", file=sys.stderr)
    write_text(args.mjcf, text)
    print(f"wrote {args.mjcf}")
    return 0
