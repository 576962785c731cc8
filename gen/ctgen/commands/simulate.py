"""Commands, simulate: ``ctgen simulate SPEC [options] [--csv F] [--plot F]``."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import ctgen.spec
from ctgen.codegen.laws import CONTROL_LAWS, DEFAULT_LAW
from ctgen.commands import options
from ctgen.common.errors import UsageError
from ctgen.simulate import mujoco_plant, posture
from ctgen.simulate.closed_loop import (
    MAX_LOG_MB,
    TASK_TRAJECTORIES,
    TIMINGS,
    TRAJECTORIES,
    SimulationOptions,
    limit_violations,
    simulate_spec,
    summary,
    write_outputs,
)
from ctgen.simulate.example import example_3_4_1

HELP = "closed-loop simulation in the C runtime (or with MuJoCo as the plant)"
#: ``--plant`` choices: ctgen's C runtime, or MuJoCo's physics (ctgen.simulate.mujoco_plant).
PLANTS = ("runtime", "mujoco")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    options.add_spec_arguments(parser)
    add_simulation_arguments(parser)
    options.add_outputs(parser)


def add_simulation_arguments(parser: argparse.ArgumentParser) -> None:
    book = example_3_4_1()
    laws = "; ".join(f"{law.name}: {law.law}" for law in CONTROL_LAWS)
    g = parser.add_argument_group("controller")
    g.add_argument("--controller", choices=[law.name for law in CONTROL_LAWS], default=DEFAULT_LAW,
                   help=f"control law (default {DEFAULT_LAW}), e = qr - q, z = integral of e: {laws}")
    g.add_argument("--kp", type=options.vector, help=f"diagonal of Kp, one value or one per joint (default {book.kp:g})")
    g.add_argument("--kv", type=options.vector, help=f"diagonal of Kv (default {book.kv:g})")
    g.add_argument("--wn", type=options.vector, help="natural frequency (rad/s): kp = wn^2, kv = 2 zeta wn")
    g.add_argument("--zeta", type=options.vector, default=[1.0], help="damping ratio with --wn (default 1)")
    g.add_argument("--ki", type=options.vector, default=[book.ki],
                   help=f"diagonal of Ki for ct_pid (1/s^3, needs 0 < ki < kp kv) and pid_joint (default {book.ki:g})")
    g.add_argument("--tau-max", type=options.positive_vector, help="torque saturation limits (N m, default none)")
    g.add_argument("--disturbance", type=options.vector, default=[0.0],
                   help="constant disturbance torque tau_d, M qdd + N + tau_d = tau (N m, default 0)")
    g.add_argument("--disturbance-amp", type=options.vector, help="amplitude of a sinusoidal tau_d (N m)")
    g.add_argument("--disturbance-period", type=options.positive, help="period of the sinusoidal tau_d (s)")
    g.add_argument("--ctrl-param", type=options.assignments, action="append", default=[], metavar="NAME=VALUE[,...]",
                   help="the controller's model differs from the plant's (repeatable): a spec parameter "
                        "(a second parameter set), or a model-error scale mc_ij (entry of M_C) or nc_i "
                        "(row of N_C; 0 = no compensation), e.g. mc_23=1.1")
    g.add_argument("--controller-spec", metavar="SPEC",
                   help="the controller's model is this spec's (e.g. ctgen identify -o's): the same joints and "
                        "kinematics, its own masses, inertias, friction and armature; the plant stays SPEC's")
    g = parser.add_argument_group("plant")
    g.add_argument("--plant-param", type=options.assignments, action="append", default=[], metavar="NAME=VALUE[,...]",
                   help="the simulated plant differs from the controller's model (repeatable): a spec parameter, "
                        "payload ones included (payload_mass, payload_cx, ...); the controller keeps the spec's")
    g.add_argument("--plant-payload", type=options.payload, metavar="MASS[,...]",
                   help="the plant carries this payload, on the spec's payload body (else the last), which the "
                        f"controller does not know (it keeps the spec's payload, or none): {options.PAYLOAD_HELP}")
    g = parser.add_argument_group("reference trajectory")
    g.add_argument("--trajectory", choices=TRAJECTORIES, default="sine",
                   help="sine: qr_i = offset_i + amplitude_i sin(2 pi t / period + phase_i) (default); "
                        "quintic: rest-to-rest from --q-start to --q-end in --move-time; "
                        "csv: the samples of --trajectory-file")
    g.add_argument("--trajectory-file", metavar="F",
                   help="CSV of samples t, qr<i>, dqr<i>, ddqr<i> (what ctgen excite writes), interpolated by "
                        "quintic Hermite and held at the last sample; --duration defaults to its last t")
    g.add_argument("--amplitude", type=options.vector, default=[book.amp], help=f"sine amplitude (rad, default {book.amp:g})")
    g.add_argument("--period", type=options.positive, default=book.period, help=f"sine period (s, default {book.period:g})")
    g.add_argument("--phase", type=options.vector, help="sine phase (rad, default (i-1) pi/2)")
    g.add_argument("--offset", type=options.vector, default=[book.offset], help=f"sine offset (rad, default {book.offset:g})")
    g.add_argument("--q-start", type=options.vector, default=[book.q_start],
                   help=f"quintic start position (default {book.q_start:g})")
    g.add_argument("--q-end", type=options.vector, default=[book.q_end], help=f"quintic end position (default {book.q_end:g})")
    g.add_argument("--move-time", type=options.positive, default=book.move_time,
                   help=f"quintic move duration (s, default {book.move_time:g})")
    g = parser.add_argument_group("task-space reference (ct_task, osc: the tip frame)")
    g.add_argument("--task-trajectory", choices=TASK_TRAJECTORIES,
                   help="a Cartesian reference of the tip from its pose at --q-rest: line (quintic in --move-time), "
                        "circle, pose (line plus a slerp turn); --kp/--kv are then the 6 task gains x, y, z, rx, ry, rz")
    g.add_argument("--q-rest", type=options.vector,
                   help="posture held in the null space, and where the reference starts (rad or m; default: a "
                        "posture of locally greatest manipulability of the tip, searched from "
                        f"{posture.START_ANGLE:g} per joint (inside a joint's range) within a quarter turn of it and "
                        f"{posture.RANGE_FRACTION * 100:g}%% of the joint ranges, a slide without both limits held; "
                        "the summary prints it); the run starts there unless --q0")
    g.add_argument("--task-delta", type=options.vector, help="line, pose: displacement x,y,z of the tip (m, default 0.1,0,0)")
    g.add_argument("--task-rotate", type=options.vector,
                   help="pose: rotation vector of the turn, base frame (rad, |v| < pi, default 0,0,0.5)")
    g.add_argument("--radius", type=options.positive, help="circle: radius (m, default 0.05)")
    g.add_argument("--circle-period", type=options.positive, help="circle: time of one turn (s, default 2)")
    g.add_argument("--normal", type=options.vector, help="circle: normal of its plane (default 0,0,1)")
    g.add_argument("--kp-null", type=options.vector, help="posture stiffness in the null space (1/s^2, default 25)")
    g.add_argument("--kv-null", type=options.vector, help="posture damping in the null space (1/s, default 10)")
    g.add_argument("--damping", type=float, help="lambda of the damped least-squares J# (default 0: the exact inverse)")
    g = parser.add_argument_group("simulation")
    g.add_argument("--duration", type=options.positive,
                   help=f"simulated time (s, default {book.t_end:g}, or a CSV trajectory's last t)")
    g.add_argument("--step", type=options.positive, default=book.step, help=f"RK4 step (s, default {book.step:g})")
    g.add_argument("--timing", choices=TIMINGS, default="book",
                   help="book: reference held over each step (TRESP); continuous: exact; "
                        "sampled: digital controller with zero-order hold at --sample-period")
    g.add_argument("--sample-period", type=options.positive, help="controller period Ts for --timing sampled")
    g.add_argument("--start", choices=("trajectory", "zero"), default="trajectory",
                   help="initial state on the reference (default) or at rest at q = 0")
    g.add_argument("--q0", type=options.vector, help="initial positions (overrides --start)")
    g.add_argument("--dq0", type=options.vector, help="initial velocities (overrides --start)")
    g.add_argument("--log-every", type=options.positive_int, default=1, help="log every k-th step (default 1)")
    g = parser.add_argument_group("measurement noise")
    g.add_argument("--noise-q", type=options.vector, metavar="STD",
                   help="std of Gaussian noise on the logged q (rad; one value or one per joint)")
    g.add_argument("--noise-dq", type=options.vector, metavar="STD", help="std of noise on the logged dq (rad/s)")
    g.add_argument("--noise-tau", type=options.vector, metavar="STD", help="std of noise on the logged tau (N m)")
    g.add_argument("--seed", type=int, default=1, help="seed of the noise (integer in [0, 2^64), default 1)")
    g.add_argument("--noisy-feedback", action="store_true",
                   help="the controller sees the noisy q and dq too (default: the loop runs on the true state)")
    g.add_argument("--large-output", action="store_true",
                   help=f"allow a logged run larger than {MAX_LOG_MB:g} MB (it is held in memory)")
    g.add_argument("--plant", choices=PLANTS, default="runtime",
                   help="runtime: the arm integrated by the C runtime (default); mujoco: MuJoCo's physics "
                        "as the plant, the generated controller called at every integrator stage "
                        "(needs pip install 'ctgen[mujoco]')")
    g.add_argument("--mujoco-integrator", choices=tuple(mujoco_plant.INTEGRATORS),
                   help="MuJoCo's integrator with --plant mujoco (default rk4, the runtime's)")


def simulation_options(args) -> SimulationOptions:
    """The SimulationOptions the command line gives."""
    if args.wn is not None and (args.kp is not None or args.kv is not None):
        raise UsageError("--wn/--zeta and --kp/--kv are alternatives; give one pair")
    defaults = SimulationOptions()
    if args.wn is not None:
        wn, zeta = args.wn, args.zeta
        if len(zeta) == 1:
            zeta = zeta * len(wn)
        if len(wn) == 1:
            wn = wn * len(zeta)
        kp = [w * w for w in wn]
        kv = [2 * z * w for z, w in zip(zeta, wn)]
    else:
        kp, kv = args.kp or defaults.kp, args.kv or defaults.kv
    if args.sample_period is not None and args.timing != "sampled":
        raise UsageError("--sample-period needs --timing sampled")
    duration = args.duration if args.duration is not None or args.trajectory == "csv" else defaults.duration
    return SimulationOptions(
        controller=args.controller, kp=kp, kv=kv, ki=args.ki, tau_max=args.tau_max,
        disturbance=args.disturbance, disturbance_amp=args.disturbance_amp,
        disturbance_period=args.disturbance_period, trajectory=args.trajectory,
        amplitude=args.amplitude, period=args.period, phase=args.phase, offset=args.offset,
        q_start=args.q_start, q_end=args.q_end, move_time=args.move_time,
        duration=duration, step=args.step, timing=args.timing,
        sample_period=args.sample_period, start=args.start, q0=args.q0, dq0=args.dq0,
        log_every=args.log_every, ctrl_params=options.merged(args.ctrl_param),
        plant_params=options.merged(args.plant_param), plant_payload=args.plant_payload,
        trajectory_file=args.trajectory_file, noise_q=args.noise_q, noise_dq=args.noise_dq, noise_tau=args.noise_tau,
        seed=args.seed, noisy_feedback=args.noisy_feedback, large_output=args.large_output,
        task_trajectory=args.task_trajectory, q_rest=args.q_rest, task_delta=args.task_delta,
        task_rotate=args.task_rotate, radius=args.radius, circle_period=args.circle_period, normal=args.normal,
        kp_null=args.kp_null, kv_null=args.kv_null, damping=args.damping,
    )


def run(args) -> int:
    options.check_outputs(args)
    settings = simulation_options(args)
    if args.plant != "mujoco" and args.mujoco_integrator is not None:
        raise UsageError("--mujoco-integrator needs --plant mujoco")
    spec = options.load_spec(args)
    if args.controller_spec is not None:
        settings = replace(settings, controller_spec=ctgen.spec.load(args.controller_spec))
    if args.plant == "mujoco":
        integrator = args.mujoco_integrator or "rk4"
        result = mujoco_plant.simulate(spec, settings, integrator)
        print(summary(spec, result, settings, mujoco_plant.plant_label(integrator)))
    else:
        result = simulate_spec(spec, settings)
        print(summary(spec, result, settings))
    for line in limit_violations(spec, result):
        print(f"ctgen simulate: warning: {line}", file=sys.stderr)
    for path in write_outputs(result, spec.name, args.csv, args.plot):
        print(f"wrote {path}")
    return 0
