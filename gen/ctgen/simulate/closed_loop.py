"""Simulate, closed loop: the closed loop in the C runtime (``ctgen simulate``, ``ctgen demo``).

Python only chooses options, builds ``runtime_c/`` with the generated robot and reads the
CSV the C program writes; all integration happens in C.
"""

from __future__ import annotations

import subprocess
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ctgen.build import host
from ctgen.build.cache import cached_generation
from ctgen.codegen.pipeline import GenerationOptions
from ctgen.common.errors import BuildError, OptionError, SimulationError, SpecError, UsageError
from ctgen.common.files import staged_all
from ctgen.common.run_log import SimulationResult, parse_csv
from ctgen.common.text import quoted
from ctgen.dynamics.inertial_parameters import is_urdf_arm, parameter_names, with_inertial_parameters
from ctgen.dynamics.model_error import scale_names
from ctgen.dynamics.regressor import standard_count, standard_names
from ctgen.simulate import adaptation, controller_model, example, posture, reference_csv, reference_fit, robust
from ctgen.simulate.options import (
    INTEGRAL_CONTROLLERS,
    LAMBDA_KD_CONTROLLERS,
    SimulationOptions,
    broadcast,
    flags_as_fields,
    option_vector,
)
from ctgen.spec.payload import PAYLOAD_PARAMETERS, Payload, attach, body_index, zero_payload
from ctgen.spec.types import RobotSpec, bodies_problem

#: ctgen_sim's exit status when the state became non-finite (runtime_c/sim_main.c).
EXIT_DIVERGED = 3

#: Tracking errors are summarised after this many closed-loop time constants
#: 1/(zeta wn): for the book's gains (wn = 10, zeta = 1) that is t >= 1 s, when an
#: initial error has decayed by e^-10 (times the (1 + wn t) factor of a double pole).
TRANSIENT_TIME_CONSTANTS = 10.0


def with_reference(options: SimulationOptions, nq: int) -> tuple[SimulationOptions, str | None]:
    """The options with a duration, and the table of a CSV reference trajectory for
    ctgen_sim's standard input (the file read and validated, ctgen.simulate.reference_csv;
    None for the other references). A CSV reference's last t is the default duration."""
    reference, timing = options.reference, options.timing
    if options.reference_kind != "csv" or reference.file is None:
        return options, None
    samples = reference_csv.read(reference.file, nq)
    if timing.duration is None and not samples.end >= timing.step:
        # the duration is the file's: say so, not "timing.duration" the user never gave
        raise SpecError(reference.file, "column t",
                        f"the last sample's t = {samples.end!r} s is the run's duration, shorter than "
                        f"timing.step {timing.step:g} s; give timing.duration or later samples")
    if timing.duration is None:
        options = replace(options, timing=replace(timing, duration=samples.end))
    return options, samples.table_text()


def run(generated_dir: Path, robot: str, nq: int, options: SimulationOptions,
        extra: tuple = (), table: str | None = None, variables: dict | None = None) -> SimulationResult:
    """Build ``ctgen_sim`` for the generated robot and run it with ``options`` (and the
    ``extra`` ctgen_sim arguments); return the logged run.

    The CSV comes through a pipe (ctgen_sim's standard output), and a CSV trajectory's
    samples through another (its standard input; ``table``, or read from
    ``options.reference.file``), so no temporary file is left behind whatever happens to
    either process. ``variables`` are make variables of the build (``MUJOCO_DIR``: a
    ctgen_sim with MuJoCo as a plant, ctgen.simulate.mujoco_plant).
    """
    if table is None:
        options, table = with_reference(options, nq)
    arguments = options.arguments(nq)
    # a run with a fixed-model law links none of the adaptive and robust laws' code (their
    # C is the largest of a 7-joint arm's laws): runtime_c/Makefile's LAWS
    laws = {} if options.adaptive or options.robust_law else {"LAWS": "fixed"}
    program = host.build_runtime_program(generated_dir, robot, variables={**laws, **(variables or {})})
    done = subprocess.run([str(program), *arguments, *extra], input=table or "", capture_output=True, text=True)
    if done.returncode == 2:
        # ctgen_sim names its flags; below the command line, errors name fields
        raise UsageError(flags_as_fields(done.stderr.strip().removeprefix("ctgen_sim: ")))
    if done.returncode == EXIT_DIVERGED:
        hint = ("; an adaptive computed torque's update divides by M_hat: a nearly singular M or too large a "
                "gamma (docs/controllers.md, 'Adaptive laws in the runtime's loop')"
                if options.adaptive_computed_torque else "")
        raise SimulationError(done.stderr.strip().removeprefix("ctgen_sim: ") + hint)
    if done.returncode != 0:
        raise BuildError(f"ctgen_sim exited {done.returncode}: {done.stderr.strip()}")
    return parse_csv(done.stdout)


