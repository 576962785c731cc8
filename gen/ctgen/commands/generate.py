"""Commands, generate: ``ctgen generate SPEC [-o DIR] [--name NAME] [--symbolic-params] ...``."""

from __future__ import annotations

import argparse
from pathlib import Path

from ctgen.codegen.emit import banner_source
from ctgen.codegen.pipeline import (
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
    options.add_generation_arguments(parser)
    parser.add_argument("--force", action="store_true",
                        help="overwrite DIR even when it holds code generated from another spec")


def run(args) -> int:
    generation = options.generation_options(args)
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
