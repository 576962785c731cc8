"""Commands, generate: ``ctgen generate SPEC [-o DIR] [--name NAME] [--symbolic-params] ...``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ctgen.codegen.emit import banner_source
from ctgen.codegen.pipeline import (
    AUTO,
    FORMULATION_CHOICES,
    GenerationOptions,
    check_overwrite,
    generate,
    generated_file_names,
    generation_spec,
)
from ctgen.commands import options
from ctgen.common import progress

HELP = "emit the C for a robot spec"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    parser.add_argument("-o", "--output", metavar="DIR", help="output folder (default generated/<robot>/)")
    add_generation_arguments(parser)
    parser.add_argument("--force", action="store_true",
                        help="overwrite DIR even when it holds code generated from another spec")


def add_generation_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of GenerationOptions."""
    parser.add_argument("--symbolic-params", action="store_true",
                        help="keep the spec's parameters as a runtime input p of every function (a URDF arm's: its "
                             "inertial parameters, 10 per body and friction and armature per joint, named by link "
                             "and joint)")
    parser.add_argument("--formulation", choices=FORMULATION_CHOICES, default=None,
                        help="how id, ct_pd and N are computed: recursive Newton-Euler, Lagrange's M a + N, "
                             "or auto (default), the one with fewer operations")
    parser.add_argument("--control-law", choices=FORMULATION_CHOICES, default=None, dest="control_law",
                        help=argparse.SUPPRESS)  # the old name of --formulation, deprecated
    parser.add_argument("--frame", action="append", default=[], metavar="LINK",
                        help="also emit <r>_fk_LINK, <r>_J_LINK, <r>_Jdot_dq_LINK for this frame (repeatable): a "
                             "URDF link (fixed frames such as a flange or TCP included), a TOML joint's name or its "
                             "[tool]; the tip frame's functions are always there")
    parser.add_argument("--model-error", action="store_true",
                        help="append model-error scales mc_ij, nc_i (nominal 1) to p, for mismatched controllers; "
                             "implies --symbolic-params")


def generation_options(args) -> GenerationOptions:
    formulation = args.formulation
    if args.control_law is not None:
        print(f"ctgen {args.verb}: --control-law is deprecated and will be removed; use --formulation",
              file=sys.stderr)
        formulation = formulation or args.control_law
    return GenerationOptions(symbolic_parameters=args.symbolic_params, formulation=formulation or AUTO,
                             model_error=args.model_error, frames=tuple(args.frame))


def run(args) -> int:
    generation = generation_options(args)
    spec = generation_spec(options.load_spec(args), generation)
    out = options.check_output_folder(args.output or str(Path("generated") / spec.name), "-o")
    if not args.force:
        check_overwrite(out, generated_file_names(spec.name), spec.digest, banner_source(spec))  # before the work: a quick refusal
    with progress.stage(f"deriving and emitting {spec.name}'s C"):
        code = generate(spec, generation)
    written = code.write(out, force=args.force)
    for line in written_lines(written, code.robot, code.quantities):
        print(line)
    return 0


def written_lines(paths: list, robot: str, quantities: tuple) -> list[str]:
    """The files written, one per line, the per-function sources as one line (a 7-joint
    arm has some forty): ``DIR/<r>_<quantity>.c, one per function: M N ... (27)``."""
    sources = {f"{robot}_{q}.c" for q in quantities}
    lines = [str(p) for p in paths if p.name not in sources]
    folder = Path(paths[0]).parent
    return [*lines, f"{folder / robot}_<quantity>.c, one per function: {' '.join(quantities)} ({len(quantities)})"]
