"""Simulate, drawing: the arm's frames in a posture, every pose from generated code
(``ctgen draw``, and the arm panel of a task-space run's ``simulate --plot``).

Every pose drawn comes from generated code, compiled: the spec is generated as ``ctgen
generate SPEC --frame ...`` would with every frame of the chain asked for, and each
frame's pose is its ``<r>_fk_<frame>`` (the tip's ``<r>_fk``) called at the posture; the
joint axes are the columns of the tip's ``<r>_J`` (:func:`joint_axes`). Generated function
names must be C names, which input names need not be (``base-link``, a name with a
``$``), so the frames are generated under the names ``frame0``, ``frame1``, ... in the
spec's order (:func:`drawing_spec`); the drawing shows their own names, through
:func:`ctgen.simulate.plot.plot_text`. The generation and the build are cached like a
simulation's.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np
import sympy as sp

from ctgen.build import host
from ctgen.build.cache import cached_generation
from ctgen.codegen.kinematics import frame_quantities
from ctgen.codegen.pipeline import GenerationOptions
from ctgen.common.errors import SpecError
from ctgen.simulate import reference_fit
from ctgen.spec.payload import body_index
from ctgen.spec.types import RobotSpec

if TYPE_CHECKING:
    from ctgen.simulate.plot import ArmDrawing

#: The frames' names in the generated code: this prefix and the frame's index in the spec.
FRAME_PREFIX = "frame"
#: Added to the spec's digest for the drawing's generation (its cache entry): frames renamed
#: are another generation of the same file.
DIGEST_SUFFIX = "+draw-frames"
#: Where the drawing says its poses came from (its second title line).
SOURCE = "poses: the generated fk of every frame (ctgen generate --frame); joint axes: the generated J"


def default_posture(spec: RobotSpec) -> tuple[list[float], str]:
    """The middle of each joint's range, 0 where it has none
    (:func:`ctgen.simulate.reference_fit.range_middle`); and which joints had one, for the
    printed line."""
    q = reference_fit.range_middle(spec.joints).tolist()
    ranged = [i + 1 for i, j in enumerate(spec.joints) if j.lower is not None and j.upper is not None]
    if not ranged:
        return q, "0: no joint has a range"
    if len(ranged) == spec.nq:
        return q, "the middle of each joint's range"
    return q, f"the middle of the range of joints {', '.join(map(str, ranged))}, 0 for the others"


def drawing_spec(spec: RobotSpec) -> tuple[RobotSpec, GenerationOptions]:
    """``spec`` with its frames named ``frame<k>`` (k their index in ``spec.frames``) and
    the options that generate every one of them besides the tip (whose functions are the
    unsuffixed ``<r>_fk``, ``<r>_J``)."""
    names = [f"{FRAME_PREFIX}{k}" for k in range(len(spec.frames))]
    frames = tuple(replace(frame, name=name) for frame, name in zip(spec.frames, names))
    tip = names[[f.name for f in spec.frames].index(spec.tip_frame)]
    renamed = replace(spec, frames=frames, tip_frame=tip, digest=spec.digest + DIGEST_SUFFIX)
    return renamed, GenerationOptions(frames=tuple(name for name in names if name != tip))


def body_frame(spec: RobotSpec, joint: int) -> int | None:
    """The index in ``spec.frames`` of the frame of joint ``joint``'s body (0-based): the one
    on that body without an offset (a TOML joint's, a URDF joint's child link), else the first
    on it; None when the body has no frame."""
    on_body = [k for k, frame in enumerate(spec.frames) if frame.body == joint]
    plain = [k for k in on_body if spec.frames[k].offset == sp.eye(4)]
    return (plain or on_body or [None])[0]


def joint_axes(J: np.ndarray, tip: np.ndarray, near: list, prismatic: list) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each joint's axis as a line, from the tip's geometric Jacobian.

    Column j of J is [z_j x (p - o_j); z_j] for a revolute joint (z_j its unit axis, o_j a
    point of it, p the tip) and [z_j; 0] for a prismatic one, so z_j is read from it, and
    for a revolute joint p + z_j x v_j (v_j the column's first three rows) is a point of its
    axis: z x (z x r) = z (z . r) - r for r = p - o_j.

    Parameters
    ----------
    J : ndarray, shape (6, n)
        The tip's J at the posture (base coordinates).
    tip : ndarray, shape (3,)
        The tip's origin p (m).
    near : list of n ndarray, shape (3,)
        For each joint, a point (its body's frame origin, m): the axis is placed at its point
        nearest to it; a prismatic joint's axis passes through it.
    prismatic : list of n bool

    Returns
    -------
    list of (point (3,), direction (3,))
        m and unit vectors, base coordinates.
    """
    out = []
    for j, (point, slides) in enumerate(zip(near, prismatic)):
        if slides:
            direction = J[:3, j] / max(np.linalg.norm(J[:3, j]), np.finfo(float).tiny)
            out.append((np.asarray(point, float), direction))
            continue
        direction = J[3:, j] / max(np.linalg.norm(J[3:, j]), np.finfo(float).tiny)
        on_axis = tip + np.cross(direction, J[:3, j])
        out.append((on_axis + direction * float(direction @ (np.asarray(point, float) - on_axis)), direction))
    return out


