"""Simulate, MuJoCo plant: MuJoCo's physics as the plant of the C runtime's one closed loop (``ctgen simulate --plant mujoco``).

There is one closed loop, runtime_c/closed_loop.c; this module only prepares MuJoCo's model
of the arm. ``ctgen_sim`` built against the ``mujoco`` wheel's libmujoco
(runtime_c/mujoco_plant.c, make ``MUJOCO_DIR``) loads it and uses MuJoCo as the plant, so
every option and law of the runtime works with it (CSV references, noise, task-space laws,
``--controller-spec``), and the two plants' logs compare line for line:

- ``rk4`` (default): MuJoCo is forward dynamics (``mj_forward``: qacc from qpos, qvel and
  ``qfrc_applied``), integrated by the runtime's RK4 with the controller called at every
  stage as the timing says, exactly as the generated plant is;
- ``euler``, ``implicit``, ``implicitfast``: MuJoCo steps itself (``mj_step``) under the
  torque the controller commands at each step's start, held over the step (a law's
  integral state by forward Euler), as a one-stage integrator's control callback sees it.

MuJoCo's joint-limit constraints and contacts are disabled: ctgen's plant has neither
(the summary counts the rows beyond a joint's limits instead). The model is the exported
MJCF of a chain spec (:func:`ctgen.codegen.mjcf.chain_mjcf`, which takes a parameter set of
its own: the plant's parameters enter there) or the URDF itself through MuJoCo's parser
(:func:`ctgen.codegen.mjcf.prepared_urdf`; a payload is a body added to the ``MjSpec``),
compiled here, checked joint by joint against the spec and handed to ``ctgen_sim`` as a
binary model (MJB: meshes and options included, nothing for the C side to resolve). mujoco
is an optional dependency: ``pip install 'ctgen[mujoco]'``.
"""

from __future__ import annotations

import contextlib
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ctgen.codegen import mjcf
from ctgen.common.errors import OptionError, SpecError, UsageError
from ctgen.common.text import one_line, quoted
from ctgen.dynamics.inertial_parameters import parameter_names, with_inertial_parameters
from ctgen.dynamics.regressor import BODY_FIELDS, INERTIA_ENTRIES, JOINT_FIELDS, body_inertial
from ctgen.simulate.closed_loop import (
    RunCode,
    SimulationResult,
    plant_overrides,
    prepared_run,
    run,
    simulation_spec,
)
from ctgen.simulate.options import SimulationOptions
from ctgen.spec.payload import PAYLOAD_PARAMETERS, body_index
from ctgen.spec.types import RobotSpec

#: ``--mujoco-integrator`` names and MuJoCo's (mjtIntegrator). ``rk4`` is the runtime's RK4
#: over MuJoCo's forward dynamics; the others are MuJoCo's own steps (module docstring).
INTEGRATORS = {"rk4": "mjINT_RK4", "euler": "mjINT_EULER", "implicit": "mjINT_IMPLICIT",
               "implicitfast": "mjINT_IMPLICITFAST"}


def mujoco_module():
    """The ``mujoco`` package; UsageError (one line, exit 2) when it is not installed."""
    try:
        import mujoco
    except ImportError:
        raise UsageError("MuJoCo's physics needs the mujoco package: pip install 'ctgen[mujoco]'") from None
    return mujoco


@contextlib.contextmanager
def collected_warnings(mujoco, into: list):
    """MuJoCo's warnings appended to ``into`` (one line each) instead of written to a
    MUJOCO_LOG.TXT in the working folder, MuJoCo's default; the previous handler after."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda message: into.append(one_line(message)))
    try:
        yield into
    finally:
        mujoco.set_mju_user_warning(previous)


def _parsed(mujoco, xml: str, spec: RobotSpec):
    """The ``MjSpec`` of an MJCF or URDF document; SpecError with MuJoCo's first line."""
    try:
        return mujoco.MjSpec.from_string(xml)
    except ValueError as exc:
        raise SpecError(spec.source, "", f"MuJoCo cannot read it: {one_line(str(exc).splitlines()[0])}") from None


