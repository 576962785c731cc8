"""Simulate, closed loop: the closed loop in the C runtime (``ctgen simulate``, ``ctgen demo``).

Python only chooses options, builds ``runtime_c/`` with the generated robot and reads the
CSV the C program writes; all integration happens in C.
"""

from __future__ import annotations

import math
import subprocess
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ctgen.build import host
from ctgen.build.cache import cached_generation
from ctgen.codegen.laws import CONTROL_LAWS, DEFAULT_LAW
from ctgen.codegen.pipeline import GenerationOptions
from ctgen.common.errors import BuildError, SimulationError, SpecError, UsageError
from ctgen.common.files import staged_all
from ctgen.common.run_log import SimulationResult, parse_csv
from ctgen.common.text import quoted
from ctgen.dynamics.model_error import scale_names
from ctgen.simulate import controller_model, posture, reference_csv
from ctgen.simulate.example import example_3_4_1
from ctgen.spec.payload import PAYLOAD_PARAMETERS, Payload, attach, zero_payload
from ctgen.spec.types import RobotSpec, bodies_problem

#: ctgen_sim's exit status when the state became non-finite (runtime_c/sim_main.c).
EXIT_DIVERGED = 3

#: Tracking errors are summarised after this many closed-loop time constants
#: 1/(zeta wn): for the book's gains (wn = 10, zeta = 1) that is t >= 1 s, when an
#: initial error has decayed by e^-10 (times the (1 + wn t) factor of a double pole).
TRANSIENT_TIME_CONSTANTS = 10.0

#: Largest magnitude of any option value (gains, angles, torques): far beyond any arm's,
#: and small enough that products of a few of them stay far from overflow.
MAX_MAGNITUDE = 1e12
#: The logged run is read back into memory for the summary: a larger one needs --large-output.
MAX_LOG_MB = 500.0

TIMINGS = ("book", "continuous", "sampled")
TRAJECTORIES = ("sine", "quintic", "csv")
#: Largest seed of the noise generator (ctgen_sim reads an unsigned 64-bit integer).
MAX_SEED = 2**64 - 1
#: The laws ``--controller`` takes: the catalog's (ctgen.codegen.laws).
CONTROLLERS = tuple(law.name for law in CONTROL_LAWS)
#: Laws with an integral state, which read ki.
INTEGRAL_CONTROLLERS = tuple(law.name for law in CONTROL_LAWS if law.integral)
#: Laws that track a Cartesian reference of the tip (``--task-trajectory``).
TASK_CONTROLLERS = tuple(law.name for law in CONTROL_LAWS if law.space == "task")
#: The Cartesian references of runtime_c/task_trajectory.h.
TASK_TRAJECTORIES = ("line", "circle", "pose")


def _example(name: str):
    """A default from Example 3.4-1 (ctgen.simulate.example), as a dataclass field factory."""
    return field(default_factory=lambda: getattr(example_3_4_1(), name))


def _example_vector(name: str):
    return field(default_factory=lambda: [getattr(example_3_4_1(), name)])


