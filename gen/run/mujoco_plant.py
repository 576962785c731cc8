"""Run, MuJoCo plant: the generated controller against MuJoCo's physics (``ctgen simulate --plant mujoco``).

The closed loop of the C runtime (runtime_c/closed_loop.c), step for step, with MuJoCo as
the plant: the generated control law, compiled from the same C that goes to firmware and
called through the build cache (:class:`ctgen.run.build.BoundCall`), is evaluated on
MuJoCo's state, its torque minus the disturbance applied as ``qfrc_applied``, and MuJoCo's
own integrator (RK4 with the run's step by default) advances the arm. The controller is
MuJoCo's control callback (``mjcb_control``), which MuJoCo calls at every stage of an RK4
step with the stage's time and state, so each timing means what it means in the runtime:

- ``book``: the reference of the step's start, the law at every stage's state;
- ``continuous``: the reference and the law at every stage's time and state;
- ``sampled``: the torque latched at each sample, held through the stages (only the
  disturbance follows the stage time).

A law's integral state z, which the runtime integrates in the same RK4 step as q and dq,
is integrated here by the same RK4 tableau from the stage values of dz (forward Euler with
MuJoCo's one-stage integrators; at samples, as the firmware does, in sampled timing).

MuJoCo's joint-limit constraints and contacts are disabled: ctgen's plant has neither
(the summary counts the rows beyond a joint's limits instead). The model is the exported
MJCF of a chain spec (:func:`ctgen.codegen.mjcf.chain_mjcf`, which takes a parameter set of
its own: the plant's parameters enter there) or the URDF itself through MuJoCo's parser
(:func:`ctgen.codegen.mjcf.prepared_urdf`; a payload would be a body added to the
``MjSpec``). mujoco is an optional dependency: ``pip install 'ctgen[mujoco]'``.

MuJoCo's callbacks are global to the process: one MuJoCo closed loop runs at a time (the
previous callback is put back after each run).
"""

from __future__ import annotations

import contextlib
import math

import numpy as np

from ctgen.codegen import mjcf
from ctgen.codegen.laws import law as law_record
from ctgen.common.errors import BuildError, SimulationError, SpecError, UsageError
from ctgen.common.text import one_line
from ctgen.run import build
from ctgen.run.simulate import (
    SimulationOptions,
    SimulationResult,
    checked_options,
    run_code,
)
from ctgen.spec.payload import PAYLOAD_PARAMETERS, body_index
from ctgen.spec.types import RobotSpec

#: ``--mujoco-integrator`` names and MuJoCo's (mjtIntegrator). Only RK4 is the runtime's.
INTEGRATORS = {"rk4": "mjINT_RK4", "euler": "mjINT_EULER", "implicit": "mjINT_IMPLICIT",
               "implicitfast": "mjINT_IMPLICITFAST"}
#: Where each RK4 stage sits: the fraction of h that the stage state is advanced by along
#: the previous stage's derivative (classical RK4, runtime_c/rk4.c and MuJoCo's tableau).
RK4_ADVANCE = (0.0, 0.5, 0.5, 1.0)
#: ctgen_sim's tolerance on "the sample period is an integer multiple of the step"
#: (runtime_c/ctgen_runtime.h CTGEN_SAMPLE_RATIO_RTOL, or 16 ulps when larger).
SAMPLE_RATIO_RTOL = max(1e-9, 16 * np.finfo(float).eps)


def mujoco_module():
    """The ``mujoco`` package; UsageError (one line, exit 2) when it is not installed."""
    try:
        import mujoco
    except ImportError:
        raise UsageError("--plant mujoco needs the mujoco package: pip install 'ctgen[mujoco]'") from None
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
        unknown = sorted(set(values) - set(PAYLOAD_PARAMETERS))
        if unknown:  # a URDF's only named parameters are its payload's
            raise UsageError(f"--plant-param: {spec.name} has no parameter {unknown[0]!r}")
        model, geometry = _parsed(mujoco, mjcf.prepared_urdf(spec, keep_collision=True), spec), "collision geometry"
        try:
            model.compile()
        except ValueError as exc:
            model = _parsed(mujoco, mjcf.prepared_urdf(spec, keep_collision=False), spec)
            geometry = f"no meshes ({one_line(str(exc).splitlines()[0])})"
        _add_payload(model, spec, values)
        model.option.gravity = _gravity_in_base(mujoco, _compiled(mujoco, model, spec), spec)
    model.option.timestep = step
    model.option.integrator = getattr(mujoco.mjtIntegrator, INTEGRATORS[integrator])
    model.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
    return model, geometry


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
    ixx, iyy, izz, ixy, ixz, iyz = (number[f"payload_{k}"] for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"))
    # MuJoCo refuses a principal moment below mjMINVAL (a point payload, a thin rod): the
    # floor ctgen.codegen.mjcf gives a link
    tensor = mjcf.floored_inertia(np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))
    # unnamed: a name could be one of the URDF's links (MuJoCo refuses repeated names)
    body.add_body(pos=[number["payload_cx"], number["payload_cy"], number["payload_cz"]],
                  mass=number["payload_mass"], ipos=[0.0, 0.0, 0.0], explicitinertial=True,
                  fullinertia=[tensor[0, 0], tensor[1, 1], tensor[2, 2], tensor[0, 1], tensor[0, 2], tensor[1, 2]])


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


