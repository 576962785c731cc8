"""Stage 8, simulate: run the closed loop in the C runtime (``ctgen simulate``, ``ctgen demo``).

Python only chooses options, builds ``runtime_c/`` with the generated robot and reads the
CSV the C program writes; all integration happens in C.
"""

from __future__ import annotations

import argparse
import math
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gen import build, pipeline
from gen import spec as spec_stage
from gen.errors import BuildError, SimulationError, UsageError

#: ctgen_sim's exit status when the state became non-finite (runtime_c/sim_main.c).
EXIT_DIVERGED = 3

#: Tracking errors are summarised after this many closed-loop time constants
#: 1/(zeta wn): for the book's gains (wn = 10, zeta = 1) that is t >= 1 s, when an
#: initial error has decayed by e^-10 (times the (1 + wn t) factor of a double pole).
TRANSIENT_TIME_CONSTANTS = 10.0

TIMINGS = ("book", "continuous", "sampled")
#: Laws with an integral state, which read ki.
INTEGRAL_CONTROLLERS = ("ct_pid", "pid_joint")
TRAJECTORIES = ("sine", "quintic")
#: The laws of runtime_c/robot_binding.c's table (gen/controllers.py documents them).
CONTROLLERS = ("ct_pd", "ct_pid", "pd_gravity", "pd_joint", "pid_joint", "ct_approx")


@dataclass
class SimulationOptions:
    """Everything that defines one closed-loop run; vectors have one entry per joint.

    Defaults are the textbook's Example 3.4-1.
    """

    controller: str = "ct_pd"
    kp: list = field(default_factory=lambda: [100.0])
    kv: list = field(default_factory=lambda: [20.0])
    ki: list = field(default_factory=lambda: [100.0])  # ct_pid, pid_joint only
    tau_max: list | None = None  # torque saturation limits (N m); None: unlimited
    disturbance: list = field(default_factory=lambda: [0.0])  # constant tau_d (N m)
    disturbance_amp: list | None = None  # sinusoidal tau_d amplitude (N m) ...
    disturbance_period: float | None = None  # ... and period (s)
    trajectory: str = "sine"
    amplitude: list = field(default_factory=lambda: [0.1])
    period: float = 2.0
    phase: list | None = None  # default (i - 1) pi / 2: sin for joint 1, cos for joint 2
    offset: list = field(default_factory=lambda: [0.0])
    q_start: list | None = None
    q_end: list | None = None
    move_time: float = 1.0
    duration: float = 5.0
    step: float = 1e-3
    timing: str = "book"
    sample_period: float | None = None
    start: str = "trajectory"  # or "zero", or explicit q0/dq0
    q0: list | None = None
    dq0: list | None = None
    log_every: int = 1
    #: The controller's own model, by parameter name: spec parameters (a second parameter
    #: set) and the model-error scales of gen/model_error.py (mc_ij on entries of M_C, nc_i
    #: on rows of N_C); the plant keeps the nominal values. Empty: the plant's model.
    ctrl_params: dict = field(default_factory=dict)

    def arguments(self, nq: int) -> list[str]:
        """The ``ctgen_sim`` command-line arguments for an arm of ``nq`` joints."""

        def vec(values) -> str:
            values = list(values)
            if len(values) not in (1, nq):
                raise UsageError(f"expected 1 or {nq} values, got {len(values)}: {values}")
            return ",".join(repr(float(v)) for v in values)

        args = ["--t-end", repr(self.duration), "--step", repr(self.step), "--timing", self.timing,
                "--controller", self.controller, "--kp", vec(self.kp), "--kv", vec(self.kv),
                "--ki", vec(self.ki), "--traj", self.trajectory, "--log-every", str(self.log_every),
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
        if self.trajectory == "sine":
            phase = self.phase if self.phase is not None else [i * math.pi / 2 for i in range(nq)]
            args += ["--amp", vec(self.amplitude), "--period", repr(self.period),
                     "--phase", vec(phase), "--offset", vec(self.offset)]
        else:
            q_start = self.q_start if self.q_start is not None else [0.0]
            q_end = self.q_end if self.q_end is not None else [0.5]
            args += ["--q-start", vec(q_start), "--q-end", vec(q_end), "--move-time", repr(self.move_time)]
        if self.start == "zero":
            args += ["--q0", vec([0.0]), "--dq0", vec([0.0])]
        if self.q0 is not None:
            args += ["--q0", vec(self.q0)]
        if self.dq0 is not None:
            args += ["--dq0", vec(self.dq0)]
        return args


@dataclass(frozen=True)
class SimulationResult:
    """Logged closed-loop run: one row per logged step, columns as in DESIGN.md."""

    columns: tuple
    data: np.ndarray
    csv_text: str

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]

    def block(self, prefix: str) -> np.ndarray:
        """All joints of one quantity, shape (rows, nq): ``block("e")`` is e1..en."""
        n = sum(1 for c in self.columns if c.startswith("tau"))
        return np.column_stack([self.column(f"{prefix}{i + 1}") for i in range(n)])

    @property
    def t(self) -> np.ndarray:
        return self.column("t")