@dataclass
class SimulationOptions:
    """Everything that defines one closed-loop run; vectors have one entry per joint.

    Defaults are the textbook's Example 3.4-1 (ctgen.simulate.example). Gains are in the
    units of the law (ctgen.codegen.laws); torques in N m, times in s, angles in rad.
    """

    controller: str = DEFAULT_LAW
    kp: list = _example_vector("kp")
    kv: list = _example_vector("kv")
    ki: list = _example_vector("ki")  # ct_pid, pid_joint only
    tau_max: list | None = None  # torque saturation limits (N m); None: unlimited
    disturbance: list = field(default_factory=lambda: [0.0])  # constant tau_d (N m)
    disturbance_amp: list | None = None  # sinusoidal tau_d amplitude (N m) ...
    disturbance_period: float | None = None  # ... and period (s)
    trajectory: str = "sine"
    amplitude: list = _example_vector("amp")
    period: float = _example("period")
    phase: list | None = None  # default (i - 1) pi / 2: sin for joint 1, cos for joint 2
    offset: list = _example_vector("offset")
    q_start: list = _example_vector("q_start")
    q_end: list = _example_vector("q_end")
    move_time: float = _example("move_time")
    duration: float | None = _example("t_end")  # None: a CSV trajectory's last t
    step: float = _example("step")
    timing: str = "book"
    sample_period: float | None = None
    start: str = "trajectory"  # or "zero", or explicit q0/dq0
    q0: list | None = None
    dq0: list | None = None
    log_every: int = 1
    #: The controller's own model, by parameter name: spec parameters (a second parameter
    #: set) and the model-error scales of ctgen.dynamics.model_error (mc_ij on entries of
    #: M_C, nc_i on rows of N_C); the plant keeps the nominal values. Empty: the plant's model.
    ctrl_params: dict = field(default_factory=dict)
    #: The simulated plant's own values of spec parameters (payload ones included), by name;
    #: the controller keeps the spec's. Empty: the spec's values.
    plant_params: dict = field(default_factory=dict)
    #: The plant's payload (its numbers; the body is the spec's payload's, else the last):
    #: the plant-side values of payload_mass, payload_cx, ...; plant_params override them.
    #: A spec without a payload is given one of nominal zero, which the controller keeps.
    plant_payload: Payload | None = None
    #: ``trajectory = "csv"``: the file of samples t, qr<i>, dqr<i>, ddqr<i>
    #: (ctgen.simulate.reference_csv), interpolated by quintic Hermite, held after the end.
    trajectory_file: str | None = None
    #: Standard deviations of Gaussian noise added to the logged q (rad), dq (rad/s) and
    #: tau (N m): one value or one per joint; None is none. Seeded by ``seed``.
    noise_q: list | None = None
    noise_dq: list | None = None
    noise_tau: list | None = None
    seed: int = 1
    #: The controller sees the noisy q and dq (else the loop runs on the true state and
    #: only the log is noisy).
    noisy_feedback: bool = False
    #: The controller's model is this second spec's (the same joints and kinematics; its
    #: own masses, inertias, friction and armature: ctgen.simulate.controller_model), the plant
    #: the simulated spec's. None: the simulated spec's (with ctrl_params).
    controller_spec: RobotSpec | None = None
    #: Allow a logged run larger than MAX_LOG_MB.
    large_output: bool = False
    #: Task-space runs (``controller`` in TASK_CONTROLLERS): the Cartesian reference of the
    #: tip from fk(q_rest) (runtime_c/task_trajectory.h), its parameters (m, rad, s), the
    #: null-space posture gains (1/s^2, 1/s) and the damping lambda of J#. kp and kv are
    #: then the six task gains (x, y, z, rx, ry, rz), one value or six.
    task_trajectory: str | None = None
    q_rest: list | None = None
    task_delta: list | None = None
    task_rotate: list | None = None
    radius: float | None = None
    circle_period: float | None = None
    normal: list | None = None
    kp_null: list | None = None
    kv_null: list | None = None
    damping: float | None = None

    @property
    def task(self) -> bool:
        """Whether the controller is a task-space law."""
        return self.controller in TASK_CONTROLLERS

    def check(self, nq: int) -> None:
        """UsageError, naming the option, for a value no closed loop of ``nq`` joints can
        run with (MAX_MAGNITUDE, MAX_LOG_MB, stable gains; ctgen_sim checks the rest)."""
        def each(name: str, values) -> list:
            values = [float(v) for v in values]
            if len(values) not in (1, nq):
                raise UsageError(f"--{name}: expected 1 or {nq} values, got {len(values)}")
            if not all(math.isfinite(v) and abs(v) <= MAX_MAGNITUDE for v in values):
                raise UsageError(f"--{name}: every value must be finite and at most {MAX_MAGNITUDE:g} in magnitude")
            return values * (nq if len(values) == 1 else 1)

        gains = 6 if self.task else nq

        def each_gain(name: str, values) -> list:
            if not self.task:
                return each(name, values)
            values = [float(v) for v in values]
            if len(values) not in (1, gains):
                raise UsageError(f"--{name}: expected 1 value or 6 task gains (x, y, z, rx, ry, rz), got {len(values)}")
            for v in values:
                each(name, [v])  # finite and in range
            return values * gains if len(values) == 1 else values

        kp, kv = each_gain("kp", self.kp), each_gain("kv", self.kv)
        self.check_task(nq, each)
        if min(kp) <= 0 or min(kv) <= 0:
            raise UsageError("--kp and --kv must be > 0: the error dynamics e'' + kv e' + kp e = 0 "
                             "are stable only for positive gains")
        law = next(law for law in CONTROL_LAWS if law.name == self.controller)
        if law.integral:
            ki = each("ki", self.ki)
            if min(ki) <= 0:
                raise UsageError(f"--ki must be > 0 for {law.name}")
            if law.name == "ct_pid" and any(i >= p * v for i, p, v in zip(ki, kp, kv)):
                raise UsageError("--ki: ct_pid is stable only for 0 < ki < kp kv (Routh-Hurwitz on "
                                 "e''' + kv e'' + kp e' + ki e = 0)")
        for name in ("disturbance", "amplitude", "offset", "q_start", "q_end"):
            each(name.replace("_", "-"), getattr(self, name))
        for name in ("tau_max", "disturbance_amp", "phase", "q0", "dq0"):
            if getattr(self, name) is not None:
                each(name.replace("_", "-"), getattr(self, name))
        for name in ("noise_q", "noise_dq", "noise_tau"):
            if getattr(self, name) is not None and min(each(name.replace("_", "-"), getattr(self, name))) < 0:
                raise UsageError(f"--{name.replace('_', '-')}: a standard deviation must be >= 0")
        if not (isinstance(self.seed, int) and 0 <= self.seed <= MAX_SEED):
            raise UsageError(f"--seed: must be an integer in [0, 2^64), got {self.seed!r}")
        if (self.trajectory == "csv") != (self.trajectory_file is not None):
            raise UsageError("--trajectory csv and --trajectory-file F go together")
        if self.step > self.duration:
            raise UsageError(f"--step {self.step:g} s is longer than --duration {self.duration:g} s")
        megabytes = self.log_bytes(nq) / 1e6
        if megabytes > MAX_LOG_MB and not self.large_output:
            raise UsageError(f"the logged run would be about {megabytes:.0f} MB (at most {MAX_LOG_MB:g} MB): "
                             "log fewer rows with --log-every, or pass --large-output")

    def check_task(self, nq: int, each) -> None:
        """UsageError for task options without a task law, or the other way round."""
        given = [name for name in ("q_rest", "task_delta", "task_rotate", "radius", "circle_period", "normal",
                                   "kp_null", "kv_null", "damping") if getattr(self, name) is not None]
        if not self.task:
            if self.task_trajectory is not None or given:
                first = "task_trajectory" if self.task_trajectory is not None else given[0]
                raise UsageError(f"--{first.replace('_', '-')}: needs a task-space --controller "
                                 f"({', '.join(TASK_CONTROLLERS)})")
            return
        if self.task_trajectory not in TASK_TRAJECTORIES:
            raise UsageError(f"--controller {self.controller} tracks the tip: give --task-trajectory "
                             f"{', '.join(TASK_TRAJECTORIES)}")
        for name in ("q_rest", "kp_null", "kv_null"):
            if getattr(self, name) is not None:
                each(name.replace("_", "-"), getattr(self, name))
        if self.damping is not None and not (math.isfinite(self.damping) and 0 <= self.damping <= MAX_MAGNITUDE):
            raise UsageError("--damping: must be finite and >= 0")

    def log_bytes(self, nq: int) -> float:
        """About how many bytes of CSV the run logs (rows of 1 + 5 nq numbers of ~24
        characters, 18 more in a task-space run)."""
        rows = self.duration / self.step / self.log_every + 1
        return rows * (1 + 5 * nq + (18 if self.task else 0)) * 24

    def arguments(self, nq: int) -> list[str]:
        """The ``ctgen_sim`` command-line arguments for an arm of ``nq`` joints (checked)."""
        self.check(nq)
        vec = option_vector
        args = ["--t-end", repr(self.duration), "--step", repr(self.step), "--timing", self.timing,
                "--controller", self.controller, "--kp", vec(self.kp), "--kv", vec(self.kv),
                "--ki", vec(self.ki), "--log-every", str(self.log_every),
                "--disturbance", vec(self.disturbance)]
        if self.tau_max is not None:
            args += ["--tau-max", vec(self.tau_max)]
        if (self.disturbance_amp is None) != (self.disturbance_period is None):
            raise UsageError("--disturbance-amp and --disturbance-period go together")
        if self.disturbance_amp is not None:
            args += ["--disturbance-amp", vec(self.disturbance_amp),
                     "--disturbance-period", repr(self.disturbance_period)]
        if self.sample_period is not None:
            args += ["--sample-period", repr(self.sample_period)]
        if self.task:
            args += self.task_arguments(vec)
        elif self.trajectory == "sine":
            args += ["--traj", "sine"]
            phase = self.phase if self.phase is not None else [i * math.pi / 2 for i in range(nq)]
            args += ["--amp", vec(self.amplitude), "--period", repr(self.period),
                     "--phase", vec(phase), "--offset", vec(self.offset)]
        elif self.trajectory == "quintic":
            args += ["--traj", "quintic", "--q-start", vec(self.q_start), "--q-end", vec(self.q_end),
                     "--move-time", repr(self.move_time)]
        else:
            args += ["--traj", "csv", "--traj-file", "-"]  # the table comes on standard input (reference_input)
        for option, values in (("--noise-q", self.noise_q), ("--noise-dq", self.noise_dq),
                               ("--noise-tau", self.noise_tau)):
            if values is not None:
                args += [option, vec(values)]
        args += ["--seed", str(self.seed), "--noisy-feedback", "1" if self.noisy_feedback else "0"]
        if self.start == "zero":
            args += ["--q0", vec([0.0]), "--dq0", vec([0.0])]
        if self.q0 is not None:
            args += ["--q0", vec(self.q0)]
        if self.dq0 is not None:
            args += ["--dq0", vec(self.dq0)]
        return args

    def task_arguments(self, vec) -> list[str]:
        """ctgen_sim's options of a task-space run: the reference and its parameters, the
        posture and its gains, the damping (the values given; ctgen_sim has the defaults)."""
        args = ["--task-trajectory", self.task_trajectory]
        if self.task_trajectory in ("line", "pose"):
            args += ["--move-time", repr(self.move_time)]
        for flag, value in (("--q-rest", self.q_rest), ("--task-delta", self.task_delta),
                            ("--task-rotate", self.task_rotate), ("--normal", self.normal),
                            ("--kp-null", self.kp_null), ("--kv-null", self.kv_null)):
            if value is not None:
                args += [flag, vec(value)]
        for flag, number in (("--radius", self.radius), ("--circle-period", self.circle_period),
                             ("--damping", self.damping)):
            if number is not None:
                args += [flag, repr(float(number))]
        return args


