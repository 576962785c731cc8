"""Stage 9, cli: the ``ctgen`` command line; parses options and calls the stages.

Input errors (bad spec, bad option value) print one line on stderr and exit with status 2;
``validate`` exits 1 when a check fails.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gen import spec as spec_stage
from gen.errors import BuildError, SimulationError, SpecError, UsageError

EXIT_INPUT_ERROR = 2
EXIT_CHECK_FAILED = 1


class _Parser(argparse.ArgumentParser):
    """argparse with the project's convention: one line on stderr, exit status 2."""

    def error(self, message):
        self.exit(EXIT_INPUT_ERROR, f"{self.prog}: {message}\n")


def _add_samples(parser, default: int):
    parser.add_argument("--samples", type=int, default=default, help=f"random states (default {default})")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default 1)")


def _add_spec(parser):
    from gen import simulate

    parser.add_argument("spec", metavar="SPEC",
                        help="built-in robot name (e.g. planar2), or path to a .toml spec or a .urdf")
    parser.add_argument("--name", help="override the robot name, the prefix of every C symbol")
    urdf = parser.add_argument_group("URDF input")
    urdf.add_argument("--base", metavar="LINK", help="first link of the chain (default: the root)")
    urdf.add_argument("--tip", metavar="LINK", help="last link of the chain (default: the end of the longest chain)")
    urdf.add_argument("--lock", metavar="JOINT=VALUE[,...]", type=simulate.assignments, action="append", default=[],
                      help="hold a joint at VALUE (rad or m); joints off the chain are held at 0")
    urdf.add_argument("--no-friction", action="store_true", help="ignore <dynamics damping friction>")


def _locks(args) -> dict:
    return {name: value for given in args.lock for name, value in given.items()}


def load_spec(args):
    """The spec named on the command line, with a URDF's chain selection."""
    from gen import urdf

    selection = urdf.ChainSelection(base=args.base, tip=args.tip, locks=_locks(args),
                                    friction=not args.no_friction)
    return spec_stage.load(args.spec, args.name, selection)


def _generate(args) -> int:
    from gen import pipeline

    spec = load_spec(args)
    out = Path(args.output) if args.output else Path("generated") / spec.name
    sources = pipeline.generated_sources(spec, args.spec, args.symbolic_params, args.control_law,
                                         args.model_error)
    for path in sources.write(out):
        print(path)
    return 0


def _derive(args) -> int:
    from gen import report

    spec = load_spec(args)
    print(report.dynamics_text(spec, latex=args.latex))
    return 0


def _simulate(args) -> int:
    from gen import simulate

    return simulate.run_command(args)


def _demo(args) -> int:
    from gen import simulate

    return simulate.demo_command(args)


def _validate(args) -> int:
    from gen import validate

    spec = load_spec(args)
    if spec.explicit is not None:
        raise UsageError(f"{spec.source}: validate checks a kinematic chain against Newton-Euler, and an "
                         "explicit-dynamics spec has none; use ctgen audit and ctgen derivatives")
    if args.against == "pinocchio":
        report = validate.validate_against_pinocchio(spec, samples=args.samples, seed=args.seed,
                                                     locks=_locks(args))
    else:
        report = validate.validate(spec, samples=args.samples, seed=args.seed)
    print(report.table())
    return 0 if report.passed else EXIT_CHECK_FAILED


def _bench(args) -> int:
    from gen import bench

    spec = load_spec(args)
    print(bench.run(spec, calls=args.calls, compare=not args.quick, load=lambda: load_spec(args)).table())
    return 0


def _build(args) -> int:
    from gen import targets

    return targets.build_command(args)


def _audit(args) -> int:
    from gen import audit

    report = audit.run(load_spec(args))
    print(report.text())
    return 0 if report.consistent else EXIT_CHECK_FAILED


def _derivatives(args) -> int:
    from gen import derivatives

    report = derivatives.compare(load_spec(args), args.spec, samples=args.samples,
                                 seed=args.seed)
    print(report.table())
    return 0 if report.passed else EXIT_CHECK_FAILED


def _robustness(args) -> int:
    from gen import robustness

    return robustness.run_command(args)


