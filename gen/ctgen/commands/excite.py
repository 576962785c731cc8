"""Commands, excite: ``ctgen excite SPEC [--harmonics K] [--period T] [-o traj.csv]``, an
excitation trajectory of optimised condition number within the joint limits."""

from __future__ import annotations

import argparse

from ctgen.commands import options
from ctgen.common.errors import UsageError
from ctgen.common.files import write_text
from ctgen.identify import excitation

HELP = "an excitation trajectory (finite Fourier series, optimised condition number, within limits) as CSV"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    defaults = excitation.Settings()
    parser.add_argument("--harmonics", type=options.positive_int, default=defaults.harmonics, metavar="K",
                        help=f"harmonics per joint (default {defaults.harmonics})")
    parser.add_argument("--period", type=options.positive, default=defaults.period, metavar="T",
                        help=f"period in s (default {defaults.period:g})")
    parser.add_argument("--q-max", type=options.positive, metavar="Q",
                        help="half-range about the middle of each joint's range, rad or m (default: the URDF's "
                             f"limits, else {excitation.DEFAULT_Q_MAX:g})")
    parser.add_argument("--dq-max", type=options.positive, metavar="V",
                        help=f"speed bound (default: the URDF's, else {excitation.DEFAULT_DQ_MAX:g})")
    parser.add_argument("--ddq-max", type=options.positive, metavar="A",
                        help=f"acceleration bound (default {excitation.DEFAULT_DDQ_MAX:g})")
    parser.add_argument("--iterations", type=options.positive_int, default=defaults.iterations,
                        help=f"optimiser iterations at the most (default {defaults.iterations})")
    parser.add_argument("--seed", type=int, default=defaults.seed, help="seed of the starting point")
    parser.add_argument("--dt", type=options.positive, default=0.001, help="sample step of the CSV in s (default 0.001)")
    parser.add_argument("--periods", type=options.positive_int, default=1, help="periods written (default 1)")
    parser.add_argument("-o", dest="output", metavar="F", help="write the trajectory (t, qr<i>, dqr<i>, ddqr<i>) as CSV")


def run(args) -> int:
    if args.output:
        options.check_output_file(args.output, "-o", (".csv",))
        options.check_not_inputs([("-o", args.output)], [("SPEC", args.spec)])
    settings = excitation.Settings(args.harmonics, args.period, args.q_max, args.dq_max, args.ddq_max,
                                   args.iterations, args.seed)
    robot = options.load_spec(args)
    problem = excitation.output_problem(settings, robot.nq, args.dt, args.periods)
    if problem:
        raise UsageError(problem)
    found = excitation.optimise(robot, settings)
    print(f"condition number of the stacked base regressor: {found.condition_number:.4g} "
          f"(start {found.start_condition_number:.4g}; {args.harmonics} harmonics, period {args.period:g} s)")
    if args.output:
        write_text(args.output, excitation.csv_text(found, args.dt, args.periods))
        print(f"wrote {args.output}")
    return 0