def parse_csv(text: str) -> SimulationResult:
    lines = text.strip().splitlines()
    columns = tuple(lines[0].split(","))
    data = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    return SimulationResult(columns, data.reshape(-1, len(columns)), text)


def run(generated_dir: Path, robot: str, nq: int, options: SimulationOptions,
        extra: tuple = ()) -> SimulationResult:
    """Build ``ctgen_sim`` for the generated robot and run it with ``options`` (and the
    ``extra`` ctgen_sim arguments); return the logged run."""
    program = build.build_runtime_program(generated_dir, robot)
    with tempfile.TemporaryDirectory() as tmp:
        csv_path = Path(tmp) / "run.csv"
        done = subprocess.run([str(program), *options.arguments(nq), *extra, "--csv", str(csv_path)],
                              capture_output=True, text=True)
        if done.returncode == 2:
            raise UsageError(done.stderr.strip())
        if done.returncode == EXIT_DIVERGED:
            raise SimulationError(done.stderr.strip().removeprefix("ctgen_sim: "))
        if done.returncode != 0:
            raise BuildError(f"ctgen_sim exited {done.returncode}: {done.stderr.strip()}")
        return parse_csv(csv_path.read_text())


def transient_time(options: SimulationOptions) -> float:
    """End of the start-up transient: TRANSIENT_TIME_CONSTANTS / min(zeta wn)."""
    decay = min(kv / 2 for kv in options.kv)  # zeta wn = kv / 2 for s^2 + kv s + kp
    return TRANSIENT_TIME_CONSTANTS / decay


def summary(robot: str, result: SimulationResult, options: SimulationOptions) -> str:
    """A few lines: worst tracking error after the transient and the torque ranges."""
    t0 = transient_time(options)
    after = result.t >= t0
    errors = np.abs(result.block("e")[after])
    tau = result.block("tau")
    lines = [
        f"{robot}: {options.controller}, kp = {options.kp}, kv = {options.kv}, "
        + (f"ki = {options.ki}, " if options.controller in INTEGRAL_CONTROLLERS else "")
        + f"timing {options.timing}, step {options.step:g} s, 0 to {options.duration:g} s, "
        f"{len(result.t)} rows"
        + "".join(f", controller model {k} = {v:g}" for k, v in sorted(options.ctrl_params.items())),
        f"worst |e| for t >= {t0:g} s: " + ", ".join(
            f"e{i + 1} {errors[:, i].max():.3e}" for i in range(errors.shape[1])) if after.any() else
        "worst |e|: the run ends before the transient does",
        "torque range: " + ", ".join(
            f"tau{i + 1} [{tau[:, i].min():.4g}, {tau[:, i].max():.4g}]" for i in range(tau.shape[1])),
    ]
    return "\n".join(lines)


def write_outputs(result: SimulationResult, robot: str, csv: str | None, plot: str | None) -> list[str]:
    written = []
    if csv:
        Path(csv).write_text(result.csv_text)
        written.append(csv)
    if plot:
        from gen import plot as plot_stage

        plot_stage.errors_and_torques(result, robot, Path(plot))
        written.append(plot)
    return written


# -- command line -----------------------------------------------------------------------


def _vector(text: str) -> list:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a comma-separated list of numbers: {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"non-finite value in {text!r}")
    return values


