"""Commands, export: ``ctgen export SPEC [--mjcf F [--step S]] [--casadi DIR [--symbolic-params ...]]``,
the arm as a MuJoCo model and its dynamics as serialized CasADi Functions."""

from __future__ import annotations

import argparse
import errno
import json
import sys
from pathlib import Path

from ctgen.codegen.mjcf import chain_mjcf
from ctgen.codegen.pipeline import GenerationOptions
from ctgen.commands import options
from ctgen.common import progress
from ctgen.common.errors import UsageError
from ctgen.common.files import staged_all
from ctgen.common.text import one_line, quoted
from ctgen.simulate.example import example_3_4_1
from ctgen.simulate.mujoco_plant import exported_mjcf

HELP = "write the arm as a model for another tool (--mjcf: MuJoCo; --casadi: CasADi Functions)"

#: The index ``--casadi DIR`` writes beside the Functions.
CASADI_INDEX = "index.json"
#: What the index's ``format`` says, for a reader to check.
CASADI_FORMAT = "ctgen-casadi-export-1"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    parser.add_argument("--mjcf", metavar="F",
                        help="write MJCF: for a chain spec one body per joint with its inertial, gravity and "
                             "capsules for looks; for a URDF, MuJoCo's own MJCF of it (needs ctgen[mujoco])")
    parser.add_argument("--step", type=options.positive, default=example_3_4_1().step,
                        help=f"the model's RK4 timestep (s, default {example_3_4_1().step:g})")
    parser.add_argument("--casadi", metavar="DIR",
                        help="write every generated function (M, N, fd, id, step, fk, J, the laws, ...) as a "
                             "serialized CasADi SX Function, DIR/<robot>_<quantity>.casadi (Function.save; "
                             "casadi::Function::load in C++, casadi.Function.load in Python), and "
                             f"DIR/{CASADI_INDEX} listing them with their ports and the parameters; the options "
                             "below shape them as they shape ctgen generate's C")
    generation = parser.add_argument_group("CasADi functions (with --casadi)")
    options.add_generation_arguments(generation)


def run(args) -> int:
    generation = options.generation_options(args)
    if not args.casadi and generation != GenerationOptions():
        raise UsageError("--symbolic-params, --formulation, --frame and --model-error shape the CasADi Functions: "
                         "they need --casadi DIR")
    if not args.mjcf and not args.casadi:
        raise UsageError("nothing to export: give --mjcf F or --casadi DIR (or both)")
    if args.mjcf:
        options.check_output_file(args.mjcf, "--mjcf", (".xml", ".mjcf"))
    spec = options.load_spec(args)
    if args.casadi:
        check_casadi_folder(args.casadi, spec.name)
    outputs = {}  # path -> text, or a Function to save
    if args.mjcf:
        outputs[Path(args.mjcf)] = mjcf_text(spec, args.step)
    lines = []
    if args.casadi:
        from ctgen.api import casadi_functions  # the API's imports (robustness, scipy) only when used

        folder = Path(args.casadi)
        with progress.stage(f"deriving {spec.name}'s CasADi functions"):
            functions, parameters = casadi_functions(spec, generation)
        outputs.update({folder / f"{f.function.name()}.casadi": f.function for f in functions})
        outputs[folder / CASADI_INDEX] = json.dumps(casadi_index(spec.name, generation, functions, parameters),
                                                    indent=1) + "\n"
        quantities = " ".join(f.quantity for f in functions)
        lines = [str(folder / CASADI_INDEX),
                 f"{folder / spec.name}_<quantity>.casadi, one per function: {quantities} ({len(functions)})"]
    write_all(outputs)
    print("\n".join([f"wrote {args.mjcf}"] * bool(args.mjcf) + [f"wrote {line}" for line in lines]))
    return 0


def check_casadi_folder(path: str, robot: str) -> None:
    """UsageError unless ``--casadi`` can be written before any work: a folder (or one to
    make) where neither the index nor a ``<robot>_*.casadi`` is a folder."""
    folder = options.check_output_folder(path, "--casadi")
    clashes = [folder / CASADI_INDEX] + (sorted(folder.glob(f"{robot}_*.casadi")) if folder.is_dir() else [])
    for entry in clashes:
        if entry.is_dir():
            raise UsageError(f"--casadi {quoted(path)}: {quoted(entry.name)} is a folder, where a file would be written")


def mjcf_text(spec, step: float) -> str:
    """The MJCF of ``spec``, MuJoCo's warnings about it printed."""
    if spec.selection is None:
        return chain_mjcf(spec, step)
    text, warnings = exported_mjcf(spec, step)
    for line in warnings:
        print(f"ctgen export: warning: MuJoCo: {line}", file=sys.stderr)
    return text


def write_all(outputs: dict) -> None:
    """Every output (path -> text, or a casadi.Function to ``save``), all together or none
    (ctgen.common.files.staged_all): a file they would replace survives a failure."""
    with staged_all(list(outputs)) as temporaries:
        for temporary, (path, content) in zip(temporaries, outputs.items()):
            if isinstance(content, str):
                temporary.write_text(content, encoding="utf-8", newline="\n")
                continue
            try:
                content.save(str(temporary))
            except RuntimeError as exc:  # CasADi's: it could not write the file
                raise OSError(errno.EIO, f"CasADi could not save it ({one_line(str(exc))})", str(path)) from None


def ports(port_list) -> list[dict]:
    return [{"name": p.name, "rows": p.rows, "cols": p.cols, "doc": p.doc} for p in port_list]


def casadi_index(robot: str, generation: GenerationOptions, functions: list, parameters: tuple) -> dict:
    """What ``DIR/index.json`` holds: the robot, the options, the parameters of ``p`` (name,
    nominal value, in order; empty when compiled in) and per function its quantity, file,
    CasADi name and ports (name, rows, cols, doc)."""
    return {
        "format": CASADI_FORMAT,
        "robot": robot,
        "options": list(generation.flags()),
        "parameters": [{"name": name, "nominal": value} for name, value in parameters],
        "functions": [{"quantity": f.quantity, "file": f"{f.function.name()}.casadi", "name": f.function.name(),
                       "inputs": ports(f.inputs), "outputs": ports(f.outputs)} for f in functions],
    }
