"""Codegen, MJCF: an arm as a MuJoCo model, for ``ctgen export --mjcf`` and the MuJoCo plant.

Two routes, one per kind of input:

- a TOML chain (DH, modified DH, origin/axis; the built-in arms) is written as MJCF by
  :func:`chain_mjcf`: one body per joint placed by the chain's constant transforms
  (ctgen.dynamics.chain: ``A_i Motion(q_i) B_i``), its joint (hinge or slide) at the body
  origin, its link's inertial, gravity, and a capsule per link for looks;
- a URDF goes to MuJoCo's own URDF parser as it is, in a copy prepared by
  :func:`prepared_urdf` (joints ctgen holds still made fixed, visuals dropped, ctgen's
  compiler settings added), so that the plant owes nothing to ctgen's URDF reader.

Joint friction maps to MuJoCo's joint attributes: viscous -> ``damping`` (a passive force
-b dq, exactly ctgen's), armature -> ``armature`` (added to M's diagonal, exactly ctgen's),
Coulomb -> ``frictionloss``, which MuJoCo does not write as Fc sign(dq) but as a
constraint solved each step with a soft (regularised) impulse bounded by Fc: near dq = 0 it
holds the joint instead of chattering, so the two plants agree only where friction is zero
(docs/mujoco.md).

Every name (joint names, the model name) is written through
:func:`ctgen.common.text.xml_attribute`; every number is a finite float written by
``repr`` (round trip); the URDF copy is the tree ElementTree parsed, serialised again by
ElementTree, with no input text ever pasted into it.
"""

from __future__ import annotations

import hashlib
import math
import os
import stat
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import sympy as sp

from ctgen.common import files
from ctgen.common.errors import SpecError
from ctgen.common.text import xml_attribute
from ctgen.common.version import __version__
from ctgen.dynamics.chain import chain_from_spec
from ctgen.spec.payload import digest_with_payload
from ctgen.spec.types import MAX_SPEC_FILE_MB, RobotSpec
from ctgen.spec.urdf import MOVING, read_xml

#: MuJoCo refuses a moving body whose mass or any principal moment of inertia is below
#: mjMINVAL = 1e-15 (a point mass, or the Puma's massless link 1). Such a body is written
#: with this much mass (kg) or this much more inertia about every axis (kg m^2, a tiny
#: sphere), ten times mjMINVAL: M and N change by at most about 1e-14 (times the arm's
#: reach squared), two orders below the 1e-12 the M, N comparison holds them to.
MIN_MASS = 1e-14
MIN_INERTIA = 1e-14
#: The capsules drawn for looks have this radius, relative to the longest link (m / m);
#: they have no mass (inertias are given) and no contacts.
LOOKS_RADIUS = 0.08
#: ctgen's compiler settings for a URDF: fixed links stay bodies (MuJoCo's fusion would
#: only regroup them), inertias as written (no "balancing"), visual geometry dropped,
#: inertias never derived from geometry (ctgen reads only <inertial>), radians.
URDF_COMPILER = {"angle": "radian", "balanceinertia": "false", "discardvisual": "true",
                 "fusestatic": "false", "inertiafromgeom": "false", "strippath": "true"}


def _number(value) -> str:
    return repr(float(value))


def _numbers(values) -> str:
    return " ".join(_number(v) for v in values)