def option_vector(values) -> str:
    """A vector as ctgen_sim's and ctgen simulate's options take it: every digit kept."""
    return ",".join(repr(float(v)) for v in values)


def with_reference(options: SimulationOptions, nq: int) -> tuple[SimulationOptions, str | None]:
    """The options with a duration, and the table of a CSV reference trajectory for
    ctgen_sim's standard input (the file read and validated, ctgen.simulate.reference_csv;
    None for the other trajectories). A CSV trajectory's last t is the default duration."""
    if (options.trajectory == "csv") != (options.trajectory_file is not None):
        raise UsageError("--trajectory csv and --trajectory-file F go together")
    if options.trajectory_file is None:
        if options.duration is None:
            raise UsageError("--duration: needed unless --trajectory csv gives one")
        return options, None
    samples = reference_csv.read(options.trajectory_file, nq)
    if options.duration is None and not samples.end >= options.step:
        # the duration is the file's: say so, not "--duration" the user never gave
        raise SpecError(options.trajectory_file, "column t",
                        f"the last sample's t = {samples.end!r} s is the run's duration, shorter than "
                        f"--step {options.step:g} s; give --duration or later samples")
    return (replace(options, duration=samples.end) if options.duration is None else options), samples.table_text()


def run(generated_dir: Path, robot: str, nq: int, options: SimulationOptions,
        extra: tuple = (), table: str | None = None, variables: dict | None = None) -> SimulationResult:
    """Build ``ctgen_sim`` for the generated robot and run it with ``options`` (and the
    ``extra`` ctgen_sim arguments); return the logged run.

    The CSV comes through a pipe (ctgen_sim's standard output), and a CSV trajectory's
    samples through another (its standard input; ``table``, or read from
    ``options.trajectory_file``), so no temporary file is left behind whatever happens to
    either process. ``variables`` are make variables of the build (``MUJOCO_DIR``: a
    ctgen_sim with MuJoCo as a plant, ctgen.simulate.mujoco_plant).
    """
    if table is None:
        options, table = with_reference(options, nq)
    arguments = options.arguments(nq)
    program = host.build_runtime_program(generated_dir, robot, variables=variables)
    done = subprocess.run([str(program), *arguments, *extra], input=table or "", capture_output=True, text=True)
    if done.returncode == 2:
        raise UsageError(done.stderr.strip().removeprefix("ctgen_sim: "))
    if done.returncode == EXIT_DIVERGED:
        raise SimulationError(done.stderr.strip().removeprefix("ctgen_sim: "))
    if done.returncode != 0:
        raise BuildError(f"ctgen_sim exited {done.returncode}: {done.stderr.strip()}")
    return parse_csv(done.stdout)


