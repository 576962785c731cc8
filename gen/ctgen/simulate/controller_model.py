"""Simulate, controller model: a controller whose model is a second spec's (``simulate
--controller-spec``), the plant the first's.

ctgen_sim compiles one generated robot and gives its plant and its controller parameter
vectors of their own (``--plant-p``, ``--ctrl-p``). A second spec with the same kinematics
differs from the plant only in its bodies' masses, centres of mass and inertias and its
joints' friction and armature, so both are one generated robot whose dynamic numbers are
parameters: the plant spec's joints with each of those numbers a symbol
(:func:`parametrised`), the plant's numbers in ``plant_p`` (:func:`body_values`) and the
controller spec's, moved into the plant spec's link frames through the standard parameters
of ctgen.dynamics.regressor, in ``ctrl_p`` (:func:`controller_values`). Specs with other
kinematics are refused (:func:`kinematics_problem`): a controller with another arm's
geometry needs code of its own, which one ctgen_sim does not link.
"""

from __future__ import annotations

import hashlib
from dataclasses import replace

import numpy as np
import sympy as sp

from ctgen.common.errors import OptionError
from ctgen.common.text import quoted
from ctgen.dynamics.chain import Chain, chain_from_spec
from ctgen.dynamics.regressor import BODY_FIELDS, JOINT_FIELDS, body_inertial, standard_values
from ctgen.spec.payload import inertia_tensor
from ctgen.spec.types import RobotSpec

#: Each joint's dynamic numbers, in the order of its parameters: the link's mass (kg),
#: centre of mass (m) and inertia about it (kg m^2), in the spec's link frame, then the
#: joint's viscous and Coulomb friction and armature.
FIELDS = ("mass", "cx", "cy", "cz", "ixx", "iyy", "izz", "ixy", "ixz", "iyz", "viscous", "coulomb", "armature")
#: (row, column) of the inertia entries of FIELDS.
_INERTIA = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
#: The largest difference (m, or a rotation matrix's entry) between two specs' joint frames
#: that still counts as the same kinematics: ``ctgen identify -o`` writes a URDF's merged
#: transforms as round-trip numbers and roll-pitch-yaw angles, which come back to ~1e-15;
#: any real difference in an arm's geometry is millimetres.
KINEMATICS_TOLERANCE = 1e-9
#: Seeded random configurations (and q = 0) at which the joint frames are compared.
KINEMATICS_POINTS = 3


def parameter_names(n: int) -> list[str]:
    """The dynamic parameters of an ``n``-joint arm: ``ctrlmodel_<field><joint>``, a prefix
    no spec parameter carries (:func:`parametrised` refuses one that does)."""
    return [f"ctrlmodel_{name}{i + 1}" for i in range(n) for name in FIELDS]


def parametrised(spec: RobotSpec) -> RobotSpec:
    """``spec`` with every joint's dynamic numbers (FIELDS) symbols of new parameters
    (:func:`parameter_names`, nominal the spec's numbers), appended to its own; the
    kinematics keep the spec's parameters. Its digest says so (the build cache's key)."""
    names = parameter_names(spec.nq)
    taken = sorted(set(names) & set(spec.symbols))
    if taken:
        raise OptionError("model.spec", f"{spec.source} has a parameter called {taken[0]!r}, a name the "
                                        "controller's model needs; rename it")
    symbols = {name: sp.Symbol(name, real=True) for name in names}
    joints = []
    for i, joint in enumerate(spec.joints):
        s = [symbols[f"ctrlmodel_{name}{i + 1}"] for name in FIELDS]
        joints.append(replace(joint, mass=s[0], com=tuple(s[1:4]), inertia=inertia_tensor(*s[4:10]),
                              viscous=s[10], coulomb=s[11], armature=s[12]))
    nominal = body_values(spec, spec.parameter_values)
    return replace(spec, joints=tuple(joints), parameters=spec.parameters + tuple(zip(names, nominal)),
                   symbols={**spec.symbols, **symbols},
                   digest=hashlib.sha256(f"{spec.digest} dynamics as parameters".encode()).hexdigest())


def body_values(spec: RobotSpec, values: dict) -> list[float]:
    """The FIELDS of every joint of ``spec`` with ``values`` ({symbol: number}) put in."""
    out = []
    for joint in spec.joints:
        inertia = joint.inertia
        numbers = [joint.mass, *joint.com, *(inertia[r, c] for r, c in _INERTIA),
                   joint.viscous, joint.coulomb, joint.armature]
        out += [float(sp.sympify(e).subs(values)) for e in numbers]
    return out


