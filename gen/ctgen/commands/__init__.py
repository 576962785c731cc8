"""Commands: the ``ctgen`` command line, one module per verb.

Each verb module has ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args)``,
which returns the exit status: 0 success, 1 a check failed (or a build or a simulation
did), 2 bad input, reported as one line on stderr naming the file, the field and the
problem, with no traceback.
"""

from __future__ import annotations

import importlib
import sys
import warnings

# only what is light here: a Ctrl-C while the rest is imported (numpy, sympy: half a
# second) must meet main's handler, not print a traceback (progress imports tqdm late)
from ctgen.common import progress
from ctgen.common.errors import (
    EXIT_CHECK_FAILED,
    EXIT_INPUT_ERROR,
    EXIT_INTERRUPTED,
    BuildError,
    ClusterError,
    SimulationError,
    SpecError,
    UsageError,
)
from ctgen.common.pools import sigint_held
from ctgen.common.text import one_line

#: Every verb, in the order ``ctgen --help`` lists them; each is the module ``ctgen.commands.<verb>``.
VERBS = ("demo", "generate", "simulate", "validate", "bench", "derive", "export", "draw", "build", "audit",
         "derivatives", "robustness", "excite", "identify")


def verb_module(name: str):
    """The module of one verb, imported when needed: ``ctgen simulate`` need not import
    what ``ctgen identify`` and ``ctgen robustness`` use (scipy.stats, scipy.signal, ...),
    which takes longer than a simulation with a warm build cache."""
    return importlib.import_module(f"ctgen.commands.{name}")

DESCRIPTION = (
    "Derive robot-arm dynamics symbolically and generate self-contained C for M(q), N(q, dq), "
    "their Jacobians and computed-torque control laws; compile, simulate, validate and analyse "
    "it. SPEC is a built-in robot (planar2, puma560, stanford, egeland3, egeland3c), a .toml "
    "spec or a .urdf file."
)


def parser(only: str | None = None):
    """The command line (a ctgen.commands.options.Parser); with ``only`` (a verb), that
    verb's alone (nothing else imported)."""
    from ctgen.commands.options import Parser

    top = Parser(prog="ctgen", description=DESCRIPTION,
                 epilog="'ctgen VERB --help' lists a verb's options; the docs/ folder has the reference.")
    verbs = top.add_subparsers(dest="verb", required=True, metavar="VERB", parser_class=Parser)
    for name in VERBS if only is None else (only,):
        module = verb_module(name)
        sub = verbs.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(sub)
        sub.add_argument("--quiet", action="store_true",
                         help="no progress on the terminal (none is drawn when standard error is not one)")
        sub.set_defaults(run=module.run)
    return top


def main(argv: list[str] | None = None) -> int:
    """``ctgen ARGV``: the exit status (module docstring). A Ctrl-C at any point from here
    on, the imports of the verb included, is one line and status 130."""
    argv = sys.argv[1:] if argv is None else list(argv)
    verb = argv[0] if argv and argv[0] in VERBS else None
    try:
        # SIGINT held while the verb's modules are imported, delivered when they are: some
        # third-party import swallows a KeyboardInterrupt (a bare except), and a Ctrl-C in
        # that half second was lost, or ended the process by the signal after its line
        with sigint_held():
            # a verb first: its parser alone; anything else (--help, a typo) meets every verb's
            top = parser(verb)
        args = top.parse_args(argv)
    except KeyboardInterrupt:
        print(f"ctgen{' ' + verb if verb else ''}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    try:
        with warnings.catch_warnings():
            # numpy's overflow and invalid-value warnings mean the input was out of range:
            # an error with one line, not a warning beside a normal exit
            warnings.simplefilter("error", RuntimeWarning)
            progress.set_quiet(args.quiet)
            return args.run(args)
    except RuntimeWarning as exc:
        print(one_line(f"ctgen {args.verb}: numerical trouble ({exc}): an input is out of range"), file=sys.stderr)
        return EXIT_INPUT_ERROR
    except (SpecError, UsageError) as exc:
        print(one_line(f"ctgen {args.verb}: {exc}"), file=sys.stderr)
        return EXIT_INPUT_ERROR
    except (SimulationError, ClusterError) as exc:
        print(one_line(f"ctgen {args.verb}: {exc}"), file=sys.stderr)
        return EXIT_CHECK_FAILED
    except BuildError as exc:
        print(f"ctgen {args.verb}: build failed: {exc}", file=sys.stderr)
        return EXIT_CHECK_FAILED
    except OSError as exc:  # an output that cannot be written: a full disk, no permission, ...
        where = f"{exc.filename}: " if exc.filename else ""
        print(one_line(f"ctgen {args.verb}: {where}{exc.strerror or exc}"), file=sys.stderr)
        return EXIT_INPUT_ERROR
    except KeyboardInterrupt:
        print(f"ctgen {args.verb}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemError as exc:
        # Ctrl-C inside a C extension's call (CasADi's DM.__array__): Python reports "returned
        # a result with an exception set", the KeyboardInterrupt as its cause
        if not isinstance(exc.__cause__, KeyboardInterrupt):
            raise
        print(f"ctgen {args.verb}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
