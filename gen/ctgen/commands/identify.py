"""Commands, identify: ``ctgen identify SPEC DATA.csv [--json F] [-o SPEC_OUT] [--physical]
[--validate OTHER.csv] [--cutoff HZ]``, base parameters from logged data."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ctgen.commands import options
from ctgen.common.files import staged_all
from ctgen.identify import identification

HELP = "base parameters (value, std) by weighted least squares from logged data; --physical a consistent set"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    parser.add_argument("data", metavar="DATA.csv",
                        help="logged samples: columns t, q<i>, tau<i> and optionally dq<i> (others ignored)")
    parser.add_argument("--validate", metavar="OTHER.csv", help="data to report the torque residual on as well")
    parser.add_argument("--cutoff", type=options.positive, metavar="HZ",
                        help=f"low-pass cut-off of the filtered derivative (default {identification.DEFAULT_CUTOFF_HZ:g})")
    parser.add_argument("--physical", action="store_true",
                        help="also solve for a physically consistent full parameter set (pseudo-inertias PSD)")
    parser.add_argument("-o", dest="spec_out", metavar="SPEC_OUT",
                        help="write the physically consistent set as a TOML spec (implies --physical)")
    parser.add_argument("--json", metavar="F", help="write the results as JSON")


def run(args) -> int:
    outputs = []
    if args.json:
        outputs.append(options.check_output_file(args.json, "--json"))
    if args.spec_out:
        outputs.append(options.check_output_file(args.spec_out, "-o", (".toml",)))
    options.check_not_inputs([("--json", args.json), ("-o", args.spec_out)],
                             [("SPEC", args.spec), ("DATA.csv", args.data), ("--validate", args.validate)])
    robot = options.load_spec(args)
    model = identification.identification_model(robot)
    samples = identification.samples_from_csv(args.data, robot.nq, args.cutoff)
    validation = (identification.samples_from_csv(args.validate, robot.nq, args.cutoff)
                  if args.validate else None)
    result = identification.identify(model, samples, args.data, validation, physical=args.physical or bool(args.spec_out))
    print(result.text())
    texts = []
    if args.json:
        texts.append(json.dumps(result.to_dict(), indent=1) + "\n")
    if args.spec_out:
        texts.append(identification.spec_text(robot, model.chain, result.physical,
                                              f"{robot.name} identified from {Path(args.data).name}"))
    with staged_all(outputs) as temporaries:
        for temporary, text in zip(temporaries, texts):
            temporary.write_text(text, encoding="utf-8")
    for path in outputs:
        print(f"wrote {path}")
    return 0