def transient_time(options: SimulationOptions) -> float:
    """End of the start-up transient: TRANSIENT_TIME_CONSTANTS / min(zeta wn)."""
    decay = min(kv / 2 for kv in options.kv)  # zeta wn = kv / 2 for s^2 + kv s + kp
    return TRANSIENT_TIME_CONSTANTS / decay


def summary(spec: RobotSpec, result: SimulationResult, options: SimulationOptions, plant: str = "") -> str:
    """A few lines: worst tracking error after the transient, the torque ranges and, for an
    arm with joint or effort limits, how many rows went beyond them. ``plant`` names a
    plant other than the C runtime's (ctgen.simulate.mujoco_plant) at the end of the first line."""
    robot = spec.name
    t0 = transient_time(options)
    after = result.t >= t0
    errors = np.abs(result.block("e")[after])
    tau = result.block("tau")
    if result.task:
        return task_summary(spec, result, options, t0, after, tau)
    lines = [
        f"{robot}: {options.controller}, kp = {options.kp}, kv = {options.kv}, "
        + (f"ki = {options.ki}, " if options.controller in INTEGRAL_CONTROLLERS else "")
        + f"timing {options.timing}, step {options.step:g} s, "
        f"0 to {options.duration if options.duration is not None else float(result.t[-1]):g} s, "
        f"{len(result.t)} rows"
        + "".join(f", controller model {k} = {v:g}" for k, v in sorted(options.ctrl_params.items()))
        + (f", controller model {options.controller_spec.source}" if options.controller_spec else "")
        + (f", plant payload {options.plant_payload.option()}" if options.plant_payload else "")
        + "".join(f", plant {k} = {v:g}" for k, v in sorted(options.plant_params.items()))
        + (f", plant {plant}" if plant else ""),
        f"worst |e| for t >= {t0:g} s: " + ", ".join(
            f"e{i + 1} {errors[:, i].max():.3e}" for i in range(errors.shape[1])) if after.any() else
        "worst |e|: the run ends before the transient does",
        "torque range: " + ", ".join(
            f"tau{i + 1} [{tau[:, i].min():.4g}, {tau[:, i].max():.4g}]" for i in range(tau.shape[1])),
    ]
    if any(j.lower is not None or j.effort is not None for j in spec.joints):
        outside, above = _outside_limits(spec, result)
        lines.append(f"limits: reference outside a joint's range in {int(outside.any(axis=1).sum())} rows, "
                     f"torque above an effort limit in {int(above.any(axis=1).sum())} rows")
    return "\n".join(lines)


