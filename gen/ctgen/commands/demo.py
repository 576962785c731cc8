"""Commands, demo: ``ctgen demo [--csv F] [--plot F]``, Example 3.4-1 end to end."""

from __future__ import annotations

import argparse

import ctgen.spec
from ctgen.commands import options
from ctgen.simulate.closed_loop import plot_labels, simulate_spec, summary, write_outputs
from ctgen.simulate.options import SimulationOptions

HELP = "Example 3.4-1 end to end on planar2"
CSV = "ctgen-demo.csv"
PLOT = "ctgen-demo.png"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_outputs(parser, CSV, PLOT)


def run(args) -> int:
    """planar2 under PD computed torque with the book's gains and reference (ctgen.simulate.example)."""
    options.check_outputs(args)
    settings = SimulationOptions()
    print("ctgen demo: Lewis et al. Example 3.4-1, PD computed torque on the two-link planar arm")
    spec = ctgen.spec.load("planar2")
    result = simulate_spec(spec, settings)
    print(summary(spec, result, settings))
    # the plot's title and legends: the law, its gains and the joints' names, as simulate's
    robot = plot_labels(spec, settings, result) if args.plot else spec.name
    for path in write_outputs(result, robot, args.csv, args.plot):
        print(f"wrote {path}")
    return 0
