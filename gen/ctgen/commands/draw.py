"""Commands, draw: ``ctgen draw SPEC [--q V] -o F.png``, the arm's frames in a posture
(ctgen.simulate.drawing: every pose from the compiled generated fk)."""

from __future__ import annotations

import argparse

from ctgen.commands import options
from ctgen.common.errors import UsageError
from ctgen.common.files import staged
from ctgen.common.text import quoted
from ctgen.simulate import drawing as drawings
from ctgen.simulate.options import option_vector
from ctgen.spec.types import RobotSpec

HELP = "draw the arm's frames and joint axes in a posture, from the generated forward kinematics, as a PNG"
#: Largest |q| of a posture (rad or m): beyond it no arm is drawn (a prismatic joint's frames
#: would be so far out that the others' axes vanish from the picture).
MAX_POSTURE = 1e3


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    parser.add_argument("--q", type=options.vector, metavar="V",
                        help="the posture, one value for every joint or one per joint (rad or m; default the middle "
                             "of each joint's range, 0 where it has none)")
    parser.add_argument("-o", "--output", metavar="F", required=True, help="the PNG to write")


def posture(spec: RobotSpec, given: list | None) -> tuple[list[float], str]:
    """The posture to draw (rad or m) and where it came from.

    Raises
    ------
    UsageError
        For a --q of another length than 1 or the number of joints, or beyond MAX_POSTURE.
    """
    if given is None:
        return drawings.default_posture(spec)
    if len(given) not in (1, spec.nq):
        raise UsageError(f"--q: expected 1 or {spec.nq} values (one per joint of {spec.name}), got {len(given)}")
    for value in given:
        if abs(value) > MAX_POSTURE:
            raise UsageError(f"--q: every value must be at most {MAX_POSTURE:g} in magnitude, got {value!r}")
    return (list(given) * spec.nq if len(given) == 1 else list(given)), "as given by --q"


def run(args) -> int:
    """Check the output, load the spec, choose the posture, compute the poses from the
    generated code and write the drawing (atomically: an existing file survives a failure)."""
    options.check_output_file(args.output, "-o", (".png",))
    options.check_not_inputs([("-o", args.output)], [("SPEC", args.spec)])
    spec = options.load_spec(args)
    drawings.check_drawable(spec)
    q, source = posture(spec, args.q)
    print(f"{spec.name}: {len(spec.frames)} frames at --q {option_vector(q)} ({source})")
    drawing = drawings.arm_drawing(spec, q)
    print(f"tip {quoted(drawing.frames[drawing.tip].name)} at "
          f"({', '.join(f'{v:.6g}' for v in drawing.frames[drawing.tip].position)}) m")
    from ctgen.simulate import plot

    with staged(args.output) as temporary:
        plot.write_arm(drawing, drawings.SOURCE, temporary)
    print(f"wrote {args.output}")
    return 0