def task_summary(spec: RobotSpec, result: SimulationResult, options: SimulationOptions, t0: float,
                 after: np.ndarray, tau: np.ndarray) -> str:
    """The summary of a task-space run: worst position and rotation error of the tip after
    the transient, the posture error qr - q, the torque ranges."""
    ex, e = np.abs(result.block("ex")), np.abs(result.block("e"))
    held = option_vector(result.block("qr")[0])  # the posture (qr of a task-space run)
    head = (f"{spec.name}: {options.controller} on a {options.task_trajectory} of the tip, kp = {options.kp}, "
            f"kv = {options.kv}, damping {options.damping or 0:g}, timing {options.timing}, step {options.step:g} s, "
            f"0 to {options.duration:g} s, {len(result.t)} rows\nposture --q-rest {held}")
    if after.any():
        worst = (f"worst tip error for t >= {t0:g} s: position {ex[after, :3].max():.3e} m, "
                 f"rotation {ex[after, 3:].max():.3e} rad; posture |qr - q| up to {e[after].max():.3e} rad, "
                 f"{e[-1].max():.3e} rad at the end")
    else:
        worst = "worst tip error: the run ends before the transient does"
    torque = "torque range: " + ", ".join(
        f"tau{i + 1} [{tau[:, i].min():.4g}, {tau[:, i].max():.4g}]" for i in range(tau.shape[1]))
    return f"{head}\n{worst}\n{torque}"


