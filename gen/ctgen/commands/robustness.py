"""Commands, robustness: ``ctgen robustness SPEC [options] [--json F] [--plot DIR]``.

Two analyses: Egeland's (1986) on its own terms (alpha, beta, the paper's sweeps; the
default for explicit-dynamics specs) and the real-arm analysis of physical parameter
uncertainty over an operating region (``--uncertain``; the default for chains).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import ctgen.spec
from ctgen.commands import options
from ctgen.common.errors import UsageError
from ctgen.common.files import staged_all
from ctgen.common.text import quoted
from ctgen.robustness import certificate, distributed, egeland, gerschgorin, monte_carlo, plot, region
from ctgen.robustness.plot import FIGURE_NAMES
from ctgen.simulate import reference_csv
from ctgen.simulate.example import example_3_4_1
from ctgen.spec import uncertain

HELP = "Egeland (1986) inclusion regions, eigenvalues, sweeps; physical uncertainty over a region"
ANALYSES = ("egeland", "region")
#: References ``--trajectory`` takes (a CSV of samples, as ``simulate --trajectory csv``).
TRAJECTORIES = ("csv",)


def uncertain_option(text: str) -> uncertain.UncertainRange:
    try:
        return uncertain.parse_option(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def region_option(text: str) -> dict:
    """``q1=LO:HI,q2=LO:HI`` (rad) -> {name: (lo, hi)}."""
    out = {}
    for item in text.split(","):
        name, _, bounds = item.partition("=")
        low, _, high = bounds.partition(":")
        try:
            out[name.strip()] = (float(low), float(high))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected JOINT=LO:HI[,...] in rad, got {item!r}") from None
    return out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    book = example_3_4_1()
    parser.add_argument("--analysis", choices=ANALYSES,
                        help="egeland: the paper's alpha, beta and sweeps (default for explicit-dynamics specs); "
                             "region: physical uncertainty over an operating region (default for chains, and "
                             "with --uncertain)")
    parser.add_argument("--kp", type=options.vector, default=[book.kp],
                        help=f"diagonal of Kp, > 0 (default {book.kp:g}: G1 = -{book.kp:g} I)")
    parser.add_argument("--kv", type=options.vector, default=[book.kv],
                        help=f"diagonal of Kv, > 0 (default {book.kv:g}: G2 = -{book.kv:g} I)")
    parser.add_argument("--ratio", choices=gerschgorin.RATIOS, default="derived",
                        help="eq (42) velocity-term scaling: derived (default) or as printed")
    parser.add_argument("--velocity-bound", type=options.vector,
                        help="box |dq_i| <= B rad/s, one or per joint (default: egeland 1; region the URDF's "
                             f"velocity limits, else {region.DEFAULT_VELOCITY:g})")
    parser.add_argument("--json", metavar="F", help="write every number as JSON")
    parser.add_argument("--plot", metavar="DIR", help="write the PNG figures into DIR")
    g = parser.add_argument_group("egeland analysis")
    g.add_argument("--point", type=options.vector,
                   help="operating point, deg, one per joint (default q_j = 60, q_k = -60 for the last "
                        "two joints, others 0)")
    g.add_argument("--velocity-grid", type=int, default=5, help="points per axis of the box (default 5)")
    g.add_argument("--angle-step", type=options.finite, default=1.0, help="sweep step, deg (default 1)")
    g.add_argument("--controller-spec", metavar="SPEC",
                   help="the controller's model is this spec's (same joints), before alpha and beta")
    g = parser.add_argument_group("region analysis")
    g.add_argument("--uncertain", type=uncertain_option, action="append", default=[], metavar="NAME=LO:HI",
                   help="the plant's value of NAME lies in [LO, HI], the controller's is nominal (repeatable): a "
                        "spec parameter, payload.mass (kg), payload.com (m along the last joint's axis), "
                        "payload.inertia (kg m^2), <link>.mass (kg), <link>.inertia (scale), <joint>.viscous "
                        "(N m s/rad), <joint>.coulomb (N m); default payload.mass from 0 to the arm's moving mass")
    g.add_argument("--region", type=region_option, metavar="JOINT=LO:HI[,...]",
                   help="joint box in rad (default: the spec's joint limits, else [-pi, pi])")
    g.add_argument("--acceleration-bound", type=options.vector,
                   help=f"box |ddqr_i| <= A rad/s^2, one or per joint (default {region.DEFAULT_ACCELERATION:g})")
    g.add_argument("--samples", type=options.positive_int, default=region.DEFAULT_SAMPLES,
                   help=f"Sobol samples of the region (default {region.DEFAULT_SAMPLES})")
    g.add_argument("--seed", type=int, default=1, help="seed of the scrambled Sobol sequence (default 1)")
    options.add_cluster_arguments(g, "run the sweeps")
    g.add_argument("--monte-carlo", type=int, default=0, metavar="K",
                   help="K closed-loop simulations in the C runtime with parameters from the uncertainty box")
    g.add_argument("--trajectory", choices=TRAJECTORIES,
                   help="csv: analyse along the reference of --trajectory-file only (its samples instead of the "
                        "Sobol region), and prove an interval for every t between samples too (the certificate)")
    g.add_argument("--trajectory-file", metavar="F",
                   help="the reference's samples: columns t, qr<i>, dqr<i>, ddqr<i> (as simulate --trajectory csv)")
    g.add_argument("--certificate-boxes", type=options.positive_int, default=certificate.MAX_BOXES, metavar="N",
                   help=f"with --trajectory: boxes examined per ray of the certificate (default "
                        f"{certificate.MAX_BOXES}; more give a wider certified interval, in more time)")


def run(args) -> int:
    if args.json:
        options.check_output_file(args.json, "--json")
        options.check_not_inputs([("--json", args.json)], [("SPEC", args.spec), ("--controller-spec", args.controller_spec)])
    folder = options.check_output_folder(args.plot, "--plot") if args.plot else None
    spec = options.load_spec(args)
    analysis = args.analysis or ("region" if args.uncertain or spec.explicit is None else "egeland")
    if analysis == "egeland":
        if args.trajectory or args.trajectory_file or args.certificate_boxes != certificate.MAX_BOXES:
            raise UsageError("--trajectory, --trajectory-file and --certificate-boxes belong to the region analysis "
                             "(--analysis region), not to Egeland's")
        if args.uncertain or args.region or args.acceleration_bound or args.workers or args.scheduler or args.tls_cert \
                or args.monte_carlo:
            raise UsageError("--uncertain, --region, --acceleration-bound, --workers, --scheduler and --monte-carlo "
                             "belong to the region analysis (--analysis region)")
        result = egeland_analysis(args, spec)
        text, figures = egeland.summary(result), ([folder / name for name in FIGURE_NAMES] if folder else [])
        draw = plot.figures
    else:
        result = real_arm(args, spec)
        text = region.summary(result)
        along = "trajectory" in result
        names = plot.trajectory_figure_names(result) if along else plot.region_figure_names(result)
        figures = [folder / name for name in names] if folder else []
        draw = plot.trajectory_figures if along else plot.region_figures
    print(text)
    outputs = ([args.json] if args.json else []) + [str(p) for p in figures]
    with staged_all(outputs) as temporaries:  # the JSON and the figures together, or none
        if args.json:
            temporaries[0].write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
        if figures:
            draw(result, temporaries[len(outputs) - len(figures):])
    for path in outputs:
        print(f"wrote {path}")
    return 0


def egeland_analysis(args, spec) -> dict:
    bound = args.velocity_bound or [1.0]
    if len(bound) != 1:
        raise UsageError("--velocity-bound: the Egeland analysis takes one bound for every joint")
    settings = egeland.make_settings(spec.nq, args.kp, args.kv, args.point, bound[0],
                                        args.velocity_grid, args.angle_step, args.ratio)
    controller = ctgen.spec.load(args.controller_spec) if args.controller_spec else None
    alpha, beta = egeland.default_entries(settings)
    return egeland.analyse(spec, settings, alpha_entries=alpha, beta_entries=beta, controller=controller)


def cluster(args) -> distributed.Cluster:
    """Where the sweeps run: --scheduler (with its TLS files), --workers, or threads."""
    files = (args.tls_ca_file, args.tls_cert, args.tls_key)
    if any(files) and not all(files):
        raise UsageError("--tls-ca-file, --tls-cert and --tls-key go together")
    for option, path in zip(("--tls-ca-file", "--tls-cert", "--tls-key"), files):
        if path and not Path(path).is_file():
            raise UsageError(f"{option} {quoted(path)}: no such file")
    tls = distributed.TLS(*files) if all(files) else None
    return distributed.Cluster(args.scheduler, args.workers, tls)


def real_arm(args, spec) -> dict:
    if args.controller_spec or args.point:
        raise UsageError("--controller-spec and --point belong to the Egeland analysis (--analysis egeland)")
    if args.monte_carlo < 0:
        raise UsageError("--monte-carlo: K must be >= 0")
    settings = egeland.make_settings(spec.nq, args.kp, args.kv)  # the gains checked as for egeland
    if args.trajectory or args.trajectory_file:
        return along_reference(args, spec, settings)
    if args.certificate_boxes != certificate.MAX_BOXES:
        raise UsageError("--certificate-boxes belongs to --trajectory csv")
    done = region.study(spec, args.uncertain, settings.kp, settings.kv, args.ratio, args.region, args.velocity_bound,
                        args.acceleration_bound, args.samples, args.seed,
                        cluster(args), figures=bool(args.plot))
    result = done.result
    if args.monte_carlo:
        result["monte_carlo"] = monte_carlo.run(done.model, done.loop, done.region, result, args.monte_carlo,
                                                args.seed)
    return result


def along_reference(args, spec, settings) -> dict:
    """``--trajectory csv --trajectory-file F``: the search at the reference's samples and the
    certificate between them (ctgen.robustness.certificate)."""
    if not (args.trajectory and args.trajectory_file):
        raise UsageError("--trajectory csv and --trajectory-file F go together")
    if args.region or args.velocity_bound or args.acceleration_bound or args.monte_carlo:
        raise UsageError("--region, --velocity-bound, --acceleration-bound and --monte-carlo describe the Sobol "
                         "region; with --trajectory the operating points are the reference's")
    options.check_not_inputs([("--json", args.json)], [("--trajectory-file", args.trajectory_file)])
    samples = reference_csv.read(args.trajectory_file, spec.nq)
    done = certificate.study(spec, args.uncertain, settings.kp, settings.kv, samples, args.trajectory_file,
                             args.ratio, cluster(args), args.certificate_boxes, figures=bool(args.plot))
    return done.result
