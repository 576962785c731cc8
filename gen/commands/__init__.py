"""Commands: the ``ctgen`` command line, one module per verb.

Each verb module has ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args)``,
which returns the exit status: 0 success, 1 a check failed (or a build or a simulation
did), 2 bad input, reported as one line on stderr naming the file, the field and the
problem, with no traceback.
"""

from __future__ import annotations

import sys

from ctgen.commands import (
    audit,
    bench,
    build,
    demo,
    derivatives,
    derive,
    generate,
    robustness,
    simulate,
    validate,
)
from ctgen.commands.options import EXIT_CHECK_FAILED, EXIT_INPUT_ERROR, Parser
from ctgen.common.errors import BuildError, SimulationError, SpecError, UsageError

#: Every verb, in the order ``ctgen --help`` lists them.
VERBS = {
    "demo": demo, "generate": generate, "simulate": simulate, "validate": validate, "bench": bench,
    "derive": derive, "build": build, "audit": audit, "derivatives": derivatives, "robustness": robustness,
}

DESCRIPTION = (
    "Derive robot-arm dynamics symbolically and generate self-contained C for M(q), N(q, dq), "
    "their Jacobians and computed-torque control laws; compile, simulate, validate and analyse "
    "it. SPEC is a built-in robot (planar2, puma560, stanford, egeland3, egeland3c), a .toml "
    "spec or a .urdf file."
)


def parser() -> Parser:
    top = Parser(prog="ctgen", description=DESCRIPTION,
                 epilog="'ctgen VERB --help' lists a verb's options; the docs/ folder has the reference.")
    verbs = top.add_subparsers(dest="verb", required=True, metavar="VERB", parser_class=Parser)
    for name, module in VERBS.items():
        sub = verbs.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(sub)
        sub.set_defaults(run=module.run)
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