def _vector(values, n: int) -> np.ndarray:
    values = [float(v) for v in values]
    return np.array(values * n if len(values) == 1 else values)


class Trajectory:
    """The runtime's reference trajectories (runtime_c/trajectory.c), the same formulas
    in the same order of operations: qr(t), dqr(t), ddqr(t), each (nq,)."""

    def __init__(self, options: SimulationOptions, nq: int):
        self.kind = options.trajectory
        if self.kind == "sine":
            self.amp, self.offset = _vector(options.amplitude, nq), _vector(options.offset, nq)
            self.phase = (_vector(options.phase, nq) if options.phase is not None
                          else np.array([i * math.pi / 2 for i in range(nq)]))
            self.omega = 2 * math.pi / options.period
        else:
            self.start, self.end = _vector(options.q_start, nq), _vector(options.q_end, nq)
            self.move_time = options.move_time

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self.kind == "sine":
            angle = self.omega * t + self.phase
            s, c = np.sin(angle), np.cos(angle)
            return self.offset + self.amp * s, self.amp * self.omega * c, -self.amp * self.omega * self.omega * s
        T = self.move_time
        s = ds = dds = 0.0
        if t >= T:
            s = 1.0
        elif t > 0:
            u = t / T
            u2 = u * u
            s = u2 * u * (10 + u * (-15 + 6 * u))
            ds = u2 * (30 + u * (-60 + 30 * u))
            dds = u * (60 + u * (-180 + 120 * u))
        delta = self.end - self.start
        return self.start + delta * s, delta * ds / T, delta * dds / (T * T)


class Controller:
    """One generated control law bound to its gains (and p): the torque, saturated, and
    dz at a state and reference, as runtime_c/robot_binding.c and controller_step.c call it."""

    def __init__(self, call: build.BoundCall, name: str, options: SimulationOptions, nq: int, p: list | None):
        record = law_record(name)
        self.call = call
        ports = iter(call.inputs)
        self.q, self.dq, self.qr, self.dqr = (next(ports) for _ in range(4))
        self.ddqr = next(ports) if record.reference_acceleration else None
        self.z = next(ports) if record.integral else None
        next(ports)[:] = _vector(options.kp, nq)
        next(ports)[:] = _vector(options.kv, nq)
        if record.integral:
            next(ports)[:] = _vector(options.ki, nq)
        if p is not None:
            next(ports)[:] = p
        self.integral = record.integral
        self.tau_max = _vector(options.tau_max, nq) if options.tau_max is not None else None

    def __call__(self, q, dq, z, reference) -> tuple[np.ndarray, np.ndarray | None]:
        self.q[:], self.dq[:] = q, dq
        self.qr[:], self.dqr[:] = reference[0], reference[1]
        if self.ddqr is not None:
            self.ddqr[:] = reference[2]
        if self.integral:
            self.z[:] = z
        self.call()
        tau = self.call.outputs[0].copy()
        if self.tau_max is not None:
            tau = np.where(tau > self.tau_max, self.tau_max, np.where(tau < -self.tau_max, -self.tau_max, tau))
        return tau, (self.call.outputs[1].copy() if self.integral else None)


def step_counts(options: SimulationOptions) -> tuple[int, int]:
    """Steps of the run and steps per controller sample, as ctgen_sim counts them
    (round, not floor: 0.3 / 0.1 is 2.9999999999999996); UsageError as ctgen_sim's."""
    steps = math.floor(options.duration / options.step + 0.5)
    period = options.sample_period if options.timing == "sampled" and options.sample_period else options.step
    ratio = math.floor(period / options.step + 0.5)
    if ratio < 1 or abs(period - ratio * options.step) > SAMPLE_RATIO_RTOL * period:
        raise UsageError(f"--sample-period: {period:.17g} s is not a positive integer multiple of the step "
                         f"{options.step:.17g} s")
    return steps, ratio


