"""Verify, Pinocchio reference: Pinocchio's algorithms on the same arm, for ``validate --against pinocchio``.

Pinocchio (the ``pin`` wheel) is an independent implementation of rigid-body dynamics:
crba for M, nonLinearEffects for N, computeGeneralizedGravity for G, rnea, aba and
computeRNEADerivatives. Its model comes from the URDF file itself (Pinocchio's own
parser; joints ctgen does not treat as moving are locked with buildReducedModel), or, for
a TOML spec, is assembled here from the spec's numbers with DH transforms written afresh
in numpy, with one frame per FrameSpec (each link's and the tool's). Frames are compared
through framesForwardKinematics, getFrameJacobian and getFrameClassicalAcceleration, both
in LOCAL_WORLD_ALIGNED coordinates. Pinocchio ignores joint friction, so comparisons use
friction-free code.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import sympy as sp

from ctgen.common.errors import SpecError
from ctgen.spec.types import RobotSpec


def _pin():
    try:
        import pinocchio
    except ImportError:
        raise SpecError("pinocchio", "", "needs the Pinocchio wheel: pip install pin") from None
    return pinocchio


def without_friction(spec: RobotSpec) -> RobotSpec:
    """The same arm with viscous and Coulomb friction removed (Pinocchio has neither)."""
    joints = tuple(replace(j, viscous=sp.Integer(0), coulomb=sp.Integer(0)) for j in spec.joints)
    return replace(spec, joints=joints, digest=spec.digest + "-frictionless")


def _value(expr, spec: RobotSpec) -> float:
    return float(sp.sympify(expr).subs(spec.parameter_values))


def _rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _rpy(r, p, y):
    cr, sr, cp, sp_, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp_ * sr - sy * cr, cy * sp_ * cr + sy * sr],
                     [sy * cp, sy * sp_ * sr + cy * cr, sy * sp_ * cr - cy * sr],
                     [-sp_, cp * sr, cp * cr]])


def _se3(pin, rotation=np.eye(3), translation=np.zeros(3)):
    return pin.SE3(np.asarray(rotation, float), np.asarray(translation, float))


def _placements(pin, spec: RobotSpec):
    """For each joint: (placement in the parent joint frame, body placement in its joint frame).

    Standard DH: joint i turns about z of frame i-1, and frame i = Rz(theta) Tz(d) Tx(a) Rx(alpha)
    after the motion. Modified DH: frame i = Rx(alpha) Tx(a) before, Rz(theta) Tz(d) after.
    Origin: Trans(xyz) Rpy before. Matrix (URDF): the given transform before.
    """
    out = []
    previous_after = _se3(pin)
    for j in spec.joints:
        if j.placement in ("dh", "mdh"):
            a, alpha, d, theta = (_value(j.dh[k], spec) for k in ("a", "alpha", "d", "theta"))
            if j.placement == "dh":
                before = _se3(pin)
                after = _se3(pin, _rot_z(theta), [0, 0, d]) * _se3(pin, translation=[a, 0, 0]) * _se3(pin, _rot_x(alpha))
            else:
                before = _se3(pin, _rot_x(alpha)) * _se3(pin, translation=[a, 0, 0])
                after = _se3(pin, _rot_z(theta), [0, 0, d])
        elif j.placement == "origin":
            xyz = [_value(v, spec) for v in j.origin_xyz]
            before = _se3(pin, _rpy(*(_value(v, spec) for v in j.origin_rpy)), xyz)
            after = _se3(pin)
        else:
            m = np.array(j.origin_matrix.subs(spec.parameter_values).evalf(), dtype=float)
            before, after = _se3(pin, m[:3, :3], m[:3, 3]), _se3(pin)
        out.append((previous_after * before, after))
        previous_after = after
    return out


def _joint_model(pin, kind: str, axis: np.ndarray):
    """Pinocchio's specialised joint for an axis along +x, +y or +z (as its URDF parser picks)."""
    aligned = {(1, 0, 0): "X", (0, 1, 0): "Y", (0, 0, 1): "Z"}.get(tuple(axis))
    if aligned:
        return getattr(pin, f"JointModel{'R' if kind == 'revolute' else 'P'}{aligned}")()
    if kind == "revolute":
        return pin.JointModelRevoluteUnaligned(axis)
    return pin.JointModelPrismaticUnaligned(axis)