def default_posture(spec: RobotSpec, code: RunCode) -> list[float]:
    """The posture of a task-space run not told one (ctgen.simulate.posture), by the run's own
    compiled ``J`` with the controller's numbers: the reference starts at the controller's
    fk(q_rest), and the controller's J is the one the law inverts."""
    lib = host.load_library(code.folder, spec.name, ("J", "Lambda"))
    task_rows = lib["Lambda"].outputs[0].rows
    numbers = () if code.ctrl_p is None else (code.ctrl_p,)

    def jacobian(q):
        return np.asarray(lib.J(q, *numbers)).reshape(6, -1)  # one joint: CompiledFunction gives a flat column

    start = posture.search_start(spec.joints)
    bounds = posture.search_bounds(spec.joints, start)
    found = posture.most_manipulable_posture(jacobian, start, bounds, task_rows)
    return [round(float(v), posture.DECIMALS) + 0.0 for v in found]  # + 0.0: no -0.0 printed


def _outside_limits(spec: RobotSpec, result: SimulationResult) -> tuple[np.ndarray, np.ndarray]:
    """Boolean (rows, nq) masks: the reference outside a joint's range, the torque above
    its effort limit (False for joints without such limits)."""
    reference, torque = result.block("qr"), result.block("tau")
    outside = np.zeros(reference.shape, dtype=bool)
    above = np.zeros(torque.shape, dtype=bool)
    for i, joint in enumerate(spec.joints):
        if joint.lower is not None and joint.upper is not None:
            outside[:, i] = (reference[:, i] < joint.lower) | (reference[:, i] > joint.upper)
        if joint.effort is not None:
            above[:, i] = np.abs(torque[:, i]) > joint.effort
    return outside, above


def limit_violations(spec: RobotSpec, result: SimulationResult) -> list[str]:
    """What the run did beyond the arm's own limits (a URDF's <limit>), one line per joint
    and kind with the number of logged rows: users run the default sine on arms whose
    joints cannot follow it."""
    outside, above = _outside_limits(spec, result)
    rows, lines = len(result.t), []
    for i, joint in enumerate(spec.joints):
        unit, effort_unit = ("rad", "N m") if joint.type == "revolute" else ("m", "N")
        if outside[:, i].any():
            lines.append(f"the reference leaves joint {i + 1}'s range [{joint.lower:g}, {joint.upper:g}] "
                         f"{unit} in {int(outside[:, i].sum())} of {rows} rows")
        if above[:, i].any():
            lines.append(f"the torque of joint {i + 1} exceeds its effort limit {joint.effort:g} "
                         f"{effort_unit} in {int(above[:, i].sum())} of {rows} rows")
    return lines


def write_outputs(result: SimulationResult, robot: str, csv: str | None, plot: str | None) -> list[str]:
    """Write the CSV and the PNG of errors and torques, both or neither (each atomically);
    return their names."""
    outputs = [path for path in (csv, plot) if path]
    with staged_all(outputs) as temporaries:
        staged = dict(zip(outputs, temporaries))
        if csv:
            staged[csv].write_text(result.csv_text, encoding="utf-8", newline="\n")
        if plot:
            # matplotlib is imported only when a plot is asked for
            from ctgen.simulate import plot as plotting

            if result.task:
                plotting.task_path_and_errors(result, robot, staged[plot])
            else:
                plotting.errors_and_torques(result, robot, staged[plot])
    return outputs