def _compiled(mujoco, model_spec, spec: RobotSpec):
    try:
        return model_spec.compile()
    except ValueError as exc:
        raise SpecError(spec.source, "", f"MuJoCo cannot compile it: {one_line(str(exc).splitlines()[0])}") from None


class MujocoArm:
    """An arm as a compiled MuJoCo model, with its joints in the spec's order.

    Attributes
    ----------
    model : mujoco.MjModel
    qpos, dofs : numpy.ndarray of int, shape (nq,)
        The qpos and dof address of each of the spec's joints.
    geometry : str
        What the model draws: capsules (a chain spec), or what became of a URDF's meshes.
    warnings : list of str
        What MuJoCo warned about while compiling it (say, a joint whose limits are equal:
        harmless, the plant disables limits).
    """

    def __init__(self, mujoco, model, spec: RobotSpec, geometry: str, warnings: list):
        self.mujoco = mujoco
        self.model = model
        self.geometry = geometry
        self.warnings = warnings
        if model.nv != spec.nq:
            raise SpecError(spec.source, "", f"MuJoCo's model has {model.nv} degrees of freedom, ctgen's chain "
                                             f"{spec.nq}")
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j.name) for j in spec.joints]
        for joint, index in zip(spec.joints, ids):
            # -1 (a name MuJoCo could not keep) would index the last joint: another joint driven
            if index < 0 or mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, index) != joint.name:
                raise SpecError(spec.source, f"joints.{quoted(joint.name)}", "is not a joint of MuJoCo's model of "
                                                                             "the arm (a name MuJoCo cannot hold?)")
        self.qpos = np.array([model.jnt_qposadr[i] for i in ids])
        self.dofs = np.array([model.jnt_dofadr[i] for i in ids])
        self.data = mujoco.MjData(model)

    def terms(self, q, dq) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo's mass matrix (``mj_fullM``, armature included) and bias forces
        (``qfrc_bias`` = C dq + G, no friction or damping) at (q, dq), in the spec's
        joint order: (nq, nq) kg m^2 and (nq,) N m."""
        d = self.data
        d.qpos[self.qpos], d.qvel[self.dofs] = q, dq
        self.mujoco.mj_forward(self.model, d)
        full = np.zeros((self.model.nv, self.model.nv))
        self.mujoco.mj_fullM(self.model, d, full)
        return full[np.ix_(self.dofs, self.dofs)], d.qfrc_bias[self.dofs].copy()

    def forward(self, q, dq, tau) -> np.ndarray:
        """MuJoCo's forward dynamics: qacc (nq,) at (q, dq) under joint torques tau."""
        d = self.data
        d.qpos[self.qpos], d.qvel[self.dofs], d.qfrc_applied[self.dofs] = q, dq, tau
        self.mujoco.mj_forward(self.model, d)
        d.qfrc_applied[:] = 0
        return d.qacc[self.dofs].copy()

    def inverse(self, q, dq, qdd) -> np.ndarray:
        """MuJoCo's inverse dynamics (``mj_inverse``): the joint torques (nq,) that give
        qdd at (q, dq), passive forces (damping) subtracted as MuJoCo does."""
        d = self.data
        d.qpos[self.qpos], d.qvel[self.dofs], d.qacc[self.dofs] = q, dq, qdd
        self.mujoco.mj_inverse(self.model, d)
        return d.qfrc_inverse[self.dofs].copy()

    def without_friction(self) -> MujocoArm:
        """This arm with joint damping and frictionloss set to 0 (armature kept), as
        ctgen's frictionless code for comparisons of the rigid-body terms."""
        self.model.dof_damping[:] = 0
        self.model.dof_frictionloss[:] = 0
        return self


