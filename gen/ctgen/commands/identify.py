"""Commands, identify: ``ctgen identify SPEC DATA.csv [--json F] [-o SPEC_OUT] [--physical]
[--validate OTHER.csv] [--cutoff HZ] [--payload-only]``, base parameters from logged data, or
with ``--payload-only`` the payload's mass, centre of mass and inertia, the arm known.

Several logs (or a folder of them), ``ctgen identify SPEC LOG.csv LOG.csv ... [-o DIR]
[--json F] [--workers K | --scheduler tcp://HOST:PORT]``: a fleet of arms of one model, each
log identified (ctgen.identify.fleet) and the arms that stand out from the fleet named."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ctgen.commands import options
from ctgen.common import progress
from ctgen.common.errors import UsageError
from ctgen.common.text import quoted
from ctgen.identify import fleet, identification
from ctgen.identify import payload as payloads

HELP = ("base parameters (value, std) by weighted least squares from logged data; --physical a consistent set; "
        "--payload-only the payload alone, the arm known")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    parser.add_argument("data", metavar="DATA.csv", nargs="+",
                        help="logged samples: columns t, q<i>, tau<i> and optionally dq<i> (others ignored); several "
                             "logs, or a folder of *.csv, of a fleet of arms of one model: each identified, and the "
                             "arms that stand out from the fleet named")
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
                             "--payload-only the arm with the estimated payload; of a fleet, a folder: one "
                             "<log>.toml per log")
    parser.add_argument("--json", metavar="F", help="write the results as JSON (of a fleet: the fleet report)")
    g = parser.add_argument_group("a fleet (several logs)")
    g.add_argument("--outlier-sigma", type=options.positive, default=fleet.OUTLIER_SIGMA, metavar="K",
                   help="name an arm's base parameter more than K combined standard deviations (its own and the "
                        f"fleet's spread) from the fleet's median (default {fleet.OUTLIER_SIGMA:g})")
    options.add_cluster_arguments(g, "identify the logs")


#: The options of a fleet alone, by attribute: (flag, its value when not given).
FLEET_OPTIONS = (("--outlier-sigma", "outlier_sigma", fleet.OUTLIER_SIGMA), ("--workers", "workers", None),
                 ("--scheduler", "scheduler", None), ("--tls-ca-file", "tls_ca_file", None),
                 ("--tls-cert", "tls_cert", None), ("--tls-key", "tls_key", None))


def run(args) -> int:
    if len(args.data) > 1 or Path(args.data[0]).is_dir():
        return _fleet(args)
    given = [flag for flag, name, default in FLEET_OPTIONS if getattr(args, name) != default]
    if given:
        raise UsageError(f"{given[0]} belongs to a fleet (several logs, or a folder of them); one log is identified "
                         "here")
    args.data = args.data[0]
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
    options.write_texts(outputs, texts)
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


def _fleet(args) -> int:
    """Several logs: each identified where --workers/--scheduler say, the fleet report
    printed; --json the report, -o DIR one ``<log stem>.toml`` per log, all written or none."""
    from ctgen.commands.robustness import cluster  # the same Dask options as robustness's, parsed alike

    if args.payload_only:
        raise UsageError("--payload-only takes one log (the payload of one arm); give the logs one at a time")
    if args.validate:
        raise UsageError("--validate takes one log; with several, each log's residual is reported")
    paths = fleet.log_paths(args.data)
    specs = _fleet_specs(args, paths)
    where = cluster(args)
    robot = options.load_spec(args)
    with progress.stage(f"{robot.name}'s regressor and base parameters"):
        model = identification.identification_model(robot)
    with progress.stage(f"reading {len(paths)} logs"):
        jobs = fleet.read_logs(paths, robot.nq, args.cutoff, physical=args.physical or bool(specs))
    result = fleet.identify_fleet(model, jobs, where, args.outlier_sigma)
    print(result.text())
    outputs = ([args.json] if args.json else []) + [str(path) for path in specs]
    texts = ([json.dumps(result.to_dict(), indent=1) + "\n"] if args.json else []) + [
        identification.spec_text(robot, model.chain, identified.physical,
                                 f"{robot.name} identified from {path.name} (one log of a fleet)")
        for path, identified in zip(paths, result.results) if specs]
    options.write_texts(outputs, texts)
    return 0


def _fleet_specs(args, paths: list[Path]) -> list[Path]:
    """The specs -o DIR writes, ``DIR/<log stem>.toml`` for each log (none without -o), with
    --json and every output checked: writable, and none of them an input or the other."""
    specs = []
    if args.spec_out:
        folder = options.check_output_folder(args.spec_out, "-o")
        if folder.suffix.lower() == ".toml":
            raise UsageError(f"-o {quoted(args.spec_out)}: with several logs, a folder (one <log>.toml per log), "
                             "not a .toml file")
        specs = [folder / f"{path.stem}.toml" for path in paths]
    if args.json:
        options.check_output_file(args.json, "--json")
        if any(Path(args.json).resolve() == path.resolve() for path in specs):
            raise UsageError(f"--json {quoted(args.json)}: is one of the specs -o writes; write the report elsewhere")
    options.check_not_inputs([("--json", args.json), *(("-o", str(path)) for path in specs)],
                             [("SPEC", args.spec), *(("DATA.csv", str(path)) for path in paths)])
    return specs