def model_from_spec(spec: RobotSpec):
    """A Pinocchio Model assembled from the spec's joint table and inertial data."""
    pin = _pin()
    model = pin.Model()
    parent = 0
    armature = []
    placements = _placements(pin, spec)
    for joint, (placement, body) in zip(spec.joints, placements):
        axis = np.array([_value(a, spec) for a in joint.axis])
        axis /= np.linalg.norm(axis)
        joint_model = _joint_model(pin, joint.type, axis)
        parent = model.addJoint(parent, joint_model, placement, joint.name)
        inertia = np.array(joint.inertia.subs(spec.parameter_values).evalf(), dtype=float)
        com = np.array([_value(c, spec) for c in joint.com])
        model.appendBodyToJoint(parent, pin.Inertia(_value(joint.mass, spec), com, inertia), body)
        armature.append(_value(joint.armature, spec))
    model.armature = np.array(armature)
    model.gravity = pin.Motion(np.array([_value(g, spec) for g in spec.gravity]), np.zeros(3))
    for frame in spec.frames:
        m = np.array(frame.offset.subs(spec.parameter_values).evalf(), dtype=float)
        offset = _se3(pin, m[:3, :3], m[:3, 3])
        placement = offset if frame.body < 0 else placements[frame.body][1] * offset
        model.addFrame(pin.Frame(frame.name, frame.body + 1, placement, pin.FrameType.OP_FRAME))
    return model


def model_from_urdf(path: str, spec: RobotSpec, locks: dict):
    """Pinocchio's own reading of the URDF, with every joint ctgen does not move locked."""
    pin = _pin()
    full = pin.buildModelFromUrdf(path)
    keep = {j.name for j in spec.joints}
    q_lock = pin.neutral(full)
    lock_ids = []
    for jid in range(1, full.njoints):
        name = full.names[jid]
        if name in keep:
            continue
        lock_ids.append(jid)
        if name in locks and full.joints[jid].nq == 1:
            q_lock[full.joints[jid].idx_q] = locks[name]
    model = pin.buildReducedModel(full, lock_ids, q_lock) if lock_ids else full
    names = [model.names[i] for i in range(1, model.njoints)]
    if names != [j.name for j in spec.joints]:
        raise SpecError(path, "", f"Pinocchio's joints {names} differ from ctgen's {[j.name for j in spec.joints]}")
    return model


class PinocchioReference:
    """Pinocchio's dynamics of one model, called with ctgen's joint vectors.

    Continuous joints are (cos q, sin q) in Pinocchio's configuration vector; ``config``
    converts.
    """

    def __init__(self, model):
        self.pin = _pin()
        self.model = model
        self.data = model.createData()

    def config(self, q) -> np.ndarray:
        out = np.zeros(self.model.nq)
        for jid in range(1, self.model.njoints):
            joint = self.model.joints[jid]
            value = q[joint.idx_v]
            if joint.nq == 2:
                out[joint.idx_q:joint.idx_q + 2] = np.cos(value), np.sin(value)
            else:
                out[joint.idx_q] = value
        return out

    def M(self, q):
        M = self.pin.crba(self.model, self.data, self.config(q))
        return np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle

    def N(self, q, dq):
        return self.pin.nonLinearEffects(self.model, self.data, self.config(q), np.asarray(dq, float)).copy()

    def C(self, q, dq):
        """Pinocchio's Coriolis matrix (computeCoriolisMatrix: the Christoffel one, dM/dt - 2C skew)."""
        return self.pin.computeCoriolisMatrix(self.model, self.data, self.config(q), np.asarray(dq, float)).copy()

    def G(self, q):
        return self.pin.computeGeneralizedGravity(self.model, self.data, self.config(q)).copy()

    def id(self, q, dq, qdd):
        return self.pin.rnea(self.model, self.data, self.config(q), np.asarray(dq, float), np.asarray(qdd, float)).copy()

    def fd(self, q, dq, tau):
        return self.pin.aba(self.model, self.data, self.config(q), np.asarray(dq, float), np.asarray(tau, float)).copy()

    def frame(self, name: str, q, dq):
        """(p, R, J, a) of frame ``name``: position and rotation in the world frame, the
        6 x n Jacobian and the classical acceleration at ddq = 0, both LOCAL_WORLD_ALIGNED."""
        pin, model, data = self.pin, self.model, self.data
        fid = model.getFrameId(name)
        if fid >= model.nframes:
            raise KeyError(name)
        x, v = self.config(q), np.asarray(dq, float)
        pin.forwardKinematics(model, data, x, v, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        pose = data.oMf[fid]
        pin.computeJointJacobians(model, data, x)
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        a = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).vector
        return pose.translation.copy(), pose.rotation.copy(), J.copy(), a.copy()

    def id_derivatives(self, q, dq, ddq):
        """(dtau/dq, dtau/d(dq), M) from computeRNEADerivatives (M filled in full)."""
        self.pin.computeRNEADerivatives(self.model, self.data, self.config(q), np.asarray(dq, float),
                                        np.asarray(ddq, float))
        M = self.data.M
        return self.data.dtau_dq.copy(), self.data.dtau_dv.copy(), np.triu(M) + np.triu(M, 1).T

    def fd_derivatives(self, q, dq, tau):
        """(d(ddq)/dq, d(ddq)/d(dq), M^-1) from computeABADerivatives (Minv filled in full:
        Pinocchio writes its upper triangle)."""
        self.pin.computeABADerivatives(self.model, self.data, self.config(q), np.asarray(dq, float),
                                       np.asarray(tau, float))
        Minv = self.data.Minv
        return self.data.ddq_dq.copy(), self.data.ddq_dv.copy(), np.triu(Minv) + np.triu(Minv, 1).T

    def dN(self, q, dq):
        """(dN/dq, dN/ddq) from computeRNEADerivatives at zero acceleration."""
        n = self.model.nv
        self.pin.computeRNEADerivatives(self.model, self.data, self.config(q), np.asarray(dq, float), np.zeros(n))
        return self.data.dtau_dq.copy(), self.data.dtau_dv.copy()