def transient_time(options: SimulationOptions) -> float:
    """End of the start-up transient: TRANSIENT_TIME_CONSTANTS / min(zeta wn)."""
    decay = min(kv / 2 for kv in options.law.kv)  # zeta wn = kv / 2 for s^2 + kv s + kp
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
        f"{robot}: {options.law.controller}, {gains_text(options)}"
        + f"timing {options.timing.mode}, step {options.timing.step:g} s, "
        f"0 to {options.timing.duration if options.timing.duration is not None else float(result.t[-1]):g} s, "
        f"{len(result.t)} rows"
        + "".join(f", controller model {k} = {v:g}" for k, v in sorted(options.model.params.items()))
        + (f", controller model {options.model.spec.source}" if options.model.spec else "")
        + (f", plant payload {options.plant.payload.option()}" if options.plant.payload else "")
        + "".join(f", plant {k} = {v:g}" for k, v in sorted(options.plant.params.items()))
        + (f", plant {plant}" if plant else ""),
        f"worst |e| for t >= {t0:g} s: " + ", ".join(
            f"e{i + 1} {errors[:, i].max():.3e}" for i in range(errors.shape[1])) if after.any() else
        "worst |e|: the run ends before the transient does",
        "torque range: " + ", ".join(
            f"tau{i + 1} [{tau[:, i].min():.4g}, {tau[:, i].max():.4g}]" for i in range(tau.shape[1])),
    ]
    lines += fitted_sine_lines(spec, options, result.prepared)
    if options.adaptive:
        lines += adaptive_lines(spec, result, options)
    if options.robust_law:
        lines += robust_lines(result, result.prepared or options, t0, spec.nq)
    if any(j.lower is not None or j.effort is not None for j in spec.joints):
        outside, above = _outside_limits(spec, result)
        lines.append(f"limits: reference outside a joint's range in {int(outside.any(axis=1).sum())} rows, "
                     f"torque above an effort limit in {int(above.any(axis=1).sum())} rows")
    return "\n".join(lines)


def fitted_sine_lines(spec: RobotSpec, options: SimulationOptions, prepared: SimulationOptions | None) -> list[str]:
    """The sine a run on an arm with limits followed when told no offset or amplitude, as
    the options that give it (ctgen.simulate.reference_fit), and why."""
    if prepared is None or options.reference.offset is not None or prepared.reference.offset is None:
        return []
    offset, amplitude = prepared.reference.offset, prepared.reference.amplitude
    moved = not np.allclose(offset, reference_fit.range_middle(spec.joints), rtol=0, atol=10.0 ** -reference_fit.DECIMALS)
    why = ("moved from the middle of the ranges to keep the reference's torque within the effort limits" if moved
           else "the middle of each joint's range")
    return [f"reference about the arm's limits: --offset {option_vector(offset)} --amplitude {option_vector(amplitude)} "
            f"({why})"]