class ClosedLoop:
    """One closed-loop run with MuJoCo as the plant (module docstring for the timings)."""

    def __init__(self, arm: MujocoArm, controller: Controller, options: SimulationOptions, nq: int):
        self.arm, self.controller, self.options, self.nq = arm, controller, options, nq
        self.trajectory = Trajectory(options, nq)
        self.h = options.step
        self.rk4 = arm.model.opt.integrator == arm.mujoco.mjtIntegrator.mjINT_RK4
        self.stages = 4 if self.rk4 else 1
        self.dist_const = _vector(options.disturbance, nq)
        self.dist_amp = _vector(options.disturbance_amp, nq) if options.disturbance_amp is not None else np.zeros(nq)
        self.dist_period = options.disturbance_period or 0.0
        mujoco = arm.mujoco
        self.bad = [int(w) for w in (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                                     mujoco.mjtWarning.mjWARN_BADQACC)]
        self._reset()

    def _reset(self) -> None:
        """The controller's state at t = 0: no integral, nothing held, no failure."""
        self.z = np.zeros(self.nq)
        self.zdot = [np.zeros(self.nq) for _ in range(self.stages)]
        self.held_reference = None
        self.held_tau = np.zeros(self.nq)
        self.stage = 0
        self.failure = None

    def disturbance(self, t: float) -> np.ndarray:
        """tau_d(t) (runtime_c/closed_loop.c disturbed_torque)."""
        if self.dist_period == 0:
            return self.dist_const
        return self.dist_const + self.dist_amp * math.sin(2 * math.pi * t / self.dist_period)

    def control(self, model, data) -> None:
        """mjcb_control: the torque at one integrator stage, into qfrc_applied."""
        try:
            stage = self.stage
            self.stage += 1
            t = data.time
            if self.options.timing == "sampled":
                tau = self.held_tau
            else:
                q, dq = data.qpos[self.arm.qpos], data.qvel[self.arm.dofs]
                reference = self.held_reference if self.options.timing == "book" else self.trajectory(t)
                z = self.z
                if self.controller.integral and stage > 0:
                    z = self.z + (RK4_ADVANCE[stage] * self.h) * self.zdot[stage - 1]
                tau, dz = self.controller(q, dq, z, reference)
                if dz is not None:
                    self.zdot[stage] = dz
            data.qfrc_applied[self.arm.dofs] = tau - self.disturbance(t)
        except Exception as exc:  # noqa: BLE001 (raised again after mj_step, which cannot pass it on)
            self.failure = exc
            data.qfrc_applied[:] = math.nan

    def _advance_integral(self) -> None:
        """z over the step: RK4 of the stage values of dz, or forward Euler."""
        if not self.controller.integral or self.options.timing == "sampled":
            return
        if self.rk4:
            k1, k2, k3, k4 = self.zdot
            self.z = self.z + (self.h / 6) * (k1 + 2 * (k2 + k3) + k4)
        else:
            self.z = self.z + self.h * self.zdot[0]

    def _initial_state(self, data) -> None:
        """q0, dq0 as ctgen_sim sets them: on the reference, at rest at 0, or as given."""
        options, arm = self.options, self.arm
        q0, dq0 = self.trajectory(0.0)[:2]
        if options.start == "zero":
            q0, dq0 = np.zeros(self.nq), np.zeros(self.nq)
        q0 = _vector(options.q0, self.nq) if options.q0 is not None else q0
        dq0 = _vector(options.dq0, self.nq) if options.dq0 is not None else dq0
        data.qpos[arm.qpos], data.qvel[arm.dofs] = q0, dq0

    def _begin_step(self, k: int, steps: int, per_sample: int, data, rows: list) -> None:
        """What is due at t_k before the step (closed_loop.c begin_step): the reference
        and its hold, a controller sample, the log row with the torque applied from t_k."""
        t = k * self.h  # from the step index, as the runtime's, so it does not drift
        q, dq = data.qpos[self.arm.qpos].copy(), data.qvel[self.arm.dofs].copy()
        reference = self.held_reference = self.trajectory(t)
        sampled = self.options.timing == "sampled"
        if sampled and k % per_sample == 0:
            self.held_tau, dz = self.controller(q, dq, self.z, reference)
            if dz is not None and k < steps:  # no interval follows the last instant
                self.z = self.z + (per_sample * self.h) * dz
        if k % self.options.log_every == 0:
            tau = self.held_tau if sampled else self.controller(q, dq, self.z, reference)[0]
            rows.append(np.concatenate([[t], q, dq, reference[0], reference[0] - q, tau]))

    def _step(self, k: int, steps: int, data) -> None:
        """One mj_step from t_k, the controller called at each stage; then z."""
        mujoco = self.arm.mujoco
        data.time, self.stage = k * self.h, 0
        mujoco.mj_step(self.arm.model, data)
        if self.failure is not None:
            raise self.failure
        # MuJoCo resets the state after a bad acceleration (and evaluates it once more):
        # its warning counters tell
        if (not (np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all())
                or any(data.warning[w].number for w in self.bad)):
            raise SimulationError(f"simulation diverged: the state became non-finite in the step from "
                                  f"t = {k * self.h:.17g} s (step {k + 1} of {steps})")
        if self.stage != self.stages:
            raise BuildError(f"MuJoCo {mujoco.__version__} called the controller {self.stage} times in a step, "
                             f"not {self.stages}: its integrator is not the one this loop is written for")
        self._advance_integral()

    def run(self) -> SimulationResult:
        """The whole run; the logged rows with the runtime's columns."""
        mujoco = self.arm.mujoco
        steps, per_sample = step_counts(self.options)
        self._reset()
        data = mujoco.MjData(self.arm.model)
        self._initial_state(data)
        rows = []
        previous = mujoco.get_mjcb_control()
        mujoco.set_mjcb_control(self.control)
        # divergence shows in data.warning; the messages would go to a MUJOCO_LOG.TXT
        with collected_warnings(mujoco, []):
            try:
                for k in range(steps + 1):
                    self._begin_step(k, steps, per_sample, data, rows)
                    if k < steps:
                        self._step(k, steps, data)
            finally:
                mujoco.set_mjcb_control(previous)
        return _result(np.array(rows), self.nq)


