"""Codegen, kinematics: the pose, geometric Jacobian and drift term of a frame, the
task-space inertia, one builder per quantity.

Built in SX from the chain's own transforms (:func:`ctgen.dynamics.chain.joint_frames`,
the code the dynamics use too), so the kinematics cannot disagree with the dynamics:

- ``fk(q) -> p, R``: the frame's origin (m) and rotation (columns: the frame's axes) in
  the base frame;
- ``J(q) -> J``, 6 x n: rows 1-3 the velocity of the frame's origin, rows 4-6 its angular
  velocity, both in base-frame coordinates (Pinocchio's LOCAL_WORLD_ALIGNED); column j is
  ``[z_j x (p - o_j); z_j]`` for a revolute joint, ``[z_j; 0]`` for a prismatic one;
- ``Jdot_dq(q, dq) -> a``: J'(q, dq) dq = d(J dq)/dq dq by CasADi's AD, the classical
  acceleration of the frame (second derivative of p; derivative of the angular velocity)
  when ddq = 0;
- ``fk_J(q) -> p, R, J``: the tip's fk and J in one call, sharing the joint transforms;
- ``Lambda(q) = (J_t M^-1 J_t^T)^-1``, the task-space inertia of the tip over the task
  rows (:func:`task_rows`), defined where J_t has full row rank.

The tip frame's functions have no suffix (``<r>_fk``); another frame's carry its name
(``<r>_fk_<frame>``), checked by :func:`ctgen.common.text.frame_name_problem`.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ctgen.codegen.functions import ldl_solve
from ctgen.codegen.ports import (
    GeneratedFunction,
    Port,
    dq_port,
    make_function,
    q_port,
    vector,
)
from ctgen.common.errors import SpecError
from ctgen.common.text import c_comment, frame_name_problem, quoted
from ctgen.dynamics.chain import joint_frames
from ctgen.dynamics.symbolic import SymbolicModel
from ctgen.spec.types import RobotSpec

#: Names of the six task coordinates, position then rotation vector (CSV x1..x6).
TASK_COORDINATES = ("x", "y", "z", "rx", "ry", "rz")
#: Below this sin(angle) the rotation vector of a rotation matrix takes the series
#: angle/sin(angle) = 1 + angle^2/6 (error below 1e-17 there) instead of the division.
SMALL_ANGLE_SINE = 1e-4


@dataclass(frozen=True)
class FrameKinematics:
    """A frame's kinematics as SX expressions of the model's q and dq.

    Attributes
    ----------
    name : str
    position : casadi.SX, shape (3, 1)
    rotation : casadi.SX, shape (3, 3)
    jacobian : casadi.SX, shape (6, n)
    drift : casadi.SX, shape (6, 1)
        J'(q, dq) dq.
    """

    name: str
    position: ca.SX
    rotation: ca.SX
    jacobian: ca.SX
    drift: ca.SX


def has_kinematics(model: SymbolicModel) -> bool:
    """Whether the model has a chain (an explicit-dynamics model has no frames)."""
    return model.chain is not None and model.chain.tip is not None


def frame_kinematics(model: SymbolicModel, name: str) -> FrameKinematics:
    """Pose, Jacobian and drift of the chain's frame ``name`` (KeyError if none)."""
    chain, algebra = model.chain, model.algebra
    frame = {f.name: f for f in chain.frames}[name]
    joints = joint_frames(chain, algebra)
    offset = algebra.constant(frame.offset)
    pose = offset if frame.body < 0 else joints[frame.body].link @ offset
    p, R = pose[:3, 3], pose[:3, :3]
    J = ca.SX.zeros(6, chain.nq)
    for j in range(frame.body + 1):
        z, o = joints[j].axis, joints[j].origin
        if chain.joints[j].kind == "revolute":
            J[:3, j] = ca.cross(z, p - o)
            J[3:, j] = z
        else:
            J[:3, j] = z
    drift = ca.mtimes(ca.jacobian(ca.mtimes(J, model.dq), model.q), model.dq)
    return FrameKinematics(name, p, R, J, drift)