def parameter_vectors(spec: RobotSpec, ctrl_overrides: dict, plant_overrides: dict,
                      with_scales: bool) -> tuple[tuple, tuple]:
    """The plant's and the controller's parameter vectors p, in the order of the generated
    p: the spec's parameters, then, for a ``--model-error`` build, the scales of
    ctgen.dynamics.model_error (nominal 1); each side's overrides replace nominal values.

    Raises
    ------
    UsageError
        Naming the option, for a name that is not a parameter of the spec (or, on the
        controller's side, a model-error scale), with the names there are.
    """
    names = [k for k, _ in spec.parameters] + (scale_names(spec.nq) if with_scales else [])
    nominal = [v for _, v in spec.parameters] + [1.0] * (len(names) - len(spec.parameters))
    spec_names = [k for k, _ in spec.parameters]
    for option, overrides, known in (("--ctrl-param", ctrl_overrides, spec_names + scale_names(spec.nq)),
                                     ("--plant-param", plant_overrides, spec_names)):
        unknown = sorted(set(overrides) - set(known))
        if unknown:
            extra = (" (model-error scales are the controller's: --ctrl-param)"
                     if unknown[0] in scale_names(spec.nq) else "")
            listed = ", ".join(known) if known else "none; a payload adds payload_mass, ... (--payload)"
            raise UsageError(f"{option}: {spec.name} has no parameter {unknown[0]!r}{extra} (known: {listed})")

    def vector(overrides: dict) -> tuple:
        return tuple(float(overrides.get(k, v)) for k, v in zip(names, nominal))

    return vector(plant_overrides), vector(ctrl_overrides)


def plant_overrides(spec: RobotSpec, options: SimulationOptions) -> dict:
    """The plant's parameter values by name: its payload's numbers, then plant_params."""
    payload = dict(zip(PAYLOAD_PARAMETERS, options.plant_payload.values)) if options.plant_payload else {}
    return {**payload, **options.plant_params}


def simulation_spec(spec: RobotSpec, options: SimulationOptions) -> RobotSpec:
    """The spec a run generates from: ``spec``, with a payload of nominal zero on its last
    body when the plant has a payload and the spec none (so that p has its entries)."""
    if options.plant_payload is None or spec.payload is not None:
        return spec
    return attach(spec, zero_payload(spec), spec.source, "--plant-payload")


def plant_problem(spec: RobotSpec, values: dict) -> None:
    """Refuse a plant that is not physical with its parameters at ``values`` ({name:
    number}): a payload whose own numbers are not (as ``--plant-payload``), or a body with
    a negative mass, a non-physical inertia, or no finite value (a payload cancelling its
    body's mass), which the spec readers refuse at the nominal values.

    Raises
    ------
    UsageError
        Naming ``--plant-param`` (or ``--plant-payload``), the body and the problem.
    """
    overridden = ", ".join(f"{k} = {v!r}" for k, v in values.items() if k not in dict(spec.parameters)
                           or v != dict(spec.parameters)[k])
    if spec.payload is not None:
        problem = Payload.from_values([values[name] for name in PAYLOAD_PARAMETERS]).problem()
        if problem:
            raise UsageError(f"--plant-param/--plant-payload: with {overridden}, the plant's payload "
                             f"{problem[0]}: {problem[1]}")
    problem = bodies_problem(spec, values)
    if problem:
        raise UsageError(f"--plant-param/--plant-payload: with {overridden}, the plant's {problem[0]}: "
                         f"{problem[1]}")


@dataclass(frozen=True)
class RunCode:
    """The generated code one run compiles its controller (and the runtime's plant) from.

    Attributes
    ----------
    spec : RobotSpec
        The spec generated from (:func:`simulation_spec`).
    folder : Path
        The generated code in the build cache.
    plant_p, ctrl_p : tuple of float or None
        The plant's and the controller's parameter vectors p, or None when the numbers
        are compiled in (neither side has values of its own).
    """

    spec: RobotSpec
    folder: Path
    plant_p: tuple | None = None
    ctrl_p: tuple | None = None

    def arguments(self) -> tuple[str, ...]:
        """``--plant-p`` and ``--ctrl-p`` for ctgen_sim (none with compiled-in numbers)."""
        if self.plant_p is None:
            return ()
        return ("--plant-p", ",".join(repr(v) for v in self.plant_p), *self.controller_arguments())

    def controller_arguments(self) -> tuple[str, ...]:
        """``--ctrl-p`` alone, for a plant whose parameters are elsewhere (MuJoCo's model)."""
        return () if self.ctrl_p is None else ("--ctrl-p", ",".join(repr(v) for v in self.ctrl_p))