def model_spec(spec: RobotSpec, step: float, integrator: str = "rk4", parameters: dict | None = None):
    """The ``mujoco.MjSpec`` of ``spec`` and what it draws: the exported MJCF of a chain
    spec (:func:`ctgen.codegen.mjcf.chain_mjcf`), a URDF through MuJoCo's own parser
    (:func:`ctgen.codegen.mjcf.prepared_urdf`, its collision geometry kept when its meshes load);
    ``integrator`` (INTEGRATORS) at ``step`` (s), gravity in the chain's base frame,
    contacts and joint limits off.

    Parameters
    ----------
    parameters : dict of str to float, optional
        The plant's own parameter values (a chain spec; nominal by default). A URDF's
        would be edits of the returned MjSpec (masses, a payload body).
    """
    mujoco = mujoco_module()
    if spec.selection is None:
        model = _parsed(mujoco, mjcf.chain_mjcf(spec, step, parameters), spec)
        geometry = "capsules"
    else:
        values = {**dict(spec.parameters), **(parameters or {})}
        unknown = sorted(set(values) - set(PAYLOAD_PARAMETERS) - set(parameter_names(spec)))
        if unknown:  # a URDF's only named parameters are its payload's and its inertial ones
            raise OptionError("plant.params", f"{spec.name} has no parameter {unknown[0]!r}")
        model, geometry = _parsed(mujoco, mjcf.prepared_urdf(spec, keep_collision=True), spec), "collision geometry"
        try:
            model.compile()
        except ValueError as exc:
            model = _parsed(mujoco, mjcf.prepared_urdf(spec, keep_collision=False), spec)
            geometry = f"no meshes ({one_line(str(exc).splitlines()[0])})"
        _set_inertial_parameters(model, spec, values)
        _add_payload(model, spec, values)
        model.option.gravity = _gravity_in_base(mujoco, _compiled(mujoco, model, spec), spec)
    model.option.timestep = step
    model.option.integrator = getattr(mujoco.mjtIntegrator, INTEGRATORS[integrator])
    model.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
    return model, geometry


def _tensor(ixx: float, iyy: float, izz: float, ixy: float, ixz: float, iyz: float) -> np.ndarray:
    """MuJoCo's ``fullinertia`` order as a symmetric (3, 3) tensor."""
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def _fullinertia(tensor: np.ndarray) -> list:
    """A tensor as MuJoCo's ``fullinertia`` (ixx, iyy, izz, ixy, ixz, iyz), floored as
    ctgen.codegen.mjcf floors a link's: MuJoCo refuses a principal moment below mjMINVAL
    (a point payload, a thin rod)."""
    floored = mjcf.floored_inertia(tensor)
    return [floored[0, 0], floored[1, 1], floored[2, 2], floored[0, 1], floored[0, 2], floored[1, 2]]


def _standard(mass: float, com, inertia: np.ndarray) -> np.ndarray:
    """The ten standard parameters (BODY_FIELDS) of a body's mass, centre and inertia about it."""
    com = np.asarray(com, float)
    origin = inertia + mass * (com @ com * np.eye(3) - np.outer(com, com))
    return np.array([mass, *(mass * com), *(origin[r, c] for r, c in INERTIA_ENTRIES)])


def _set_inertial_parameters(model, spec: RobotSpec, values: dict) -> None:
    """A URDF arm's inertial parameters theta (ctgen.dynamics.inertial_parameters) in
    ``values`` as edits of the MjSpec. ctgen's body i is the URDF link its joint moves with
    the fixed links below it merged in; MuJoCo keeps those as bodies of their own
    (``fusestatic`` off), so the link's MuJoCo body is given the difference theta - theta_0,
    in the joint frame, which is that body's frame. Friction and armature are the joint's
    damping, frictionloss and armature."""
    names = parameter_names(spec)
    if not set(values) & set(names):
        return
    nominal = dict(with_inertial_parameters(spec).parameters)
    theta = np.array([float(values.get(k, nominal[k])) for k in names])
    delta = theta - np.array([nominal[k] for k in names])
    width, n = len(BODY_FIELDS), spec.nq
    for i, joint in enumerate(spec.joints):
        change = delta[width * i:width * (i + 1)]
        if change.any():
            body = model.body(joint.link)
            own = _standard(body.mass, body.ipos, _tensor(*body.fullinertia))
            mass, com, inertia = body_inertial(own + change, 0)
            body.mass, body.ipos, body.explicitinertial, body.fullinertia = mass, com, True, _fullinertia(inertia)
        start = width * n + len(JOINT_FIELDS) * i
        viscous, coulomb, armature = theta[start:start + len(JOINT_FIELDS)]
        if delta[start:start + len(JOINT_FIELDS)].any():
            dof = model.joint(joint.name)
            dof.damping = [viscous, *dof.damping[1:]]
            dof.frictionloss, dof.armature = coulomb, armature


