"""Commands, build: ``ctgen build SPEC --target NAME [--real double|float|both] [-o DIR] [--run]``."""

from __future__ import annotations

import argparse
from pathlib import Path

from ctgen.build import targets
from ctgen.commands import options
from ctgen.common.errors import EXIT_CHECK_FAILED

HELP = "compile the generated C and the runtime for a target"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    parser.add_argument("--target", required=True, choices=sorted(targets.TARGETS),
                        help="host (cc), host-gcc, host-clang, aarch64-linux-gnu (run under qemu-aarch64), "
                             "cortex-m4f (arm-none-eabi static library, run on QEMU's mps2-an386)")
    parser.add_argument("--real", choices=(*targets.PRECISIONS, "both"), default="double",
                        help="casadi_real and ctgen_real: double (default), float, or both in turn")
    parser.add_argument("-o", "--output", metavar="DIR", help="output folder (default build/<robot>/<target>/)")
    parser.add_argument("--run", action="store_true", dest="run_on_target",
                        help="run Example 3.4-1 and every generated function (ctgen_call) on the target and "
                             "compare them with the host's; Lambda and osc on the scale of their conditioning, "
                             "near-singular inputs set aside and counted")


def run(args) -> int:
    target = targets.TARGETS[args.target]
    spec = options.load_spec(args)
    targets.require_tools(target, args.run_on_target)
    out = options.check_output_folder(args.output or str(Path("build") / spec.name / target.name), "-o")
    reals = targets.PRECISIONS if args.real == "both" else (args.real,)
    lines = targets.build_target(spec, target, reals, out, args.run_on_target)
    print("\n".join(lines))
    return EXIT_CHECK_FAILED if any(line.endswith("FAILED") for line in lines) else 0
