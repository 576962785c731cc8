"""Commands, identify: ``ctgen identify SPEC DATA.csv [--json F] [-o SPEC_OUT] [--physical]
[--validate OTHER.csv] [--cutoff HZ] [--payload-only]``, base parameters from logged data, or
with ``--payload-only`` the payload's mass, centre of mass and inertia, the arm known."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ctgen.commands import options
from ctgen.common import progress
from ctgen.common.errors import UsageError
from ctgen.common.files import staged_all
from ctgen.identify import identification
from ctgen.identify import payload as payloads

HELP = ("base parameters (value, std) by weighted least squares from logged data; --physical a consistent set; "
        "--payload-only the payload alone, the arm known")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    parser.add_argument("data", metavar="DATA.csv",
                        help="logged samples: columns t, q<i>, tau<i> and optionally dq<i> (others ignored)")
    parser.add_argument("--validate", metavar="OTHER.csv", help="data to report the torque residual on as well")
    parser.add_argument("--cutoff", type=options.positive, metavar="HZ",
                        help=f"low-pass cut-off of the filtered derivative (default {identification.DEFAULT_CUTOFF_HZ:g})")
    parser.add_argument("--physical", action="store_true",
                        help="also solve for a physically consistent full parameter set (pseudo-inertias PSD)")
    parser.add_argument("--payload-only", action="store_true",
                        help="the arm known: estimate only the payload on its last body (the spec's payload's "
                             "body if it has one): mass, centre of mass and, when the data separate it, inertia")
    parser.add_argument("-o", dest="spec_out", metavar="SPEC_OUT",
                        help="write the physically consistent set as a TOML spec (implies --physical); with "
                             "--payload-only the arm with the estimated payload")
    parser.add_argument("--json", metavar="F", help="write the results as JSON")


def run(args) -> int:
    outputs = []
    if args.json:
        outputs.append(options.check_output_file(args.json, "--json"))
    if args.spec_out:
        outputs.append(options.check_output_file(args.spec_out, "-o", (".toml",)))
    options.check_not_inputs([("--json", args.json), ("-o", args.spec_out)],
                             [("SPEC", args.spec), ("DATA.csv", args.data), ("--validate", args.validate)])
    if args.payload_only and args.physical:
        raise UsageError("--payload-only and --physical: the payload alone has no physical set to solve for "
                         "(its estimate is checked for consistency); give one of them")
    robot = options.load_spec(args)
    texts = _payload_only(args, robot) if args.payload_only else _base_parameters(args, robot)
    with staged_all(outputs) as temporaries:
        for temporary, text in zip(temporaries, texts):
            temporary.write_text(text, encoding="utf-8")
    for path in outputs:
        print(f"wrote {path}")
    return 0


def _samples(args, robot) -> tuple:
    """The data's samples and --validate's (or None)."""
    samples = identification.samples_from_csv(args.data, robot.nq, args.cutoff)
    validation = (identification.samples_from_csv(args.validate, robot.nq, args.cutoff)
                  if args.validate else None)
    return samples, validation


def _base_parameters(args, robot) -> list[str]:
    """Identify the base parameters, print them; the texts of --json and -o."""
    with progress.stage(f"{robot.name}'s regressor and base parameters"):
        model = identification.identification_model(robot)
    with progress.stage(f"reading {Path(args.data).name}"):
        samples, validation = _samples(args, robot)
    with progress.stage(f"least squares over {len(samples.t)} samples"
                        + (" and the physically consistent fit" if args.physical or args.spec_out else "")):
        result = identification.identify(model, samples, args.data, validation,
                                         physical=args.physical or bool(args.spec_out))
    print(result.text())
    texts = []
    if args.json:
        texts.append(json.dumps(result.to_dict(), indent=1) + "\n")
    if args.spec_out:
        texts.append(identification.spec_text(robot, model.chain, result.physical,
                                              f"{robot.name} identified from {Path(args.data).name}"))
    return texts


def _payload_only(args, robot) -> list[str]:
    """Estimate the payload, print it; the texts of --json and -o."""
    model = payloads.payload_model(robot)
    samples, validation = _samples(args, robot)
    result = payloads.estimate_payload(model, samples, args.data, validation)
    print(result.text())
    texts = []
    if args.json:
        texts.append(json.dumps(result.to_dict(), indent=1) + "\n")
    if args.spec_out:
        texts.append(payloads.payload_spec_text(model, result, args.data,
                                                f"{robot.name} with its payload estimated from {Path(args.data).name}"))
    return texts