def with_fitted_sine(spec: RobotSpec, options: SimulationOptions, code: RunCode) -> SimulationOptions:
    """A joint sine on an arm with limits, told neither offset nor amplitude: the sine of
    ctgen.simulate.reference_fit (the effort search on :func:`reference_torque`)."""
    book = example.example_3_4_1().amp
    about_zero = replace(options, reference=replace(
        options.reference, offset=[0.0] * spec.nq, amplitude=reference_fit.fitting_amplitude(spec.joints, book).tolist()))
    torque = reference_torque(code, about_zero) if any(j.effort is not None for j in spec.joints) else None
    fitted = reference_fit.fit(spec.joints, book, torque)
    return replace(options, reference=replace(options.reference, offset=fitted.offset, amplitude=fitted.amplitude))


def reference_torque(code: RunCode, about_zero: SimulationOptions):
    """offset (n,) -> M(qr) ddqr + N(qr, dqr) (samples, n) along the run's reference moved by
    that offset: the run's own compiled ``id`` with the controller's numbers, on
    SEARCH_SAMPLES rows of the reference ``ctgen_sim --print-reference`` gives about 0 (no
    Python copy of the reference)."""
    _, qr, dqr, ddqr = reference_samples(code, about_zero, None)
    rows = np.linspace(0, len(qr) - 1, min(reference_fit.SEARCH_SAMPLES, len(qr))).astype(int)
    lib = host.load_library(code.folder, code.spec.name, ("id",))
    numbers = () if code.ctrl_p is None else (code.ctrl_p,)

    def torque(offset: np.ndarray) -> np.ndarray:
        return np.array([np.asarray(lib.id(qr[k] + offset, dqr[k], ddqr[k], *numbers)).ravel() for k in rows])

    return torque


def gains_text(options: SimulationOptions) -> str:
    """The law's gains for the summary's first line: kp, kv (ki), or an adaptive law's
    Lambda and Kd (an adaptive computed torque's are kp and kv)."""
    law, settings = options.law, options.adaptation
    if options.law.controller in LAMBDA_KD_CONTROLLERS:
        slope = settings.slope if settings.slope is not None else [example.adaptive_defaults()["lambda"]]
        kd = settings.kd if settings.kd is not None else f"{example.adaptive_defaults()['kd_per_inertia']:g} M_ii(q0)"
        return f"lambda = {slope}, kd = {kd}, "
    return (f"kp = {law.kp}, kv = {law.kv}, "
            + (f"ki = {law.ki}, " if law.controller in INTEGRAL_CONTROLLERS else ""))


def robust_lines(result: SimulationResult, options: SimulationOptions, t0: float, nq: int) -> list[str]:
    """A robust run's rho, where it came from, and the ultimate bound on |e_i| it gives,
    beside the run's worst |e_i| after the transient."""
    settings = options.robust
    if settings.rho is None:
        return []
    eps = settings.eps if settings.eps is not None else example.robust_defaults()["eps"]
    kp, kv = broadcast(options.law.kp, nq), broadcast(options.law.kv, nq)
    bound = robust.ultimate_bound(kp, kv, settings.rho, eps)
    source = (f"the largest model-error acceleration over {', '.join(settings.uncertain)} along the reference"
              if settings.uncertain else "given")
    after = result.t >= t0
    worst = np.abs(result.block("e")[after]).max(axis=0) if after.any() else None
    inside = worst is not None and bool(np.all(worst <= bound))
    return [f"rho = {settings.rho:.6g} rad/s^2 ({source}), eps = {eps:g} rad/s",
            "ultimate bound while |eta| <= rho: " + ", ".join(f"|e{i + 1}| <= {b:.3e}" for i, b in enumerate(bound))
            + ("" if worst is None else f"; the run {'stays within it' if inside else 'LEAVES it'} for t >= {t0:g} s")]


