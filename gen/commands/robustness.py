"""Commands, robustness: ``ctgen robustness SPEC [options] [--json F] [--plot DIR]``."""

from __future__ import annotations

import argparse
import json

from ctgen import spec as spec_stage
from ctgen.analysis import gerschgorin, robustness, robustness_plot
from ctgen.analysis.robustness_plot import FIGURE_NAMES
from ctgen.commands import options
from ctgen.common.files import staged_all
from ctgen.run.example import example_3_4_1

HELP = "Egeland (1986) inclusion regions, eigenvalues, sweeps"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    book = example_3_4_1()
    parser.add_argument("--kp", type=options.vector, default=[book.kp],
                        help=f"diagonal of Kp, > 0 (default {book.kp:g}: G1 = -{book.kp:g} I)")
    parser.add_argument("--kv", type=options.vector, default=[book.kv],
                        help=f"diagonal of Kv, > 0 (default {book.kv:g}: G2 = -{book.kv:g} I)")
    parser.add_argument("--point", type=options.vector,
                        help="operating point, deg, one per joint (default q_j = 60, q_k = -60 for the last "
                             "two joints, others 0)")
    parser.add_argument("--velocity-bound", type=options.finite, default=1.0, help="box |dq_i| <= B rad/s (default 1)")
    parser.add_argument("--velocity-grid", type=int, default=5, help="points per axis of the box (default 5)")
    parser.add_argument("--angle-step", type=options.finite, default=1.0, help="sweep step, deg (default 1)")
    parser.add_argument("--ratio", choices=gerschgorin.RATIOS, default="derived",
                        help="eq (42) velocity-term scaling: derived (default) or as printed")
    parser.add_argument("--controller-spec", metavar="SPEC",
                        help="the controller's model is this spec's (same joints), before alpha and beta")
    parser.add_argument("--json", metavar="F", help="write every number as JSON")
    parser.add_argument("--plot", metavar="DIR", help="write the PNG figures into DIR")


def run(args) -> int:
    if args.json:
        options.check_output_file(args.json, "--json")
    figure_paths = []
    if args.plot:
        folder = options.check_output_folder(args.plot, "--plot")
        figure_paths = [folder / name for name in FIGURE_NAMES]
    spec = options.load_spec(args)
    settings = robustness.make_settings(spec.nq, args.kp, args.kv, args.point, args.velocity_bound,
                                        args.velocity_grid, args.angle_step, args.ratio)
    controller = spec_stage.load(args.controller_spec) if args.controller_spec else None
    alpha, beta = robustness.default_entries(settings)
    result = robustness.analyse(spec, settings, alpha_entries=alpha, beta_entries=beta, controller=controller)
    print(robustness.summary(result))
    outputs = ([args.json] if args.json else []) + [str(p) for p in figure_paths]
    with staged_all(outputs) as temporaries:  # the JSON and the figures together, or none
        if args.json:
            temporaries[0].write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
        if figure_paths:
            robustness_plot.figures(result, temporaries[len(outputs) - len(figure_paths):])
    for path in outputs:
        print(f"wrote {path}")
    return 0