def check_drawable(spec: RobotSpec) -> None:
    """SpecError for a spec without a chain (explicit dynamics): nothing to draw."""
    if spec.explicit is not None or not spec.frames or spec.tip_frame is None:
        raise SpecError(spec.source, "", "an explicit-dynamics spec has no chain, hence no frames to draw")


def arm_drawing(spec: RobotSpec, q) -> ArmDrawing:
    """The arm at posture ``q`` (n,), rad or m, every pose from the compiled generated code
    (module docstring).

    Returns
    -------
    ArmDrawing
        Frames, links and joint axes in the base frame (m).

    Raises
    ------
    SpecError
        For a spec without a chain (explicit dynamics).
    """
    from ctgen.simulate import plot  # matplotlib is imported only when something is drawn

    check_drawable(spec)
    renamed, generation = drawing_spec(spec)
    folder, _ = cached_generation(renamed, generation)
    fk_of = {name: frame_quantities(name)[0] for name in generation.frames}
    lib = host.load_library(folder, renamed.name, ("fk", "J", *fk_of.values()))
    q = np.asarray(q, dtype=float)
    frames = []
    for frame, original in zip(renamed.frames, spec.frames):
        position, rotation = lib[fk_of.get(frame.name, "fk")](q)
        frames.append(plot.FramePose(original.name, np.asarray(position, float).reshape(3),
                                     np.asarray(rotation, float).reshape(3, 3)))
    tip = [f.name for f in renamed.frames].index(renamed.tip_frame)
    bodies = [body_frame(spec, j) for j in range(spec.nq)]
    origins = [frames[k].position if k is not None else np.zeros(3) for k in bodies]
    J = np.asarray(lib.J(q), dtype=float).reshape(6, -1)
    prismatic = [j.type == "prismatic" for j in spec.joints]
    axes = tuple(plot.JointAxis(joint.name, point, direction, slides) for joint, (point, direction), slides
                 in zip(spec.joints, joint_axes(J, frames[tip].position, origins, prismatic), prismatic))
    links = np.vstack([np.zeros(3), *[frames[k].position for k in bodies if k is not None], frames[tip].position])
    payload, mass = payload_point(spec, frames, bodies)
    return plot.ArmDrawing(spec.name, tuple(float(v) for v in q), tuple(frames), tip, links, axes, payload, mass)


def payload_point(spec: RobotSpec, frames: list, bodies: list) -> tuple[np.ndarray | None, float]:
    """The spec's payload's centre of mass in the base frame (m; its ``com`` is in its
    body's frame) and its mass (kg); (None, 0) without a payload or a frame on its body."""
    if spec.payload is None:
        return None, 0.0
    body = body_index(spec, spec.payload.link)
    k = None if body is None else bodies[body]
    if k is None:
        return None, 0.0
    frame = frames[k]
    return frame.position + frame.rotation @ np.asarray(spec.payload.com, float), float(spec.payload.mass)