def adaptive_lines(spec: RobotSpec, result: SimulationResult, options: SimulationOptions) -> list[str]:
    """What an adaptive run estimated: the entries of theta_hat that adapted and, when the
    payload body's mass did, the payload mass it ended at beside the controller's model and
    the plant (the estimate less where it started, plus the model's payload)."""
    adapted = result.adapted
    shown = ", ".join(adapted[:10]) + (", ..." if len(adapted) > 10 else "")
    lines = [f"adapting {len(adapted)} of {standard_count(spec.nq)} entries of theta_hat ({shown or 'none'})"]
    mass = f"m{payload_body(spec) + 1}"
    if mass in adapted:
        estimate = result.theta_hat(mass)
        model = float(options.model.params.get("payload_mass", spec.payload.mass if spec.payload else 0.0))
        plant = plant_overrides(spec, options).get("payload_mass", model)
        lines.append(f"payload mass estimate at the end {estimate[-1] - estimate[0] + model:.6g} kg "
                     f"(the controller's model {model:.6g} kg, the plant's {plant:.6g} kg)")
    return lines


def task_summary(spec: RobotSpec, result: SimulationResult, options: SimulationOptions, t0: float,
                 after: np.ndarray, tau: np.ndarray) -> str:
    """The summary of a task-space run: worst position and rotation error of the tip after
    the transient, the posture error qr - q, the torque ranges."""
    ex, e = np.abs(result.block("ex")), np.abs(result.block("e"))
    held = option_vector(result.block("qr")[0])  # the posture (qr of a task-space run)
    head = (f"{spec.name}: {options.law.controller} on a {options.reference.task} of the tip, kp = {options.law.kp}, "
            f"kv = {options.law.kv}, damping {options.law.damping or 0:g}, timing {options.timing.mode}, step {options.timing.step:g} s, "
            f"0 to {options.timing.duration:g} s, {len(result.t)} rows\nposture --q-rest {held}")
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


def plot_labels(spec: RobotSpec, settings: SimulationOptions, result: SimulationResult, plant: str = ""):
    """What the plot's title and legends say (ctgen.simulate.plot.RunLabels): the law and its
    gains as the summary has them, the plant's payload and the rest of the plant, the joints'
    names and limits; for a task-space run, the arm drawn at the run's first q (ctgen draw's
    poses, from the generated fk)."""
    from ctgen.simulate import (
        drawing,
        plot,  # matplotlib is imported only when a plot is asked for
    )

    law = f"{settings.law.controller}, {gains_text(settings)}".rstrip(", ")
    if result.task:
        law += f", damping {settings.law.damping or 0:g}"
    extra = [*(f"{k} = {v:g}" for k, v in sorted(settings.plant.params.items())), *([plant] if plant else [])]
    arm = drawing.arm_drawing(spec, result.block("q")[0]) if result.task else None
    return plot.run_labels(spec, law, settings.plant.payload or spec.payload, ", ".join(extra), arm)