def _quaternion(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z), MuJoCo's order, of a rotation matrix (Shepperd's
    method: the largest of the four candidates divides, so no branch loses precision)."""
    r = rotation
    trace = np.trace(r)
    candidates = [trace, r[0, 0], r[1, 1], r[2, 2]]
    k = int(np.argmax(candidates))
    if k == 0:
        s = 2 * math.sqrt(1 + trace)
        q = [s / 4, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    elif k == 1:
        s = 2 * math.sqrt(1 + r[0, 0] - r[1, 1] - r[2, 2])
        q = [(r[2, 1] - r[1, 2]) / s, s / 4, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
    elif k == 2:
        s = 2 * math.sqrt(1 + r[1, 1] - r[0, 0] - r[2, 2])
        q = [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, s / 4, (r[1, 2] + r[2, 1]) / s]
    else:
        s = 2 * math.sqrt(1 + r[2, 2] - r[0, 0] - r[1, 1])
        q = [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, s / 4]
    q = np.array(q)
    return q / np.linalg.norm(q)


def _refuse_explicit(spec: RobotSpec) -> None:
    if spec.explicit is not None:
        raise SpecError(spec.source, "[dynamics]", "an explicit-dynamics spec has no bodies, joint placements or "
                                                   "inertias: there is no arm to write as MJCF or give to MuJoCo")


def parameter_values(spec: RobotSpec, parameters: dict | None = None) -> dict:
    """``{symbol: value}`` of the spec's parameters: the nominal ones, with ``parameters``
    (name -> value) instead where given. The plant's own parameter set (``simulate
    --plant-param``) enters the MuJoCo model here."""
    overrides = parameters or {}
    unknown = sorted(set(overrides) - {k for k, _ in spec.parameters})
    if unknown:
        raise SpecError(spec.source, "parameters", f"has no parameter {unknown[0]!r}")
    return {spec.symbols[k]: float(overrides.get(k, v)) for k, v in spec.parameters}


def _evaluator(spec: RobotSpec, values: dict):
    """A function from a sympy expression or matrix of the spec to floats at ``values``."""
    def evaluate(expression) -> np.ndarray:
        if isinstance(expression, sp.MatrixBase):
            out = np.array(expression.subs(values).evalf(), dtype=float)
        else:
            out = np.array(float(sp.sympify(expression).subs(values)))
        if not np.all(np.isfinite(out)):
            raise SpecError(spec.source, "parameters", "make a value of the arm non-finite")
        return out
    return evaluate


def _inertial(mass: float, com: np.ndarray, inertia: np.ndarray, after: np.ndarray) -> tuple:
    """Mass, centre of mass and inertia (about it) in the MuJoCo body's frame, which is
    the joint frame: the link frame is ``after`` (B) in it. MIN_MASS and MIN_INERTIA
    applied (see there)."""
    rotation = after[:3, :3]
    centre = rotation @ com + after[:3, 3]
    tensor = rotation @ inertia @ rotation.T
    return max(mass, MIN_MASS), centre, floored_inertia((tensor + tensor.T) / 2)


def floored_inertia(tensor: np.ndarray) -> np.ndarray:
    """``tensor`` (3x3, kg m^2) with MIN_INERTIA added to its diagonal when its smallest
    principal moment is below it (a point mass, a thin rod: MuJoCo refuses those)."""
    if np.linalg.eigvalsh(tensor)[0] < MIN_INERTIA:
        return tensor + MIN_INERTIA * np.eye(3)
    return tensor


def chain_mjcf(spec: RobotSpec, step: float, parameters: dict | None = None) -> str:
    """The MJCF document of a chain spec.

    Parameters
    ----------
    spec : RobotSpec
        A TOML chain (not an explicit-dynamics spec: SpecError).
    step : float
        The ``<option timestep>`` (s), the RK4 step the model is written for.
    parameters : dict of str to float, optional
        Parameter values instead of the nominal ones (the plant's own set).

    Returns
    -------
    str
        MJCF: body ``link<i>`` carries joint i (the spec's joint name) and link i; the
        world frame is the spec's base frame; gravity is the spec's.
    """
    _refuse_explicit(spec)
    evaluate = _evaluator(spec, parameter_values(spec, parameters))
    chain = chain_from_spec(spec)
    before = [evaluate(j.before) for j in chain.joints]
    after = [evaluate(j.after) for j in chain.joints]
    # body i sits at B_{i-1} A_i in body i-1 (the world for i = 1); its capsule runs to
    # where the next body starts, the last one to its link frame's origin
    placements = [before[0]] + [after[i - 1] @ before[i] for i in range(1, chain.nq)]
    ends = [placements[i + 1][:3, 3] for i in range(chain.nq - 1)] + [after[-1][:3, 3]]
    longest = max([float(np.linalg.norm(e)) for e in ends] + [0.1])
    radius = LOOKS_RADIUS * longest
    gravity = evaluate(chain.gravity).ravel()
    # an XML comment may not hold "--": only the robot name (an identifier) and the version go in
    lines = [(f"<!-- {spec.name}: MJCF written by ctgen {__version__.replace('-', '.')}, one body per joint, "
              "the inertias of the spec -->"),
             f'<mujoco model="{xml_attribute(spec.name)}">',
             '  <compiler angle="radian" autolimits="true" balanceinertia="false" inertiafromgeom="false"/>',
             f'  <option timestep="{_number(step)}" integrator="RK4" gravity="{_numbers(gravity)}"/>',
             "  <worldbody>"]
    for i, (joint, spec_joint, link) in enumerate(zip(chain.joints, spec.joints, chain.links)):
        indent = "  " * (i + 2)
        placement = placements[i]
        mass, centre, tensor = _inertial(float(evaluate(link.mass)), evaluate(link.com).ravel(),
                                         evaluate(link.inertia), after[i])
        axis = evaluate(joint.axis).ravel()
        kind = "hinge" if joint.kind == "revolute" else "slide"
        limits = (f' range="{_numbers([spec_joint.lower, spec_joint.upper])}"'
                  if spec_joint.lower is not None and spec_joint.upper is not None else "")
        friction = "".join(f' {name}="{_number(evaluate(value))}"' for name, value in (
            ("damping", chain.viscous[i]), ("frictionloss", chain.coulomb[i]), ("armature", chain.armature[i])))
        end = ends[i]
        looks = (f'<geom type="capsule" fromto="0 0 0 {_numbers(end)}" size="{_number(radius)}"'
                 if np.linalg.norm(end) > radius else f'<geom type="sphere" size="{_number(radius)}"')
        tensor_entries = [tensor[0, 0], tensor[1, 1], tensor[2, 2], tensor[0, 1], tensor[0, 2], tensor[1, 2]]
        lines += [(f'{indent}<body name="link{i + 1}" pos="{_numbers(placement[:3, 3])}" '
                   f'quat="{_numbers(_quaternion(placement[:3, :3]))}">'),
                  (f'{indent}  <joint name="{xml_attribute(joint.name)}" type="{kind}" axis="{_numbers(axis)}"'
                   f'{limits}{friction}/>'),
                  (f'{indent}  <inertial pos="{_numbers(centre)}" mass="{_number(mass)}" '
                   f'fullinertia="{_numbers(tensor_entries)}"/>'),
                  f'{indent}  {looks} contype="0" conaffinity="0" rgba="0.6 0.65 0.7 1"/>']
    lines += ["  " * (i + 2) + "</body>" for i in reversed(range(chain.nq))]
    lines += ["  </worldbody>", "</mujoco>", ""]
    return "\n".join(lines)


def urdf_bytes(spec: RobotSpec) -> bytes:
    """The URDF file ``spec`` was read from, read again and checked to be the same bytes
    (its digest), so that every number in it is one the spec stage has validated."""
    data = files.read_input(spec.source, "URDF", MAX_SPEC_FILE_MB)
    digest = hashlib.sha256(data + spec.selection.describe().encode()).hexdigest()
    if spec.payload is not None:
        digest = digest_with_payload(digest, spec.payload)
    if digest != spec.digest:
        raise SpecError(spec.source, "", "changed since ctgen read it; run the command again")
    return data


def _origin(element: ET.Element | None) -> np.ndarray:
    """The 4x4 transform of a (validated) URDF ``<origin>``: Trans(xyz) Rz(y) Ry(p) Rx(r)."""
    xyz = [float(v) for v in (element.get("xyz", "0 0 0") if element is not None else "0 0 0").split()]
    r, p, y = [float(v) for v in (element.get("rpy", "0 0 0") if element is not None else "0 0 0").split()]
    cr, sr, cp, sp_, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    out = np.eye(4)
    out[:3, :3] = [[cy * cp, cy * sp_ * sr - sy * cr, cy * sp_ * cr + sy * sr],
                   [sy * cp, sy * sp_ * sr + cy * cr, sy * sp_ * cr - cy * sr],
                   [-sp_, cp * sr, cp * cr]]
    out[:3, 3] = xyz
    return out


def _rpy(rotation: np.ndarray) -> list[float]:
    """URDF roll, pitch, yaw of a rotation matrix (the inverse of :func:`_origin`'s)."""
    pitch = math.atan2(-rotation[2, 0], math.hypot(rotation[0, 0], rotation[1, 0]))
    if math.hypot(rotation[0, 0], rotation[1, 0]) < 1e-12:  # gimbal lock: roll carries it all
        return [math.atan2(-rotation[1, 2], rotation[1, 1]), pitch, 0.0]
    return [math.atan2(rotation[2, 1], rotation[2, 2]), pitch, math.atan2(rotation[1, 0], rotation[0, 0])]


def _locked_origin(joint: ET.Element, value: float) -> dict:
    """``<origin>`` attributes of a joint held at ``value`` (rad or m) as a fixed joint."""
    axis_element = joint.find("axis")
    axis = np.array([float(v) for v in (axis_element.get("xyz", "1 0 0") if axis_element is not None
                                        else "1 0 0").split()])
    axis = axis / np.linalg.norm(axis)
    motion = np.eye(4)
    if joint.get("type") == "prismatic":
        motion[:3, 3] = axis * value
    else:
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        motion[:3, :3] = np.eye(3) + math.sin(value) * k + (1 - math.cos(value)) * k @ k
    pose = _origin(joint.find("origin")) @ motion
    return {"xyz": _numbers(pose[:3, 3]), "rpy": _numbers(_rpy(pose[:3, :3]))}


def _not_a_regular_file(folder: Path, filename: str) -> bool:
    """Whether the mesh MuJoCo would open for ``filename`` (its base name in ``folder``:
    URDF_COMPILER strips paths) exists and is no regular file: a FIFO its loader would wait
    on for ever, a device it would read without end. A missing one MuJoCo reports itself."""
    try:
        return not stat.S_ISREG(os.stat(folder / Path(filename).name).st_mode)
    except (OSError, ValueError):  # absent, or a name the file system cannot hold
        return False


def prepared_urdf(spec: RobotSpec, keep_collision: bool) -> str:
    """The URDF ``spec`` came from, prepared for MuJoCo's URDF parser.

    In the copy: every moving joint that is not one of the spec's joints (off the chain,
    above ``--base``, ``--lock``-ed) is fixed, at its lock value; ``<visual>`` elements
    are dropped, ``<collision>`` ones too unless ``keep_collision``; ``<dynamics>`` go
    when the spec was read with ``--no-friction``; the file's own ``<mujoco>`` element is
    replaced by ctgen's (URDF_COMPILER, ``meshdir`` the URDF's folder).

    Returns
    -------
    str
        The document, for ``mujoco.MjModel.from_xml_string`` (nothing is written).
    """
    selection = spec.selection
    root = read_xml(urdf_bytes(spec), spec.source)
    moving = {j.name for j in spec.joints}
    for element in root.findall("mujoco"):
        root.remove(element)
    mesh_folder = Path(spec.source).resolve().parent
    for link in root.findall("link"):
        for tag in ("visual",) if keep_collision else ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
        for element in link.findall("collision"):
            if any(_not_a_regular_file(mesh_folder, mesh.get("filename", "")) for mesh in element.iter("mesh")):
                link.remove(element)  # contacts are off: a collision mesh only draws
    for joint in root.findall("joint"):
        if joint.get("type") in MOVING and joint.get("name") not in moving:
            value = selection.locks.get(joint.get("name"), 0.0)
            if value != 0.0:
                origin = joint.find("origin")
                if origin is None:
                    origin = ET.SubElement(joint, "origin")
                origin.attrib.update(_locked_origin(joint, value))
            joint.set("type", "fixed")
        if not selection.friction:
            for element in joint.findall("dynamics"):
                joint.remove(element)
    options = ET.SubElement(root, "mujoco")
    ET.SubElement(options, "compiler", {**URDF_COMPILER, "meshdir": str(mesh_folder)})
    return ET.tostring(root, encoding="unicode")