def controller_values(plant: RobotSpec, plant_values: dict, controller: RobotSpec) -> list[float]:
    """The controller spec's dynamic numbers in the FIELDS of the plant spec's joints.

    Both specs put each body's numbers in their own link frame; through the standard
    parameters (in the frame of the joint, the same for both: :func:`kinematics_problem`)
    they are moved into the plant spec's: c_link = R_B^T (c - p_B), I_link = R_B^T I R_B,
    with (R_B, p_B) the plant chain's transform B from the joint frame to the link frame.
    """
    theta = standard_values(chain_from_spec(controller), controller.parameter_values)
    chain = chain_from_spec(plant)
    n, out = plant.nq, []
    for i, joint in enumerate(chain.joints):
        mass, com, inertia = body_inertial(theta, i)
        after = np.array(joint.after.subs(plant_values).evalf(), dtype=float)
        r_b, p_b = after[:3, :3], after[:3, 3]
        com_link, inertia_link = r_b.T @ (com - p_b), r_b.T @ inertia @ r_b
        start = len(BODY_FIELDS) * n + len(JOINT_FIELDS) * i
        out += [mass, *com_link, *(inertia_link[r, c] for r, c in _INERTIA), *theta[start:start + 3]]
    return [float(v) for v in out]


def _joint_frames(chain: Chain, values: dict, q: np.ndarray) -> list[np.ndarray]:
    """Every joint's frame (after its motion, before B) in the base frame at ``q``, (4, 4) each."""
    from scipy.spatial.transform import Rotation  # here, not at the top: 0.1-0.2 s every simulate would pay

    frames, pose = [], np.eye(4)
    for joint, angle in zip(chain.joints, q):
        before = np.array(joint.before.subs(values).evalf(), dtype=float)
        after = np.array(joint.after.subs(values).evalf(), dtype=float)
        axis = np.array(joint.axis.subs(values).evalf(), dtype=float).ravel()
        motion = np.eye(4)
        if joint.kind == "revolute":
            motion[:3, :3] = Rotation.from_rotvec(axis * angle).as_matrix()
        else:
            motion[:3, 3] = axis * angle
        pose = pose @ before @ motion
        frames.append(pose)
        pose = pose @ after
    return frames


def kinematics_problem(plant: RobotSpec, plant_values: dict, controller: RobotSpec) -> str | None:
    """Why ``controller`` cannot be the controller's model of ``plant`` (at ``plant_values``),
    or None: both must be chains with the same joints (count, names, types), the same
    gravity and the same joint frames (to KINEMATICS_TOLERANCE, at q = 0 and seeded random
    configurations)."""
    if controller.explicit is not None:
        return "an explicit-dynamics spec has no bodies; the controller spec must be a chain"
    if controller.nq != plant.nq:
        return f"has {controller.nq} joints, the plant {plant.nq}"
    for i, (mine, theirs) in enumerate(zip(controller.joints, plant.joints)):
        if (mine.name, mine.type) != (theirs.name, theirs.type):
            return (f"joint {i + 1} is {quoted(mine.name)} ({mine.type}), the plant's {quoted(theirs.name)} "
                    f"({theirs.type})")
    gravity = [np.array(sp.Matrix(s.gravity).subs(v).evalf(), dtype=float).ravel()
               for s, v in ((plant, plant_values), (controller, controller.parameter_values))]
    if np.max(np.abs(gravity[0] - gravity[1])) > KINEMATICS_TOLERANCE:
        return f"gravity is {gravity[1].tolist()}, the plant's {gravity[0].tolist()}"
    rng = np.random.default_rng(1)
    points = [np.zeros(plant.nq)] + [rng.uniform(-np.pi, np.pi, plant.nq) for _ in range(KINEMATICS_POINTS)]
    ours, theirs = chain_from_spec(plant), chain_from_spec(controller)
    for q in points:
        for i, (a, b) in enumerate(zip(_joint_frames(ours, plant_values, q),
                                       _joint_frames(theirs, controller.parameter_values, q))):
            difference = float(np.max(np.abs(a - b)))
            if difference > KINEMATICS_TOLERANCE:
                return (f"the frame of joint {i + 1} ({quoted(plant.joints[i].name)}) differs from the plant's by "
                        f"{difference:.3g} (only masses, inertias, friction and armature may differ)")
    return None
