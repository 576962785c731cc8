"""Commands, options: the option types and option groups that several verbs share.

Input errors (a bad spec, a bad option value) print one line on stderr and exit with
status 2 (:class:`Parser`, and :func:`ctgen.commands.main` for errors found later).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

import ctgen.spec
from ctgen.codegen.pipeline import AUTO, FORMULATION_CHOICES, GenerationOptions
from ctgen.common.errors import EXIT_INPUT_ERROR, UsageError
from ctgen.common.text import quoted
from ctgen.spec.expressions import magnitude_problem
from ctgen.spec.payload import Payload, parse_option
from ctgen.spec.types import ChainSelection, RobotSpec


class Parser(argparse.ArgumentParser):
    """argparse with the project's convention: one line on stderr, exit status 2."""

    def error(self, message):
        self.exit(EXIT_INPUT_ERROR, f"{self.prog}: {message}\n")


# -- option types ---------------------------------------------------------------------------


def _numbers(text: str, finite: bool) -> list:
    """``1,2,3`` -> list of floats; non-finite ones refused when ``finite``, NaN always."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        also = "" if finite else ", inf or -inf"
        raise argparse.ArgumentTypeError(f"not a comma-separated list of numbers{also}: {quoted(text)}") from None
    if not all(math.isfinite(v) for v in values) if finite else any(math.isnan(v) for v in values):
        raise argparse.ArgumentTypeError(f"{'non-finite value' if finite else 'NaN'} in {quoted(text)}")
    return values


def vector(text: str) -> list:
    """``1.5`` or ``1,2,3`` -> list of finite floats."""
    return _numbers(text, finite=True)


def bound_vector(text: str) -> list:
    """``0`` or ``-inf,0,inf`` -> list of floats, each finite or an infinity (a bound)."""
    return _numbers(text, finite=False)


def positive_vector(text: str) -> list:
    values = vector(text)
    if not all(v > 0 for v in values):
        raise argparse.ArgumentTypeError(f"every value must be > 0, got {quoted(text)}")
    return values


def finite(text: str) -> float:
    """One finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {quoted(text)}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {quoted(text)}")
    return value