def task_rows(model: SymbolicModel) -> tuple[int, ...]:
    """The rows of the tip's J the task-space quantities and laws use (0-based).

    An arm of 6 or more joints controls the whole pose: rows 0-5. An arm of fewer
    joints controls the position rows of J that are not identically zero (structurally,
    in the SX graph): planar2 x and y, a spatial 3-joint arm x, y, z. Orientation is then
    left free; an arm with fewer joints than those rows never has J of full row rank.
    """
    if model.nq >= 6:
        return tuple(range(6))
    J = frame_kinematics(model, model.chain.tip).jacobian
    return tuple(r for r in range(3) if not all(J[r, c].is_zero() for c in range(model.nq)))


def task_rows_text(rows: tuple) -> str:
    return ", ".join(f"{r + 1} ({TASK_COORDINATES[r]})" for r in rows)


def rotation_vector(R: ca.SX) -> ca.SX:
    """The rotation vector (axis times angle, angle in [0, pi]) of a rotation matrix.

    Away from pi, from the skew part: v = vee(R - R^T)/2 = sin(angle) axis, angle =
    atan2(|v|, (trace - 1)/2), result angle/sin(angle) v (series below SMALL_ANGLE_SINE).
    When cos(angle) < 0 the axis comes from the symmetric part instead, (R + R^T)/2 - cos
    I = (1 - cos) axis axis^T, by its largest diagonal entry, signed along v: accurate up
    to and at pi, where v vanishes. No division by zero on either branch.
    """
    v = 0.5 * ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])
    s = ca.norm_2(v)
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1)
    angle = ca.atan2(s, c)
    small = s < SMALL_ANGLE_SINE
    near = ca.if_else(small, 1 + angle * angle / 6, angle / ca.if_else(small, 1, s)) * v
    B = 0.5 * (R + R.T) - c * ca.SX.eye(3)
    one_minus_c = 1 - c
    candidates = [B[:, k] / ca.sqrt(ca.fmax(B[k, k], 1e-30) * one_minus_c) for k in range(3)]
    largest_0 = ca.logic_and(B[0, 0] >= B[1, 1], B[0, 0] >= B[2, 2])
    axis = ca.if_else(largest_0, candidates[0], ca.if_else(B[1, 1] >= B[2, 2], candidates[1], candidates[2]))
    axis = ca.if_else(ca.dot(axis, v) < 0, -axis, axis)
    return ca.if_else(c < 0, angle * axis, near)


#: The tip's kinematic functions (:func:`kinematics_functions`), whose names no frame's may take.
TIP_QUANTITIES = ("fk", "J", "Jdot_dq", "fk_J", "Lambda")


def frame_quantities(name: str) -> tuple[str, str, str]:
    """The functions of one ``--frame``: ``fk_<name>``, ``J_<name>``, ``Jdot_dq_<name>``."""
    return f"fk_{name}", f"J_{name}", f"Jdot_dq_{name}"


def check_frames(spec: RobotSpec, frames: tuple) -> None:
    """The frames asked for by ``--frame`` exist in ``spec``, their names can be part of a
    C name, and their functions' names are not the tip's (a frame named ``J`` would declare
    ``<r>_fk_J`` beside the tip's; frames of different names have different functions, and
    GenerationOptions drops a frame given twice); else SpecError naming the spec and ``--frame``."""
    names = [f.name for f in spec.frames]
    for name in frames:
        if not names:
            raise SpecError(spec.source, "--frame", "an explicit-dynamics spec has no chain, hence no frames")
        if name not in names:
            raise SpecError(spec.source, "--frame",
                            f"no frame named {quoted(name)} (frames: {quoted(', '.join(names), 400)})")
        problem = frame_name_problem(name)
        if problem:
            raise SpecError(spec.source, "--frame", f"frame {problem}")
        clash = sorted(set(TIP_QUANTITIES) & set(frame_quantities(name)))
        if clash:
            raise SpecError(spec.source, "--frame", f"frame {quoted(name)}: its function {spec.name}_{clash[0]} "
                                                   "would have the name of the tip's function; rename the joint or "
                                                   "link, or generate without this frame")


# -- one builder per emitted quantity --------------------------------------------------


def frame_text(name: str) -> str:
    """A frame's name as the header's comments show it: input text, so through c_comment."""
    return c_comment(name)


def _which(model: SymbolicModel, frame: str) -> str:
    return f"the tip frame ({frame_text(frame)})" if frame == model.chain.tip else f"frame {frame_text(frame)}"