def assignments(text: str) -> dict:
    """``name=value,name=value`` -> dict, values finite numbers."""
    out = {}
    for item in text.split(","):
        name, sep, value = item.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        if not sep or not name.strip() or not math.isfinite(number):
            raise argparse.ArgumentTypeError(f"expected NAME=NUMBER[,NAME=NUMBER...], got {text!r}")
        out[name.strip()] = number
    return out


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return value


def _positive_vector(text: str) -> list:
    values = _vector(text)
    if not all(v > 0 for v in values):
        raise argparse.ArgumentTypeError(f"every value must be > 0, got {text!r}")
    return values


def add_simulation_options(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("controller")
    g.add_argument("--controller", choices=CONTROLLERS, default="ct_pd")
    g.add_argument("--kp", type=_vector, help="diagonal of Kp, one value or one per joint (default 100)")
    g.add_argument("--kv", type=_vector, help="diagonal of Kv (default 20)")
    g.add_argument("--wn", type=_vector, help="natural frequency (rad/s): kp = wn^2, kv = 2 zeta wn")
    g.add_argument("--zeta", type=_vector, default=[1.0], help="damping ratio with --wn (default 1)")
    g.add_argument("--ki", type=_vector, default=[100.0],
                   help="diagonal of Ki for ct_pid (1/s^3, needs 0 < ki < kp kv) and pid_joint (default 100)")
    g.add_argument("--tau-max", type=_positive_vector, help="torque saturation limits (N m, default none)")
    g.add_argument("--disturbance", type=_vector, default=[0.0],
                   help="constant disturbance torque tau_d, M qdd + N + tau_d = tau (N m, default 0)")
    g.add_argument("--disturbance-amp", type=_vector, help="amplitude of a sinusoidal tau_d (N m)")
    g.add_argument("--disturbance-period", type=_positive, help="period of the sinusoidal tau_d (s)")
    g.add_argument("--ctrl-param", type=assignments, action="append", default=[], metavar="NAME=VALUE[,...]",
                   help="the controller's model differs from the plant's (repeatable): a spec parameter "
                        "(a second parameter set), or a model-error scale mc_ij (entry of M_C) or nc_i "
                        "(row of N_C; 0 = no compensation), e.g. mc_23=1.1")
    g = parser.add_argument_group("reference trajectory")
    g.add_argument("--trajectory", choices=TRAJECTORIES, default="sine")
    g.add_argument("--amplitude", type=_vector, default=[0.1], help="sine amplitude (rad, default 0.1)")
    g.add_argument("--period", type=_positive, default=2.0, help="sine period (s, default 2)")
    g.add_argument("--phase", type=_vector, help="sine phase (rad, default (i-1) pi/2)")
    g.add_argument("--offset", type=_vector, default=[0.0], help="sine offset (rad, default 0)")
    g.add_argument("--q-start", type=_vector, help="quintic start position (default 0)")
    g.add_argument("--q-end", type=_vector, help="quintic end position (default 0.5)")
    g.add_argument("--move-time", type=_positive, default=1.0, help="quintic move duration (s)")
    g = parser.add_argument_group("simulation")
    g.add_argument("--duration", type=_positive, default=5.0, help="simulated time (s, default 5)")
    g.add_argument("--step", type=_positive, default=1e-3, help="RK4 step (s, default 0.001)")
    g.add_argument("--timing", choices=TIMINGS, default="book",
                   help="book: reference held over each step (TRESP); continuous: exact; "
                        "sampled: digital controller with zero-order hold at --sample-period")
    g.add_argument("--sample-period", type=_positive, help="controller period Ts for --timing sampled")
    g.add_argument("--start", choices=("trajectory", "zero"), default="trajectory",
                   help="initial state on the reference (default) or at rest at q = 0")
    g.add_argument("--q0", type=_vector, help="initial positions (overrides --start)")
    g.add_argument("--dq0", type=_vector, help="initial velocities (overrides --start)")
    g.add_argument("--log-every", type=int, default=1, help="log every k-th step (default 1)")


def add_output_options(parser: argparse.ArgumentParser, csv: str | None = None, plot: str | None = None) -> None:
    parser.add_argument("--csv", metavar="F", default=csv, help="write the logged run as CSV")
    parser.add_argument("--plot", metavar="F", default=plot, help="write a PNG of errors and torques")


def options_from_args(args) -> SimulationOptions:
    if args.wn is not None and (args.kp is not None or args.kv is not None):
        raise UsageError("--wn/--zeta and --kp/--kv are alternatives; give one pair")
    if args.wn is not None:
        wn, zeta = args.wn, args.zeta
        if len(zeta) == 1:
            zeta = zeta * len(wn)
        if len(wn) == 1:
            wn = wn * len(zeta)
        kp = [w * w for w in wn]
        kv = [2 * z * w for z, w in zip(zeta, wn)]
    else:
        kp, kv = args.kp or [100.0], args.kv or [20.0]
    if args.sample_period is not None and args.timing != "sampled":
        raise UsageError("--sample-period needs --timing sampled")
    return SimulationOptions(
        controller=args.controller, kp=kp, kv=kv, ki=args.ki, tau_max=args.tau_max,
        disturbance=args.disturbance, disturbance_amp=args.disturbance_amp,
        disturbance_period=args.disturbance_period, trajectory=args.trajectory,
        amplitude=args.amplitude, period=args.period, phase=args.phase, offset=args.offset,
        q_start=args.q_start, q_end=args.q_end, move_time=args.move_time,
        duration=args.duration, step=args.step, timing=args.timing,
        sample_period=args.sample_period, start=args.start, q0=args.q0, dq0=args.dq0,
        log_every=args.log_every, ctrl_params={k: v for d in args.ctrl_param for k, v in d.items()},
    )


def controller_arguments(spec, overrides: dict, with_scales: bool) -> list[str]:
    """``--plant-p`` (nominal) and ``--ctrl-p`` (with ``overrides``) for ctgen_sim, in the
    order of the generated p: the spec's parameters, then, for a ``--model-error`` build,
    the scales of gen/model_error.py (nominal 1)."""
    from gen.model_error import scale_names

    names = [k for k, _ in spec.parameters] + (scale_names(spec.nq) if with_scales else [])
    nominal = [v for _, v in spec.parameters] + [1.0] * (len(names) - len(spec.parameters))
    unknown = sorted(set(overrides) - set(names))
    if unknown:
        known = ", ".join([k for k, _ in spec.parameters] + scale_names(spec.nq))
        raise UsageError(f"--ctrl-param: {spec.name} has no parameter {unknown[0]!r} (known: {known})")
    ctrl = [overrides.get(k, v) for k, v in zip(names, nominal)]
    return ["--plant-p", ",".join(repr(float(v)) for v in nominal), "--ctrl-p", ",".join(repr(float(v)) for v in ctrl)]


def simulate_spec(spec, reference: str, options: SimulationOptions):
    """Generate (cached), build and simulate a loaded spec; return the logged run.

    A controller model of its own (``options.ctrl_params``) needs the parameters as a
    runtime input: the build is generated with ``--symbolic-params``, or with
    ``--model-error`` when a model-error scale is named.
    """
    if not options.ctrl_params:
        return run(pipeline.cached_generated_dir(spec, reference), spec.name, spec.nq, options)
    from gen.model_error import scale_names

    with_scales = bool(set(options.ctrl_params) & set(scale_names(spec.nq)))
    generated = pipeline.cached_generated_dir(spec, reference, symbolic_parameters=True, model_error=with_scales)
    extra = controller_arguments(spec, options.ctrl_params, with_scales)
    return run(generated, spec.name, spec.nq, options, extra)


def run_command(args) -> int:
    from gen.cli import load_spec

    options = options_from_args(args)
    spec = load_spec(args)
    result = simulate_spec(spec, args.spec, options)
    print(summary(spec.name, result, options))
    for path in write_outputs(result, spec.name, args.csv, args.plot):
        print(f"wrote {path}")
    return 0


def demo_command(args) -> int:
    """Example 3.4-1: planar2, kp = 100, kv = 20, T = 2 s, 0.1 rad, 0 to 5 s, h = 1 ms."""
    options = SimulationOptions()
    print("ctgen demo: Lewis et al. Example 3.4-1, PD computed torque on the two-link planar arm")
    spec = spec_stage.load("planar2")
    result = simulate_spec(spec, "planar2", options)
    print(summary(spec.name, result, options))
    for path in write_outputs(result, spec.name, args.csv or "ctgen-demo.csv", args.plot or "ctgen-demo.png"):
        print(f"wrote {path}")
    return 0