def write_outputs(result: SimulationResult, robot: str, csv: str | None, plot: str | None,
                  comparison: tuple | None = None) -> list[str]:
    """Write the CSV and the PNG of errors and torques, both or neither (each atomically);
    return their names. ``comparison``, for an adaptive run: (the same run under ct_pd, the
    plant's theta by entry name), which the plot shows beside the estimate."""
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
            elif comparison is not None:
                plotting.adaptive_run(result, comparison[0], comparison[1], robot, staged[plot])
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
    OptionError
        Naming the field, for a name that is not a parameter of the spec (or, on the
        controller's side, a model-error scale), with the names there are.
    """
    names = [k for k, _ in spec.parameters] + (scale_names(spec.nq) if with_scales else [])
    nominal = [v for _, v in spec.parameters] + [1.0] * (len(names) - len(spec.parameters))
    spec_names = [k for k, _ in spec.parameters]
    for option, overrides, known in (("model.params", ctrl_overrides, spec_names + scale_names(spec.nq)),
                                     ("plant.params", plant_overrides, spec_names)):
        unknown = sorted(set(overrides) - set(known))
        if unknown:
            extra = (" (model-error scales are the controller's: model.params)"
                     if unknown[0] in scale_names(spec.nq) else "")
            listed = ", ".join(known) if known else "none; a payload adds payload_mass, ... (the spec's [payload])"
            if is_urdf_arm(spec) and not set(parameter_names(spec)) & set(known):
                listed += f"; or the URDF's inertial parameters {inertial_names_text(spec)}"
            raise OptionError(option, f"{spec.name} has no parameter {unknown[0]!r}{extra} (known: {listed})")

    def vector(overrides: dict) -> tuple:
        return tuple(float(overrides.get(k, v)) for k, v in zip(names, nominal))

    return vector(plant_overrides), vector(ctrl_overrides)


def plant_overrides(spec: RobotSpec, options: SimulationOptions) -> dict:
    """The plant's parameter values by name: its payload's numbers, then plant_params."""
    payload = dict(zip(PAYLOAD_PARAMETERS, options.plant.payload.values)) if options.plant.payload else {}
    return {**payload, **options.plant.params}


def inertial_names_text(spec: RobotSpec) -> str:
    """The inertial parameters of a URDF arm, shortly (``ctgen generate --symbolic-params``
    lists them all)."""
    names = parameter_names(spec)
    return f"{names[0]}, ..., {names[-1]} ({len(names)}; ctgen generate --symbolic-params lists them)"


def with_named_inertial_parameters(spec: RobotSpec, options: SimulationOptions) -> RobotSpec:
    """``spec``, or a URDF arm with its inertial parameters theta as parameters
    (ctgen.dynamics.inertial_parameters) when either side names one of them
    (``--plant-param upper_arm_link_m=9``, ``--ctrl-param elbow_joint_fv=0.5``): only
    then, as theta in p costs the compiled-in numbers' regrouping."""
    named = set(options.model.params) | set(options.plant.params)
    if is_urdf_arm(spec) and named & set(parameter_names(spec)):
        return with_inertial_parameters(spec)
    return spec


def simulation_spec(spec: RobotSpec, options: SimulationOptions) -> RobotSpec:
    """The spec a run generates from: ``spec``, with a payload of nominal zero on its last
    body when the plant has a payload and the spec none (so that p has its entries)."""
    if options.plant.payload is None or spec.payload is not None:
        return spec
    return attach(spec, zero_payload(spec), spec.source, "plant.payload")


def plant_problem(spec: RobotSpec, values: dict) -> None:
    """Refuse a plant that is not physical with its parameters at ``values`` ({name:
    number}): a payload whose own numbers are not (as ``plant.payload``), or a body with
    a negative mass, a non-physical inertia, or no finite value (a payload cancelling its
    body's mass), which the spec readers refuse at the nominal values.

    Raises
    ------
    OptionError
        Naming ``plant.params`` (or ``plant.payload``), the body and the problem.
    """
    overridden = ", ".join(f"{k} = {v!r}" for k, v in values.items() if k not in dict(spec.parameters)
                           or v != dict(spec.parameters)[k])
    if spec.payload is not None:
        problem = Payload.from_values([values[name] for name in PAYLOAD_PARAMETERS]).problem()
        if problem:
            raise OptionError("plant.payload", f"with {overridden}, the plant's payload "
                                               f"{problem[0]}: {problem[1]}")
    problem = bodies_problem(spec, values)
    if problem:
        raise OptionError("plant.params", f"with {overridden}, the plant's {problem[0]}: {problem[1]}")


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

    A controller model of its own (``options.model.params``) or a plant of its own
    (``options.plant``) needs the parameters as a runtime input: the
    code is generated with symbolic parameters then, and with the model-error scales when
    one of them is named.
    """
    if options.model.spec is not None:
        return controller_spec_code(spec, options)
    if not (options.model.params or options.plant.params or options.plant.payload):
        return RunCode(spec, cached_generation(spec)[0])
    spec = with_named_inertial_parameters(simulation_spec(spec, options), options)
    with_scales = bool(set(options.model.params) & set(scale_names(spec.nq)))
    plant_p, ctrl_p = parameter_vectors(spec, options.model.params, plant_overrides(spec, options), with_scales)
    names = [k for k, _ in spec.parameters]
    plant_problem(spec, dict(zip(names, plant_p)))
    folder, _ = cached_generation(spec, GenerationOptions(symbolic_parameters=True, model_error=with_scales))
    return RunCode(spec, folder, plant_p, ctrl_p)


def controller_spec_code(spec: RobotSpec, options: SimulationOptions) -> RunCode:
    """The code of a run whose controller's model is ``options.model.spec``: the
    plant spec with its dynamic numbers as parameters (ctgen.simulate.controller_model), the
    plant's numbers (its payload and ``plant.params`` in) and the controller spec's.

    Raises
    ------
    OptionError
        For ``model.params`` beside it, or a controller spec with other joints or kinematics.
    """
    if options.model.params:
        raise OptionError("model.params", "model.params and model.spec are alternatives: the controller's model "
                                          "is the controller spec's (edit its numbers there)")
    if spec.explicit is not None:
        raise OptionError("model.spec", f"{spec.name} has explicit dynamics and no bodies; "
                                        "a second controller model needs a chain")
    spec = with_named_inertial_parameters(simulation_spec(spec, options), options)
    plant_p, _ = parameter_vectors(spec, {}, plant_overrides(spec, options), False)
    names = [k for k, _ in spec.parameters]
    plant_problem(spec, dict(zip(names, plant_p)))
    values = {spec.symbols[k]: v for k, v in zip(names, plant_p)}
    controller = options.model.spec
    problem = controller_model.kinematics_problem(spec, values, controller)
    if problem:
        raise OptionError("model.spec", f"{quoted(controller.source)}: {problem}")
    model = controller_model.parametrised(spec)
    plant = plant_p + tuple(controller_model.body_values(spec, values))
    ctrl = plant_p + tuple(controller_model.controller_values(spec, values, controller))
    folder, _ = cached_generation(model, GenerationOptions(symbolic_parameters=True))
    return RunCode(model, folder, plant, ctrl)


def checked_options(spec: RobotSpec, options: SimulationOptions) -> tuple[SimulationOptions, str | None]:
    """``options`` checked for ``spec`` before any work, with the reference table of a CSV
    trajectory read (:func:`with_reference`)."""
    if (options.task or options.adaptive) and spec.explicit is not None:
        need = "a task-space law needs frames" if options.task else "an adaptive law needs the bodies' parameters"
        raise OptionError("law.controller", f"{options.law.controller}: {spec.name} has explicit dynamics and no "
                                            f"chain; {need}")
    options.check_values(spec.nq)
    options, table = with_reference(options, spec.nq)
    options.check(spec.nq)
    return options, table


def payload_body(spec: RobotSpec) -> int:
    """0-based index of the body that carries the spec's payload (else the last)."""
    return body_index(spec, spec.payload.link if spec.payload is not None else None)


def model_payload_mass(code: RunCode) -> float:
    """The controller model's payload mass (kg; 0 without a payload)."""
    spec = code.spec
    if spec.payload is None:
        return 0.0
    names = [k for k, _ in spec.parameters]
    if code.ctrl_p is not None and "payload_mass" in names:
        return float(code.ctrl_p[names.index("payload_mass")])
    return float(spec.payload.mass)


def _theta(code: RunCode, p: tuple | None) -> np.ndarray:
    """``<r>_theta`` of the run's own code at the parameters p (None: compiled in)."""
    lib = host.load_library(code.folder, code.spec.name, ("theta",))
    return np.asarray(lib.theta(*(() if p is None else (p,))), dtype=float).ravel()


def model_theta(code: RunCode) -> np.ndarray:
    """The controller model's standard parameters theta, with the controller's numbers:
    where an adaptive law's estimate starts."""
    return _theta(code, code.ctrl_p)


def plant_theta(spec: RobotSpec, options: SimulationOptions) -> dict:
    """The plant's standard parameters theta by entry name (``m6``: the columns
    ``theta_hat.<name>`` estimate), from the run's own ``<r>_theta`` with the plant's numbers."""
    options, _ = checked_options(spec, options)
    code = run_code(spec, options)
    return dict(zip(standard_names(spec.nq), _theta(code, code.plant_p).tolist()))


def with_adaptation(options: SimulationOptions, code: RunCode) -> SimulationOptions:
    """An adaptive run's options with ``adaptation.adapt`` resolved (ctgen.simulate.adaptation)
    into the runtime's gamma (0 where an entry does not adapt) and bounds, intersected with
    ``adaptation.lower`` and ``upper``."""
    settings, nq = options.adaptation, code.spec.nq
    resolved = adaptation.resolve(settings.adapt, nq, payload_body(code.spec), model_theta(code),
                                  model_payload_mass(code))

    count = len(resolved.mask)
    lower = [max(a, b) for a, b in zip(broadcast(settings.lower or [-np.inf], count), resolved.lower)]
    upper = [min(a, b) for a, b in zip(broadcast(settings.upper or [np.inf], count), resolved.upper)]
    return replace(options, adaptation=replace(settings, gamma=resolved.gamma(settings.gamma,
                                                                              options.adaptive_computed_torque),
                                               lower=lower, upper=upper))


def prepared_run(spec: RobotSpec, options: SimulationOptions) -> tuple[SimulationOptions, str | None, RunCode]:
    """What a run of ``spec`` needs before the plant is chosen: the options checked (bad
    input is found before any work), with a task run's default posture or an adaptive run's
    resolved adaptation; the reference table of a CSV trajectory; the generated code
    (:func:`run_code`)."""
    options, table = checked_options(spec, options)
    code = run_code(spec, options)
    if options.task and options.reference.q_rest is None:
        options = replace(options, reference=replace(options.reference, q_rest=default_posture(spec, code)))
    if (not options.task and options.reference.kind == "sine" and options.reference.offset is None
            and options.reference.amplitude is None and reference_fit.has_limits(spec.joints)):
        options = with_fitted_sine(spec, options, code)
    if options.adaptive:
        options = with_adaptation(options, code)
    if options.robust_law:
        options = with_robust_bound(spec, options, code, table)
    return options, table, code


def reference_samples(code: RunCode, options: SimulationOptions, table: str | None):
    """The run's joint reference at every logged step, as ctgen_sim evaluates it
    (``--print-reference``): t (samples,), qr, dqr, ddqr (samples, n)."""
    logged = run(code.folder, code.spec.name, code.spec.nq, options, ("--print-reference", "1"), table)
    n = code.spec.nq
    return (logged.t, *(np.column_stack([logged.column(f"{name}{i + 1}") for i in range(n)])
                        for name in ("qr", "dqr", "ddqr")))


def with_robust_bound(spec: RobotSpec, options: SimulationOptions, code: RunCode,
                      table: str | None) -> SimulationOptions:
    """A robust run's options with rho, unless given, computed from ``robust.uncertain``
    along the run's own reference (ctgen.simulate.robust.model_error_bound)."""
    if options.model.params or options.model.spec is not None:
        field = "model.params" if options.model.params else "model.spec"
        raise OptionError(field, f"{options.law.controller}'s bound is about the spec's own model: it does not "
                                 "take a controller model of its own")
    if options.robust.rho is not None:
        return options
    _, qr, dqr, ddqr = reference_samples(code, options, table)
    bound = robust.model_error_bound(spec, options.robust.uncertain or [], qr, dqr, ddqr)
    return replace(options, robust=replace(options.robust, rho=bound.rho))


def simulate_spec(spec: RobotSpec, options: SimulationOptions) -> SimulationResult:
    """Generate (cached), build and simulate a loaded spec in the C runtime; return the
    logged run (the parameters of both sides: :func:`run_code`)."""
    options, table, code = prepared_run(spec, options)
    return replace(run(code.folder, spec.name, spec.nq, options, code.arguments(), table), prepared=options)
