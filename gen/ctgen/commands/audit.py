"""Commands, audit: ``ctgen audit SPEC``, physical consistency of a model."""

from __future__ import annotations

import argparse

from ctgen.commands import options
from ctgen.common.errors import EXIT_CHECK_FAILED
from ctgen.verify import audit

HELP = "physical consistency of a model; exit 1 on an inconsistency"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)


def run(args) -> int:
    report = audit.run(options.load_spec(args))
    print(report.text())
    return 0 if report.consistent else EXIT_CHECK_FAILED
