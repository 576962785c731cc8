"""Stage 9, cli: the ``ctgen`` command line; parses options and calls the stages.

Input errors (bad spec, bad option value) print one line on stderr and exit with status 2;
``validate`` exits 1 when a check fails.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gen import spec as spec_stage
from gen.errors import BuildError, SpecError, UsageError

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
    parser.add_argument("spec", metavar="SPEC", help="built-in robot name (e.g. planar2) or path to a .toml spec")
    parser.add_argument("--name", help="override the robot name, the prefix of every C symbol")


def _generate(args) -> int:
    from gen import pipeline

    spec = spec_stage.load(args.spec, args.name)
    out = Path(args.output) if args.output else Path("generated") / spec.name
    sources = pipeline.generated_sources(spec, args.spec, args.symbolic_params, args.model_error)
    for path in sources.write(out):
        print(path)
    return 0


def _derive(args) -> int:
    from gen import report

    spec = spec_stage.load(args.spec, args.name)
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

    spec = spec_stage.load(args.spec, args.name)
    if spec.explicit is not None:
        raise UsageError(f"{spec.source}: validate checks a kinematic chain against Newton-Euler, and an "
                         "explicit-dynamics spec has none; use ctgen audit and ctgen derivatives")
    report = validate.validate(spec, samples=args.samples, seed=args.seed)
    print(report.table())
    return 0 if report.passed else EXIT_CHECK_FAILED


def _bench(args) -> int:
    from gen import bench

    spec = spec_stage.load(args.spec, args.name)
    print(bench.run(spec, calls=args.calls).table())
    return 0


def _audit(args) -> int:
    from gen import audit

    report = audit.run(spec_stage.load(args.spec, args.name))
    print(report.text())
    return 0 if report.consistent else EXIT_CHECK_FAILED


def _derivatives(args) -> int:
    from gen import derivatives

    report = derivatives.compare(spec_stage.load(args.spec, args.name), args.spec, samples=args.samples,
                                 seed=args.seed)
    print(report.table())
    return 0 if report.passed else EXIT_CHECK_FAILED


def _robustness(args) -> int:
    from gen import robustness

    return robustness.run_command(args)


def parser() -> argparse.ArgumentParser:
    from gen import simulate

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
    p.set_defaults(run=_validate)

    p = verbs.add_parser("bench", help="ns per call of each generated function, timed in C")
    _add_spec(p)
    p.add_argument("--calls", type=int, default=200000, help="calls per timing (default 200000)")
    p.set_defaults(run=_bench)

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
    except BuildError as exc:
        print(f"ctgen {args.verb}: build failed: {exc}", file=sys.stderr)
        return EXIT_CHECK_FAILED


if __name__ == "__main__":
    sys.exit(main())