def _add_payload(model, spec: RobotSpec, values: dict) -> None:
    """The payload of a URDF arm (``payload_mass``, ... in ``values``) as a body welded to
    the body it is attached to: MuJoCo's body of a URDF link has the frame of the joint
    that moves it, the frame the payload's centre and inertia are given in
    (ctgen.spec.payload). A massless payload adds nothing (MuJoCo refuses massless bodies)."""
    if values.get("payload_mass", 0.0) == 0.0:
        return
    number = dict(zip(PAYLOAD_PARAMETERS, (float(values.get(k, 0.0)) for k in PAYLOAD_PARAMETERS)))
    link = spec.payload.link if spec.payload is not None else None
    joint = spec.joints[body_index(spec, link)]
    body = model.body(joint.link)
    tensor = _tensor(*(number[f"payload_{k}"] for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")))
    # unnamed: a name could be one of the URDF's links (MuJoCo refuses repeated names)
    body.add_body(pos=[number["payload_cx"], number["payload_cy"], number["payload_cz"]],
                  mass=number["payload_mass"], ipos=[0.0, 0.0, 0.0], explicitinertial=True,
                  fullinertia=_fullinertia(tensor))


def mujoco_arm(spec: RobotSpec, step: float, integrator: str = "rk4", parameters: dict | None = None) -> MujocoArm:
    """The compiled MuJoCo model of ``spec`` (:func:`model_spec`)."""
    mujoco = mujoco_module()
    with collected_warnings(mujoco, []) as warnings:
        model, geometry = model_spec(spec, step, integrator, parameters)
        compiled = _compiled(mujoco, model, spec)
    return MujocoArm(mujoco, compiled, spec, geometry, sorted(set(warnings)))


def exported_mjcf(spec: RobotSpec, step: float) -> tuple[str, list]:
    """MJCF of the arm MuJoCo makes of ``spec`` (for a URDF: MuJoCo's own writing of the
    prepared copy, ``ctgen export --mjcf``), with the plant's options, and MuJoCo's
    warnings about it."""
    mujoco = mujoco_module()
    with collected_warnings(mujoco, []) as warnings:
        model, _ = model_spec(spec, step)
        _compiled(mujoco, model, spec)
        return model.to_xml(), sorted(set(warnings))


def _gravity_in_base(mujoco, model, spec: RobotSpec) -> np.ndarray:
    """ctgen's gravity (m/s^2) is given in the chain's base link; MuJoCo's world is the
    URDF's root: rotated there (the identity unless ``--base`` names a rotated link)."""
    base = spec.selection.base
    gravity = np.array([float(g) for g in spec.gravity])
    if base is None:
        return gravity
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, base)
    return data.xmat[body].reshape(3, 3) @ gravity


def plant_label(integrator: str) -> str:
    """How the summary names the plant: ``MuJoCo 4.0.1 rk4``."""
    return f"MuJoCo {mujoco_module().__version__} {integrator}"


def build_variables(mujoco) -> dict:
    """The make variables of a ``ctgen_sim`` with MuJoCo as a plant: the wheel's folder
    and its library's file name (which carries the version, so a new wheel is a new build)."""
    folder = Path(mujoco.__file__).parent
    libraries = sorted(folder.glob("libmujoco.so.*"))
    if not libraries:
        raise UsageError(f"MuJoCo as the plant: the mujoco package in {folder} has no libmujoco.so.* to link against")
    return {"MUJOCO_DIR": str(folder), "MUJOCO_LIB": libraries[0].name}


def plant_arm(spec: RobotSpec, options: SimulationOptions, integrator: str = "rk4") -> MujocoArm:
    """MuJoCo's model of the plant of a run of ``spec`` with (checked) ``options``: the
    spec with the plant's payload and parameters, at the run's step with ``integrator``;
    its joints checked to be the chain's, in order, as ctgen_sim reads them."""
    plant = simulation_spec(spec, options)
    arm = mujoco_arm(plant, options.timing.step, integrator, {**dict(plant.parameters), **plant_overrides(spec, options)})
    if not (np.array_equal(arm.qpos, np.arange(spec.nq)) and np.array_equal(arm.dofs, np.arange(spec.nq))):
        raise SpecError(spec.source, "", "MuJoCo orders the arm's joints otherwise than the chain "
                                         f"(qpos {arm.qpos.tolist()}); the plant cannot map them")
    return arm


@dataclass(frozen=True)
class PlantRun:
    """A run with MuJoCo as the plant, ready for ctgen_sim (while :func:`prepared` lasts,
    which keeps the saved model).

    Attributes
    ----------
    options : SimulationOptions
        Checked (:func:`ctgen.simulate.closed_loop.prepared_run`).
    arm : MujocoArm
        The plant's model, as saved for ctgen_sim.
    """

    robot: str
    nq: int
    options: SimulationOptions
    table: str | None
    code: RunCode
    arm: MujocoArm
    arguments: tuple
    variables: dict

    def run(self, options: SimulationOptions | None = None) -> SimulationResult:
        """The logged run of ``options`` (by default the prepared ones: same plant, same code)."""
        return run(self.code.folder, self.robot, self.nq, options or self.options, self.arguments, self.table,
                   self.variables)


@contextlib.contextmanager
def prepared(spec: RobotSpec, options: SimulationOptions, integrator: str = "rk4"):
    """The :class:`PlantRun` of ``spec`` and ``options``: the options checked and the code
    generated as for the runtime's plant, MuJoCo's model of the plant saved as MJB in a
    temporary folder (removed after), the controller's p and the build's make variables.

    Raises
    ------
    SpecError
        For an explicit-dynamics spec (no bodies), before any work.
    """
    mujoco = mujoco_module()
    if spec.explicit is not None:
        raise SpecError(spec.source, "", "MuJoCo as the plant needs a chain: an explicit-dynamics spec has no bodies "
                                         "for MuJoCo to simulate")
    options, table, code = prepared_run(spec, options)
    arm = plant_arm(spec, options, integrator)
    variables = build_variables(mujoco)
    with tempfile.TemporaryDirectory(prefix="ctgen-mujoco-") as folder:
        model = Path(folder) / "plant.mjb"
        mujoco.mj_saveModel(arm.model, str(model), None)
        # the plant's parameters are in the model; the controller's p goes to the law
        arguments = ("--mujoco-model", str(model), *code.controller_arguments())
        yield PlantRun(spec.name, spec.nq, options, table, code, arm, arguments, variables)


def simulate(spec: RobotSpec, options: SimulationOptions, integrator: str = "rk4") -> SimulationResult:
    """The C runtime's closed loop of ``options`` with MuJoCo as the plant; the logged run,
    with the runtime's columns and numbers (ctgen.simulate.closed_loop.run).

    Parameters
    ----------
    spec : RobotSpec
        A chain spec or a URDF (not explicit dynamics: SpecError).
    options : SimulationOptions
        As for the C runtime. The plant's parameters (``plant_params``, ``plant_payload``)
        are built into MuJoCo's model; the controller's (``ctrl_params``,
        ``controller_spec``) go to the generated law as in the runtime.
    integrator : str
        A key of INTEGRATORS; ``rk4`` is the runtime's integrator.
    """
    with prepared(spec, options, integrator) as plant:
        return plant.run()