def parser() -> argparse.ArgumentParser:
    from gen import functions, simulate, targets

    top = _Parser(prog="ctgen", description=__doc__.splitlines()[0].split(": ", 1)[1])
    verbs = top.add_subparsers(dest="verb", required=True, metavar="VERB", parser_class=_Parser)

    p = verbs.add_parser("demo", help="Example 3.4-1 end to end on planar2")
    simulate.add_output_options(p)
    p.set_defaults(run=_demo)

    p = verbs.add_parser("generate", help="emit the C for a robot spec")
    _add_spec(p)
    p.add_argument("-o", "--output", metavar="DIR", help="output folder (default generated/<robot>/)")
    p.add_argument("--symbolic-params", action="store_true",
                   help="keep the spec's parameters as a runtime input p of every function")
    p.add_argument("--control-law", choices=("auto", *functions.CONTROL_LAWS), default=functions.DEFAULT_CONTROL_LAW,
                   help="formulation of id, ct_pd and N: recursive Newton-Euler, Lagrange's M a + N, "
                        "or auto (default), the one with fewer operations")
    p.add_argument("--model-error", action="store_true",
                   help="append model-error scales mc_ij, nc_i (nominal 1) to p, for mismatched controllers; "
                        "implies --symbolic-params")
    p.set_defaults(run=_generate)

    p = verbs.add_parser("simulate", help="closed-loop simulation in the C runtime")
    _add_spec(p)
    simulate.add_simulation_options(p)
    simulate.add_output_options(p)
    p.set_defaults(run=_simulate)

    p = verbs.add_parser("validate", help="generated C against independent numeric references")
    _add_spec(p)
    _add_samples(p, 200)
    p.add_argument("--against", choices=("references", "pinocchio"), default="references",
                   help="ctgen's own references (Newton-Euler, identities, finite differences; default) "
                        "or Pinocchio's algorithms (needs the pin wheel)")
    p.set_defaults(run=_validate)

    p = verbs.add_parser("bench", help="ns per call of each generated function, timed in C")
    _add_spec(p)
    p.add_argument("--calls", type=int, default=200000, help="calls per timing (default 200000)")
    p.add_argument("--quick", action="store_true",
                   help="only the generated functions: no other formulation, Pinocchio or generation timing")
    p.set_defaults(run=_bench)

    p = verbs.add_parser("build", help="compile the generated C and the runtime for a target")
    _add_spec(p)
    p.add_argument("--target", required=True, choices=sorted(targets.TARGETS),
                   help="host (cc), host-gcc, host-clang, aarch64-linux-gnu (run under qemu-aarch64), "
                        "cortex-m4f (arm-none-eabi static library)")
    p.add_argument("--real", choices=(*targets.PRECISIONS, "both"), default="double",
                   help="casadi_real and ctgen_real: double (default), float, or both in turn")
    p.add_argument("-o", "--output", metavar="DIR", help="output folder (default build/<robot>/<target>/)")
    p.add_argument("--run", action="store_true", dest="run_on_target",
                   help="run Example 3.4-1 on the target and compare its CSV with the host's")
    p.set_defaults(run=_build)

    p = verbs.add_parser("derive", help="print the derived M, V, G, F, N")
    _add_spec(p)
    p.add_argument("--latex", action="store_true", help="print LaTeX instead of plain text")
    p.set_defaults(run=_derive)

    p = verbs.add_parser("audit", help="physical consistency of a model; exit 1 on an inconsistency")
    _add_spec(p)
    p.set_defaults(run=_audit)

    p = verbs.add_parser("derivatives", help="Jacobians by sympy, CasADi AD, finite differences and generated C")
    _add_spec(p)
    _add_samples(p, 50)
    p.set_defaults(run=_derivatives)

    p = verbs.add_parser("robustness", help="Egeland (1986) inclusion regions, eigenvalues, sweeps")
    _add_spec(p)
    from gen import robustness

    robustness.add_options(p)
    p.set_defaults(run=_robustness)
    return top


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except (SpecError, UsageError) as exc:
        print(f"ctgen {args.verb}: {exc}", file=sys.stderr)
        return EXIT_INPUT_ERROR
    except SimulationError as exc:
        print(f"ctgen {args.verb}: {exc}", file=sys.stderr)
        return EXIT_CHECK_FAILED
    except BuildError as exc:
        print(f"ctgen {args.verb}: build failed: {exc}", file=sys.stderr)
        return EXIT_CHECK_FAILED


if __name__ == "__main__":
    sys.exit(main())
