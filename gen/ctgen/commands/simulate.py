"""Commands, simulate: ``ctgen simulate SPEC [options] [--csv F] [--plot F]``."""

from __future__ import annotations

import argparse
import re
import sys
from dataclasses import replace

import ctgen.spec
from ctgen.commands import options
from ctgen.common.errors import SpecError, UsageError
from ctgen.simulate import mujoco_plant
from ctgen.simulate.closed_loop import (
    limit_violations,
    plant_theta,
    plot_labels,
    simulate_spec,
    summary,
    write_outputs,
)
from ctgen.simulate.options import Adaptation, Option, SimulationOptions, run_options, with_value

HELP = "closed-loop simulation in the C runtime (or with MuJoCo as the plant)"
#: ``--plant`` choices: ctgen's C runtime, or MuJoCo's physics (ctgen.simulate.mujoco_plant).
PLANTS = ("runtime", "mujoco")
#: The help group of each record of SimulationOptions, in --help's order.
GROUPS = {"law": "control law", "reference": "reference (joint, or the tip's for ct_task and osc)",
          "timing": "timing", "initial": "initial state", "disturbance": "disturbance",
          "noise": "measurement noise", "logging": "logging",
          "adaptation": "adaptive laws (slotine_li, adaptive_ct): what they estimate, their gains",
          "robust": "robust laws (robust_ct): the model error they are robust to",
          "model": "the controller's model",
          "plant": "the plant"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    add_simulation_arguments(parser)
    options.add_outputs(parser)


def option_argument(group, entry: Option) -> None:
    """The command-line option of one field: ``--<flag>``, read into ``args.<field>``,
    its value's syntax by the option's kind (ctgen.simulate.options checks the rest)."""
    flag, common = f"--{entry.flag}", {"dest": entry.field, "help": entry.help}
    if entry.kind == "SWITCH":
        group.add_argument(flag, action="store_true", default=None, **common)
    elif entry.kind in ("CHOICE", "LAW"):
        group.add_argument(flag, choices=entry.choices, **common)
    elif entry.kind == "RANGES":
        group.add_argument(flag, action="append", metavar=entry.meta, **common)
    elif entry.kind == "ASSIGNMENTS":
        group.add_argument(flag, type=options.assignments, action="append", metavar=entry.meta, **common)
    else:
        types = {"COUNT": options.integer, "SEED": options.integer, "PATH": str, "SPEC": str,
                 "PAYLOAD": options.payload, "ADAPT": str, "BOUND": options.bound_vector}
        kind = types.get(entry.kind, options.finite if entry.size == "ONE" else options.vector)
        help_ = f"{entry.help}: {options.PAYLOAD_HELP}" if entry.kind == "PAYLOAD" else entry.help
        group.add_argument(flag, type=kind, metavar=entry.meta, dest=entry.field, help=help_)


def add_simulation_arguments(parser: argparse.ArgumentParser) -> None:
    """Every field of SimulationOptions as its flag (ctgen.simulate.options' table), in
    groups by record, and the command line's own: --wn/--zeta, --start, --plant."""
    groups = {record: parser.add_argument_group(title) for record, title in GROUPS.items()}
    for entry in run_options():
        option_argument(groups[entry.field.partition(".")[0]], entry)
    law = groups["law"]
    law.add_argument("--wn", type=options.vector, help="natural frequency (rad/s), instead of --kp and --kv: "
                                                       "kp = wn^2, kv = 2 zeta wn")
    law.add_argument("--zeta", type=options.vector, default=[1.0], help="damping ratio with --wn (default 1)")
    groups["initial"].add_argument("--start", choices=("trajectory", "zero"), default="trajectory",
                                   help="initial state on the reference (default) or at rest at q = 0; "
                                        "--q0 and --dq0 override it")
    plant = groups["plant"]
    plant.add_argument("--plant", choices=PLANTS, default="runtime",
                       help="runtime: the arm integrated by the C runtime (default); mujoco: MuJoCo's physics "
                            "as the plant, the generated controller called at every integrator stage "
                            "(needs pip install 'ctgen[mujoco]')")
    plant.add_argument("--mujoco-integrator", choices=tuple(mujoco_plant.INTEGRATORS),
                       help="MuJoCo's integrator with --plant mujoco (default rk4, the runtime's)")


def simulation_options(args) -> SimulationOptions:
    """The SimulationOptions the command line gives: each field its flag's value, when
    given; --wn/--zeta as kp and kv, --start zero as q0 = dq0 = 0."""
    settings = SimulationOptions()
    for entry in run_options():
        given = getattr(args, entry.field)
        if given is None:
            continue
        if entry.kind == "ASSIGNMENTS":
            given = options.merged(given)
        elif entry.kind == "SPEC":
            given = ctgen.spec.load(given)
        settings = with_value(settings, entry.field, given)
    if args.wn is not None:
        if getattr(args, "law.kp") is not None or getattr(args, "law.kv") is not None:
            raise UsageError("--wn/--zeta and --kp/--kv are alternatives; give one pair")
        wn, zeta = args.wn, args.zeta
        wn, zeta = wn * (len(zeta) if len(wn) == 1 else 1), zeta * (len(wn) if len(zeta) == 1 else 1)
        settings = with_value(settings, "law.kp", [w * w for w in wn])
        settings = with_value(settings, "law.kv", [2 * z * w for z, w in zip(zeta, wn)])
    if args.start == "zero":
        for name in ("initial.q", "initial.dq"):
            if getattr(args, name) is None:
                settings = with_value(settings, name, [0.0])
    if settings.reference.kind == "csv" and getattr(args, "timing.duration") is None:
        settings = with_value(settings, "timing.duration", None)  # the samples' last t
    return settings


#: A field's name in a message: ``record.field`` of SimulationOptions.
_FIELD = re.compile(r"\b(?:" + "|".join(GROUPS) + r")\.[a-z_]+")


def as_flags(message: str) -> str:
    """A message with every field it names written as its flag (``law.kp`` -> ``--kp``):
    the command line's side of errors that name fields."""
    by_field = {entry.field: f"--{entry.flag}" for entry in run_options()}
    return _FIELD.sub(lambda m: by_field.get(m.group(0), m.group(0)), message)


def run(args) -> int:
    """Check, simulate, print the summary and write the outputs; an error naming fields
    is reported with the flags instead."""
    try:
        return run_simulation(args)
    except (UsageError, SpecError) as exc:
        raise UsageError(as_flags(str(exc))) from None


def run_simulation(args) -> int:
    options.check_outputs(args)
    options.check_not_inputs([("--csv", args.csv), ("--plot", args.plot)],
                             [("SPEC", args.spec), ("--trajectory-file", getattr(args, "reference.file")),
                              ("--controller-spec", getattr(args, "model.spec"))])
    settings = simulation_options(args)
    if args.plant != "mujoco" and args.mujoco_integrator is not None:
        raise UsageError("--mujoco-integrator needs --plant mujoco")
    spec = options.load_spec(args)
    plant = ""
    if args.plant == "mujoco":
        integrator = args.mujoco_integrator or "rk4"
        plant = mujoco_plant.plant_label(integrator)
        result = mujoco_plant.simulate(spec, settings, integrator)
        print(summary(spec, result, settings, plant))
    else:
        result = simulate_spec(spec, settings)
        print(summary(spec, result, settings))
    for line in limit_violations(spec, result):
        print(f"ctgen simulate: warning: {line}", file=sys.stderr)
    comparison = None
    if settings.adaptive and args.plot:
        # the plot puts the run beside the same run under ct_pd, and the estimate beside the plant's
        fixed = replace(with_value(settings, "law.controller", "ct_pd"), adaptation=Adaptation())
        fixed_run = (mujoco_plant.simulate(spec, fixed, args.mujoco_integrator or "rk4") if args.plant == "mujoco"
                     else simulate_spec(spec, fixed))
        comparison = (fixed_run, plant_theta(spec, settings))
    # write_outputs hands its robot on to the plot alone: there, the run's labels
    robot = plot_labels(spec, settings, result, plant) if args.plot else spec.name
    for path in write_outputs(result, robot, args.csv, args.plot, comparison):
        print(f"wrote {path}")
    return 0