def run_code(spec: RobotSpec, options: SimulationOptions) -> RunCode:
    """Generate (cached) the code of a run.

    A controller model of its own (``options.ctrl_params``) or a plant of its own
    (``plant_params``, ``plant_payload``) needs the parameters as a runtime input: the
    code is generated with symbolic parameters then, and with the model-error scales when
    one of them is named.
    """
    if options.controller_spec is not None:
        return controller_spec_code(spec, options)
    if not (options.ctrl_params or options.plant_params or options.plant_payload):
        return RunCode(spec, cached_generation(spec)[0])
    spec = simulation_spec(spec, options)
    with_scales = bool(set(options.ctrl_params) & set(scale_names(spec.nq)))
    plant_p, ctrl_p = parameter_vectors(spec, options.ctrl_params, plant_overrides(spec, options), with_scales)
    names = [k for k, _ in spec.parameters]
    plant_problem(spec, dict(zip(names, plant_p)))
    folder, _ = cached_generation(spec, GenerationOptions(symbolic_parameters=True, model_error=with_scales))
    return RunCode(spec, folder, plant_p, ctrl_p)


def controller_spec_code(spec: RobotSpec, options: SimulationOptions) -> RunCode:
    """The code of a run whose controller's model is ``options.controller_spec``: the
    plant spec with its dynamic numbers as parameters (ctgen.simulate.controller_model), the
    plant's numbers (its payload and ``plant_params`` in) and the controller spec's.

    Raises
    ------
    UsageError
        For ``ctrl_params`` beside it, or a controller spec with other joints or kinematics.
    """
    if options.ctrl_params:
        raise UsageError("--ctrl-param and --controller-spec are alternatives: the controller's model is the "
                         "controller spec's (edit its numbers there)")
    if spec.explicit is not None:
        raise UsageError(f"--controller-spec: {spec.name} has explicit dynamics and no bodies; "
                         "a second controller model needs a chain")
    spec = simulation_spec(spec, options)
    plant_p, _ = parameter_vectors(spec, {}, plant_overrides(spec, options), False)
    names = [k for k, _ in spec.parameters]
    plant_problem(spec, dict(zip(names, plant_p)))
    values = {spec.symbols[k]: v for k, v in zip(names, plant_p)}
    controller = options.controller_spec
    problem = controller_model.kinematics_problem(spec, values, controller)
    if problem:
        raise UsageError(f"--controller-spec {quoted(controller.source)}: {problem}")
    model = controller_model.parametrised(spec)
    plant = plant_p + tuple(controller_model.body_values(spec, values))
    ctrl = plant_p + tuple(controller_model.controller_values(spec, values, controller))
    folder, _ = cached_generation(model, GenerationOptions(symbolic_parameters=True))
    return RunCode(model, folder, plant, ctrl)


def checked_options(spec: RobotSpec, options: SimulationOptions) -> tuple[SimulationOptions, str | None]:
    """``options`` checked for ``spec`` before any work, with the reference table of a CSV
    trajectory read (:func:`with_reference`)."""
    problem = options.plant_payload.problem() if options.plant_payload is not None else None
    if problem:
        raise UsageError(f"--plant-payload.{problem[0]}: {problem[1]}")
    if options.task and spec.explicit is not None:
        raise UsageError(f"--controller {options.controller}: {spec.name} has explicit dynamics and no frames; "
                         "a task-space law needs a chain")
    options, table = with_reference(options, spec.nq)
    options.check(spec.nq)
    return options, table


def prepared_run(spec: RobotSpec, options: SimulationOptions) -> tuple[SimulationOptions, str | None, RunCode]:
    """What a run of ``spec`` needs before the plant is chosen: the options checked (bad
    input is found before any work), with a task run's default posture; the reference
    table of a CSV trajectory; the generated code (:func:`run_code`)."""
    options, table = checked_options(spec, options)
    code = run_code(spec, options)
    if options.task and options.q_rest is None:
        options = replace(options, q_rest=default_posture(spec, code))
    return options, table, code


def simulate_spec(spec: RobotSpec, options: SimulationOptions) -> SimulationResult:
    """Generate (cached), build and simulate a loaded spec in the C runtime; return the
    logged run (the parameters of both sides: :func:`run_code`)."""
    options, table, code = prepared_run(spec, options)
    return run(code.folder, spec.name, spec.nq, options, code.arguments(), table)