def fk_function(model: SymbolicModel, kin: FrameKinematics, quantity: str) -> GeneratedFunction:
    n = model.nq
    return make_function(
        model, quantity, [(q_port(n), model.q)],
        [(vector("pos", 3, "position p of the frame's origin in the base frame (m)"), kin.position),
         (Port("R", 3, 3, "rotation of the frame in the base frame, column-major: column k is its axis k (base coordinates)"),
          kin.rotation)],
        f"Forward kinematics of {_which(model, kin.name)}: its pose in the base frame.")


def jacobian_function(model: SymbolicModel, kin: FrameKinematics, quantity: str) -> GeneratedFunction:
    n = model.nq
    return make_function(
        model, quantity, [(q_port(n), model.q)],
        [(Port("J", 6, n, "rows 1-3 d(p)/d(dq) (m/rad or 1), rows 4-6 angular velocity / dq (1 or 0), base coordinates"),
          kin.jacobian)],
        f"Geometric Jacobian of {_which(model, kin.name)}: [v; w] = J(q) dq, v the velocity of the "
        "frame's origin and w its angular velocity, both in base-frame coordinates (Pinocchio's "
        "LOCAL_WORLD_ALIGNED).")


def pose_and_jacobian_function(model: SymbolicModel, kin: FrameKinematics) -> GeneratedFunction:
    """fk and J of the tip in one call, ``<r>_fk_J``: what a task-space controller needs
    every sample, with the joint transforms computed once for both."""
    n = model.nq
    fk, jac = fk_function(model, kin, "fk"), jacobian_function(model, kin, "J")
    return make_function(
        model, "fk_J", [(q_port(n), model.q)],
        [(fk.outputs[0], kin.position), (fk.outputs[1], kin.rotation), (jac.outputs[0], kin.jacobian)],
        f"Pose and geometric Jacobian of {_which(model, kin.name)} in one call: the outputs of <r>_fk and "
        "<r>_J, sharing their computation.")


def drift_function(model: SymbolicModel, kin: FrameKinematics, quantity: str) -> GeneratedFunction:
    n = model.nq
    return make_function(
        model, quantity, [(q_port(n), model.q), (dq_port(n), model.dq)],
        [(vector("a", 6, "J'(q, dq) dq: linear (m/s^2) then angular (rad/s^2), base coordinates"), kin.drift)],
        f"Drift term of {_which(model, kin.name)}: J'(q, dq) dq, the classical acceleration of the "
        "frame when ddq = 0 (Pinocchio's getFrameClassicalAcceleration, LOCAL_WORLD_ALIGNED), "
        "by CasADi AD of J dq.")


def task_inertia(model: SymbolicModel, J: ca.SX) -> ca.SX:
    """(J M^-1 J^T)^-1 for the task rows J (m x n), by LDL^T solves."""
    m = J.shape[0]
    inverse = ca.mtimes(J, ldl_solve(model.M, J.T))
    return ldl_solve(inverse, ca.SX.eye(m))


def task_inertia_function(model: SymbolicModel, kin: FrameKinematics, rows: tuple) -> GeneratedFunction:
    n, m = model.nq, len(rows)
    J = kin.jacobian[list(rows), :]
    return make_function(
        model, "Lambda", [(q_port(n), model.q)],
        [(Port("Lambda", m, m, "task-space inertia (kg, kg m, kg m^2 by rows), symmetric positive definite"),
          task_inertia(model, J))],
        f"Task-space inertia of {_which(model, kin.name)}: Lambda(q) = (J_t M^-1 J_t^T)^-1, J_t the "
        f"task rows {task_rows_text(rows)} of J; defined where J_t has full row rank (not at a "
        "singularity).")


def kinematics_functions(model: SymbolicModel, frames: tuple = ()) -> list[GeneratedFunction]:
    """fk, J and Jdot_dq of the tip, fk_J, Lambda, then fk, J and Jdot_dq of each of ``frames``;
    none for a model without a chain. The frames are checked (:func:`check_frames`)."""
    if not has_kinematics(model):
        return []
    tip = frame_kinematics(model, model.chain.tip)
    out = [fk_function(model, tip, "fk"), jacobian_function(model, tip, "J"), drift_function(model, tip, "Jdot_dq"),
           pose_and_jacobian_function(model, tip), task_inertia_function(model, tip, task_rows(model))]
    for name in frames:
        kin = frame_kinematics(model, name)
        fk, jacobian, drift = frame_quantities(name)
        out += [fk_function(model, kin, fk), jacobian_function(model, kin, jacobian), drift_function(model, kin, drift)]
    return out