def _result(data: np.ndarray, nq: int) -> SimulationResult:
    """The logged run with the runtime's columns and number format (runtime_c/csv.c)."""
    columns = ("t",) + tuple(f"{g}{i}" for g in ("q", "dq", "qr", "e", "tau") for i in range(1, nq + 1))
    lines = [",".join(columns)] + [",".join(format(v, ".17g") for v in row) for row in data]
    return SimulationResult(columns, data, "\n".join(lines) + "\n")


def plant_label(integrator: str) -> str:
    """How the summary names the plant: ``MuJoCo 4.0.1 rk4``."""
    return f"MuJoCo {mujoco_module().__version__} {integrator}"


def closed_loop(spec: RobotSpec, options: SimulationOptions, integrator: str = "rk4") -> ClosedLoop:
    """The closed loop of ``options`` with MuJoCo as the plant, built (model compiled,
    controller loaded from the build cache) and ready to :meth:`ClosedLoop.run` (again).

    Parameters
    ----------
    spec : RobotSpec
        A chain spec or a URDF (not explicit dynamics: SpecError).
    options : SimulationOptions
        As for the C runtime; ``ctrl_params`` give the controller a model of its own.
    integrator : str
        A key of INTEGRATORS; ``rk4`` is the runtime's integrator.
    """
    for name, given in (("--trajectory csv", options.trajectory == "csv"),
                        (f"--controller {options.controller}", options.task),
                        ("--noise-q/--noise-dq/--noise-tau", options.noise_q or options.noise_dq or options.noise_tau),
                        ("--controller-spec", options.controller_spec is not None)):
        if given:
            raise UsageError(f"{name}: not available with --plant mujoco (the C runtime's plant has it)")
    options, _ = checked_options(spec, options)
    step_counts(options)
    code = run_code(spec, options)
    names = [k for k, _ in code.spec.parameters]
    plant = dict(zip(names, code.plant_p)) if code.plant_p is not None else None
    arm = mujoco_arm(code.spec, options.step, integrator, plant)
    function = build.load_library(code.folder, spec.name, [options.controller])[options.controller]
    controller = Controller(function.bound(), options.controller, options, spec.nq,
                            list(code.ctrl_p) if code.ctrl_p is not None else None)
    return ClosedLoop(arm, controller, options, spec.nq)


def simulate(spec: RobotSpec, options: SimulationOptions, integrator: str = "rk4") -> SimulationResult:
    """The logged run of :func:`closed_loop`, with the columns and numbers of the C
    runtime's (ctgen.run.simulate.run)."""
    return closed_loop(spec, options, integrator).run()
