"""Commands, validate: ``ctgen validate SPEC [--samples N] [--seed S] [--against pinocchio|mujoco]``."""

from __future__ import annotations

import argparse

from ctgen.commands import options
from ctgen.common import progress
from ctgen.common.errors import EXIT_CHECK_FAILED, UsageError
from ctgen.verify import validate

HELP = "generated C against independent numeric references"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    options.add_samples(parser, 200)
    parser.add_argument("--against", choices=("references", "pinocchio", "mujoco"), default="references",
                        help="ctgen's own references (Newton-Euler, identities, finite differences; default), "
                             "Pinocchio's algorithms (needs the pin wheel) or MuJoCo's (M, N, G, id, fd of the "
                             "exported MJCF or of the URDF; needs ctgen[mujoco])")


def run(args) -> int:
    spec = options.load_spec(args)
    if spec.explicit is not None:
        raise UsageError(f"{spec.source}: validate checks a kinematic chain against Newton-Euler, and an "
                         "explicit-dynamics spec has none; use ctgen audit and ctgen derivatives")
    with progress.stage(f"validating {spec.name} against {args.against} at {args.samples} states"):
        if args.against == "pinocchio":
            report = validate.validate_against_pinocchio(spec, samples=args.samples, seed=args.seed,
                                                         locks=options.merged(args.lock))
        elif args.against == "mujoco":
            report = validate.validate_against_mujoco(spec, samples=args.samples, seed=args.seed)
        else:
            report = validate.validate(spec, samples=args.samples, seed=args.seed)
    print(report.table())
    return 0 if report.passed else EXIT_CHECK_FAILED