def with_payload(model, spec: RobotSpec):
    """``model`` (read from the URDF file, without ``spec``'s payload) with the payload
    appended to its body by Pinocchio's own inertia algebra (appendBodyToJoint)."""
    pin = _pin()
    payload = spec.payload
    joint = model.getJointId(payload.link)
    model.appendBodyToJoint(joint, pin.Inertia(payload.mass, np.array(payload.com, float), payload.inertia_matrix),
                            pin.SE3.Identity())
    return model


def reference_for(spec: RobotSpec, locks: dict | None = None) -> PinocchioReference:
    """Pinocchio's model of ``spec``: from the URDF file for URDF input (with the spec's
    payload appended), else from the spec."""
    if spec.source.lower().endswith(".urdf"):
        model = model_from_urdf(spec.source, spec, locks or {})
        return PinocchioReference(with_payload(model, spec) if spec.payload is not None else model)
    return PinocchioReference(model_from_spec(spec))


def write_model_text(model, path, q, v, a, frame: str) -> None:
    """Write ``model``, its frame ``frame`` (the tip) and one state in the text form
    ``runtime_c/pinocchio_bench`` reads.

    Joint types are Pinocchio's own (``JointModelRZ``, ...), bodies are given in their
    joint frames, so the C++ program rebuilds exactly this model.
    """
    ref = PinocchioReference(model)
    lines = [f"{model.njoints - 1} " + " ".join(repr(float(g)) for g in model.gravity.linear)]
    for jid in range(1, model.njoints):
        joint = model.joints[jid]
        kind = joint.shortname()
        axis = getattr(joint.extract(), "axis", np.zeros(3)) if "Unaligned" in kind else np.zeros(3)
        placement = model.jointPlacements[jid]
        inertia = model.inertias[jid]
        numbers = [*axis, *placement.rotation.ravel(), *placement.translation, inertia.mass,
                   *inertia.lever, *inertia.inertia.ravel(), model.armature[joint.idx_v]]
        lines.append(kind + " " + " ".join(repr(float(x)) for x in numbers))
    tip = model.frames[model.getFrameId(frame)]
    lines.append(f"frame {tip.parentJoint} " + " ".join(
        repr(float(x)) for x in (*tip.placement.rotation.ravel(), *tip.placement.translation)))
    state = [*ref.config(q), *np.asarray(v, float), *np.asarray(a, float)]
    lines.append(" ".join(repr(float(x)) for x in state))
    Path(path).write_text("\n".join(lines) + "\n")