def positive(text: str) -> float:
    """One finite number > 0."""
    value = finite(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {quoted(text)}")
    return value


def integer(text: str) -> int:
    """One integer (its range is the option's to check)."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {quoted(text)}") from None


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {quoted(text)}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {quoted(text)}")
    return value


def _assignment(item: str, separator_at: int) -> tuple[str, float] | None:
    """(name, number) of ``item`` split at the '=' at ``separator_at``; None when there is
    no name or no finite number there."""
    name, value = item[:separator_at].strip(), item[separator_at + 1:]
    try:
        number = float(value)
    except ValueError:
        return None
    return (name, number) if name and math.isfinite(number) else None


def _checked(pairs: list) -> dict:
    for name, number in pairs:
        problem = magnitude_problem(number)
        if problem:
            raise argparse.ArgumentTypeError(f"{quoted(name)}: {problem}")
    return dict(pairs)


def assignments(text: str) -> dict:
    """``name=value,name=value`` -> dict, values finite numbers."""
    pairs = [_assignment(item, item.find("=")) if "=" in item else None for item in text.split(",")]
    if None in pairs:
        raise argparse.ArgumentTypeError(f"expected NAME=NUMBER[,NAME=NUMBER...], got {quoted(text)}")
    return _checked(pairs)


def lock_assignments(text: str) -> dict:
    """``--lock``'s value: ``JOINT=VALUE[,JOINT=VALUE...]``, or one joint whose name holds a
    ',' or a '=' (a URDF's names may), ``JOINT=VALUE`` alone in its ``--lock``, the value
    after the last '=' (as the banner's regenerate command writes it)."""
    try:
        return assignments(text)
    except argparse.ArgumentTypeError:
        whole = _assignment(text, text.rfind("=")) if "=" in text else None
        if whole is None:
            raise argparse.ArgumentTypeError(f"expected JOINT=NUMBER[,JOINT=NUMBER...], or one JOINT=NUMBER whose "
                                             f"name holds ',' or '=', got {quoted(text)}") from None
        return _checked([whole])


def payload(text: str) -> Payload:
    """``MASS[,CX,CY,CZ[,IXX,IYY,IZZ,IXY,IXZ,IYZ]]`` -> Payload (checked when attached)."""
    try:
        return parse_option(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


#: What ``--payload`` and ``--plant-payload`` take, for their help texts.
PAYLOAD_HELP = ("MASS[,CX,CY,CZ[,IXX,IYY,IZZ,IXY,IXZ,IYZ]]: kg; centre of mass in the body's frame (m, "
                "default 0); inertia about that centre (kg m^2, default 0)")


def merged(dicts: list) -> dict:
    """The dicts of a repeatable ``assignments`` option as one (later values win)."""
    return {k: v for d in dicts for k, v in d.items()}


# -- option groups --------------------------------------------------------------------------


def add_spec_arguments(parser: argparse.ArgumentParser) -> None:
    """SPEC, --name and the URDF chain selection (every verb but demo)."""
    parser.add_argument("spec", metavar="SPEC",
                        help="built-in robot name (e.g. planar2), or path to a .toml spec or a .urdf")
    parser.add_argument("--name", help="override the robot name, the prefix of every C symbol")
    urdf = parser.add_argument_group("URDF input")
    urdf.add_argument("--base", metavar="LINK", help="first link of the chain (default: the root)")
    urdf.add_argument("--tip", metavar="LINK", help="last link of the chain (default: the end of the longest chain)")
    urdf.add_argument("--lock", metavar="JOINT=VALUE[,...]", type=lock_assignments, action="append", default=[],
                      help="hold a joint at VALUE (rad or m); joints off the chain are held at 0 (a joint whose name "
                           "holds ',' or '=': alone in its --lock, the value after the last '=')")
    urdf.add_argument("--no-friction", action="store_true", help="ignore <dynamics damping friction>")
    group = parser.add_argument_group("payload")
    group.add_argument("--payload", type=payload, metavar="MASS[,...]",
                       help=f"a payload merged into a body (replaces the spec's [payload]): {PAYLOAD_HELP}")
    group.add_argument("--payload-link", metavar="NAME",
                       help="the body carrying --payload: a joint's name or a URDF link (default the last moving body)")


def selection(args) -> ChainSelection:
    return ChainSelection(base=args.base, tip=args.tip, locks=merged(args.lock), friction=not args.no_friction)


def payload_argument(args) -> Payload | None:
    """The --payload of the command line on its --payload-link, or None."""
    if args.payload is None:
        if args.payload_link is not None:
            raise UsageError("--payload-link needs --payload")
        return None
    return Payload(args.payload.mass, args.payload.com, args.payload.inertia, args.payload_link)


def load_spec(args) -> RobotSpec:
    """The spec named on the command line, with a URDF's chain selection and a payload."""
    return ctgen.spec.load(args.spec, args.name, selection(args), payload_argument(args))


def add_cluster_arguments(group, work: str) -> None:
    """``--workers``, ``--scheduler`` and the TLS files of a verb that runs ``work`` (``"run the
    sweeps"``) on Dask (ctgen.robustness.distributed; parsed by commands.robustness.cluster)."""
    group.add_argument("--workers", type=positive_int,
                       help=f"{work} on a Dask LocalCluster of this many worker processes (default: threads)")
    group.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                       help=f"{work} on an existing Dask cluster (tcp:// or tls://; a cluster runs whatever its "
                            "clients send: bind it to a private interface or require TLS, docs/robustness.md)")
    group.add_argument("--tls-ca-file", metavar="PEM", help="with a tls:// scheduler: the CA of the cluster's certificates")
    group.add_argument("--tls-cert", metavar="PEM", help="with a tls:// scheduler: this client's certificate")
    group.add_argument("--tls-key", metavar="PEM", help="with a tls:// scheduler: this client's private key")


def write_texts(outputs: list, texts: list) -> None:
    """Write ``texts`` to ``outputs`` all together or none (ctgen.common.files.staged_all),
    then print ``wrote PATH`` for each."""
    from ctgen.common.files import staged_all

    with staged_all(outputs) as temporaries:
        for temporary, text in zip(temporaries, texts):
            temporary.write_text(text, encoding="utf-8")
    for path in outputs:
        print(f"wrote {path}")


def add_samples(parser: argparse.ArgumentParser, default: int) -> None:
    parser.add_argument("--samples", type=positive_int, default=default, help=f"random states (default {default})")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default 1)")


def add_outputs(parser: argparse.ArgumentParser, csv: str | None = None, plot: str | None = None) -> None:
    csv_default = f" (default {csv})" if csv else ""
    plot_default = f" (default {plot})" if plot else ""
    parser.add_argument("--csv", metavar="F", default=csv, help=f"write the logged run as CSV{csv_default}")
    parser.add_argument("--plot", metavar="F", default=plot, help=f"write a PNG of errors and torques{plot_default}")


# -- output paths, checked before any work ---------------------------------------------------


def _writable_folder(folder: Path) -> bool:
    return os.access(folder, os.W_OK | os.X_OK)


def check_output_file(path: str, option: str, suffixes: tuple = ()) -> Path:
    """UsageError unless a file can be written at ``path`` (its folder exists and is
    writable, it is not a folder, and it ends in one of ``suffixes`` if given)."""
    target = Path(path)
    if target.is_dir():
        raise UsageError(f"{option} {quoted(path)}: is a folder, not a file")
    if suffixes and target.suffix.lower() not in suffixes:
        raise UsageError(f"{option} {quoted(path)}: must end in {' or '.join(suffixes)}")
    folder = target.parent
    if not folder.is_dir():
        raise UsageError(f"{option} {quoted(path)}: the folder {quoted(str(folder))} does not exist")
    if not _writable_folder(folder):
        raise UsageError(f"{option} {quoted(path)}: the folder {quoted(str(folder))} is not writable")
    return target


def check_output_folder(path: str, option: str) -> Path:
    """UsageError unless ``path`` is a writable folder or can be made one (its nearest
    existing ancestor is a writable folder)."""
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise UsageError(f"{option} {quoted(path)}: exists and is not a folder")
    ancestor = target
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise UsageError(f"{option} {quoted(path)}: {quoted(str(ancestor))} is a file, not a folder")
    if not _writable_folder(ancestor):
        raise UsageError(f"{option} {quoted(path)}: {quoted(str(ancestor))} is not writable")
    return target


def _same_file(a: str, b: str) -> bool:
    """Whether two paths name one file: the same inode when both exist (a link, another
    spelling of the path), else the same resolved path."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return Path(a).resolve() == Path(b).resolve()


def check_not_inputs(outputs: list, inputs: list) -> None:
    """UsageError when an output (option, path) is one of the command's input files
    (option, path): writing it would replace what the command reads. Paths that are None
    are not given."""
    for out_option, out_path in outputs:
        for in_option, in_path in inputs:
            if out_path and in_path and Path(in_path).exists() and _same_file(out_path, in_path):
                raise UsageError(f"{out_option} {quoted(str(out_path))}: is the input {in_option}; "
                                 "write the output elsewhere")


def check_outputs(args) -> None:
    """The --csv (any name) and --plot (a .png) of simulate and demo."""
    if args.csv:
        check_output_file(args.csv, "--csv")
    if args.plot:
        check_output_file(args.plot, "--plot", (".png",))
    if args.csv and args.plot and Path(args.csv).resolve() == Path(args.plot).resolve():
        raise UsageError("--csv and --plot name the same file")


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
