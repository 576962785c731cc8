/*
 * sim_options.h -- the options of one closed-loop run, declared once.
 *
 * CTGEN_SIM_OPTIONS(X) is the table ctgen_sim's parser expands (sim_main.c:
 * the option ids, names, help, value checks and the reference each option
 * belongs to) and ctgen's Python side reads (ctgen.simulate.options: the
 * records of SimulationOptions, their checks, the arguments it passes to
 * ctgen_sim, and ctgen simulate's command line). An option added here exists
 * in all four places; tests/simulate/test_options.py walks the table.
 *
 * One entry per line, in this form (Python reads these lines):
 *
 *   X(ID, "flag", "record.field", KIND, SIZE, SCOPE, "META", "help")
 *
 *   ID     the C name: OPT_<ID>
 *   flag   the option without "--", the same in ctgen_sim and ctgen simulate
 *   field  the field of ctgen.simulate.options.SimulationOptions it sets; ""
 *          for an option the program preparing the run sets (ctgen simulate:
 *          --plant-p from plant.params, --ctrl-p from model.params,
 *          --mujoco-model for --plant mujoco; --csv: Python reads stdout)
 *   KIND   the values: NUMBER (finite), POSITIVE (> 0), NONNEGATIVE (>= 0),
 *          COUNT (an integer >= 1), SEED (an integer in [0, 2^64)), CHOICE
 *          (one of META's "a|b|c", in the order of its C enum), LAW (a law of
 *          the robot's catalog), SWITCH (0 or 1), PATH (a non-empty file name),
 *          BOUND (a number, or inf or -inf)
 *   SIZE   how many: ONE; JOINTS (1, broadcast, or nq); GAINS (as JOINTS, or
 *          1 or 6 task gains x, y, z, rx, ry, rz with a task-space law);
 *          POINT (exactly 3: x, y, z); PARAMS (exactly the robot's np);
 *          THETA (1, broadcast, or the robot's ntheta, 13 per joint)
 *   SCOPE  the references the option is used with, S_ names joined by '|':
 *          joint references S_SINE, S_QUINTIC, S_CSV; the tip's S_LINE,
 *          S_CIRCLE, S_POSE; S_JOINT, S_TASK and S_ANY for all of a kind;
 *          S_ADAPTIVE, S_ROBUST: a joint reference with an adaptive or a robust
 *          law.
 *          An option given outside its scope is an error (a --q-end ignored
 *          under a sine reference is a silent mistake).
 *   META   the metavariable of --help (CHOICE: the choices)
 *   help   one line; units in brackets; the C runtime's default in parentheses
 *
 * Defaults live where the values are used: ctgen_defaults.h (Example
 * 3.4-1), ctgen_sim_config_default, sim_main.c's TASK_DEFAULT_*.
 */
#ifndef CTGEN_SIM_OPTIONS_H
#define CTGEN_SIM_OPTIONS_H

/* The references a run can follow, as bits of an option's scope. */
#define S_SINE 1
#define S_QUINTIC 2
#define S_CSV 4
#define S_LINE 8
#define S_CIRCLE 16
#define S_POSE 32
#define S_JOINT (S_SINE | S_QUINTIC | S_CSV)
#define S_TASK (S_LINE | S_CIRCLE | S_POSE)
#define S_ANY (S_JOINT | S_TASK)
/* Not a reference: the options of the adaptive laws (a joint reference
 * and an adaptive --controller). */
#define S_ADAPTIVE_LAW 64
#define S_ADAPTIVE (S_JOINT | S_ADAPTIVE_LAW)
/* ... and those of the robust laws. */
#define S_ROBUST_LAW 128
#define S_ROBUST (S_JOINT | S_ROBUST_LAW)
/* ... and those of an adaptive law with gains of its own, Lambda and Kd (not
 * an adaptive computed torque, whose gains are kp and kv). */
#define S_LAMBDA_KD_LAW 256
#define S_LAMBDA_KD (S_JOINT | S_LAMBDA_KD_LAW)
#define S_LAWS (S_ADAPTIVE_LAW | S_ROBUST_LAW | S_LAMBDA_KD_LAW)

/* clang-format off */
#define CTGEN_SIM_OPTIONS(X) \
    X(CONTROLLER, "controller", "law.controller", LAW, ONE, S_ANY, "NAME", "control law of the robot's catalog (default ct_pd)") \
    X(KP, "kp", "law.kp", POSITIVE, GAINS, S_ANY, "V", "proportional gains [1/s^2], one per joint or six task gains (default 100)") \
    X(KV, "kv", "law.kv", POSITIVE, GAINS, S_ANY, "V", "derivative gains [1/s], one per joint or six task gains (default 20)") \
    X(KI, "ki", "law.ki", POSITIVE, JOINTS, S_ANY, "V", "integral gains of ct_pid [1/s^3] (0 < ki < kp kv) and pid_joint [N m/(rad s)] (default 100)") \
    X(LAMBDA, "lambda", "adaptation.slope", POSITIVE, JOINTS, S_LAMBDA_KD, "V", "slotine_li: Lambda of s = e' + Lambda e [1/s] (default 10)") \
    X(KD, "kd", "adaptation.kd", POSITIVE, JOINTS, S_LAMBDA_KD, "V", "slotine_li: Kd of tau = Yr theta_hat + Kd s [N m s/rad] (default 10 M_ii at q0, the controller's model)") \
    X(GAMMA, "gamma", "adaptation.gamma", NONNEGATIVE, THETA, S_ADAPTIVE, "V", "adaptive laws: diagonal of Gamma, one or one per entry of theta_hat; 0 holds an entry at the model's value (default 10)") \
    X(THETA_MIN, "theta-min", "adaptation.lower", BOUND, THETA, S_ADAPTIVE, "V", "adaptive laws: lower bounds of theta_hat, kept by projection; -inf for none (default -inf)") \
    X(THETA_MAX, "theta-max", "adaptation.upper", BOUND, THETA, S_ADAPTIVE, "V", "adaptive laws: upper bounds of theta_hat, kept by projection; inf for none (default inf)") \
    X(RHO, "rho", "robust.rho", NONNEGATIVE, ONE, S_ROBUST, "R", "robust laws: the bound on the model error's acceleration |eta| [rad/s^2] (ctgen simulate: computed from --uncertain) (default 0)") \
    X(EPS, "eps", "robust.eps", POSITIVE, ONE, S_ROBUST, "E", "robust laws: the boundary layer of z = B^T P x [rad/s] (default 0.01)") \
    X(TAU_MAX, "tau-max", "law.tau_max", POSITIVE, JOINTS, S_ANY, "V", "torque limits [N m]: every commanded torque saturates there (default none)") \
    X(KP_NULL, "kp-null", "law.kp_null", NONNEGATIVE, JOINTS, S_TASK, "V", "task runs: posture stiffness in the null space [1/s^2] (default 25)") \
    X(KV_NULL, "kv-null", "law.kv_null", NONNEGATIVE, JOINTS, S_TASK, "V", "task runs: posture damping in the null space [1/s] (default 10)") \
    X(DAMPING, "damping", "law.damping", NONNEGATIVE, ONE, S_TASK, "L", "task runs: lambda of the damped least-squares inverse J# (default 0, the exact inverse)") \
    X(TRAJECTORY, "trajectory", "reference.kind", CHOICE, ONE, S_JOINT, "sine|quintic|csv", "joint reference: sine qr_i = offset_i + amplitude_i sin(2 pi t / period + phase_i); quintic rest to rest; csv samples (default sine)") \
    X(AMPLITUDE, "amplitude", "reference.amplitude", NUMBER, JOINTS, S_SINE, "V", "sine amplitudes [rad] (default 0.1)") \
    X(PERIOD, "period", "reference.period", POSITIVE, ONE, S_SINE, "S", "sine period [s] (default 2)") \
    X(PHASE, "phase", "reference.phase", NUMBER, JOINTS, S_SINE, "V", "sine phases [rad] (default (i-1) pi/2)") \
    X(OFFSET, "offset", "reference.offset", NUMBER, JOINTS, S_SINE, "V", "sine offsets [rad] (default 0)") \
    X(Q_START, "q-start", "reference.q_start", NUMBER, JOINTS, S_QUINTIC, "V", "quintic start positions [rad] (default 0)") \
    X(Q_END, "q-end", "reference.q_end", NUMBER, JOINTS, S_QUINTIC, "V", "quintic end positions [rad] (default 0.5)") \
    X(MOVE_TIME, "move-time", "reference.move_time", POSITIVE, ONE, S_QUINTIC | S_LINE | S_POSE, "S", "duration of a quintic, line or pose move [s] (default 1)") \
    X(TRAJECTORY_FILE, "trajectory-file", "reference.file", PATH, ONE, S_CSV, "FILE", "csv: samples t,qr1..,dqr1..,ddqr1.., quintic Hermite between them, held after the last ('-': standard input)") \
    X(TASK_TRAJECTORY, "task-trajectory", "reference.task", CHOICE, ONE, S_TASK, "line|circle|pose", "a Cartesian reference of the tip from its pose at q-rest, for a task-space law: line, circle, pose (line and a slerp turn)") \
    X(Q_REST, "q-rest", "reference.q_rest", NUMBER, JOINTS, S_TASK, "V", "task runs: posture held in the null space, where the reference starts and the run too unless q0 [rad or m] (ctgen_sim: default 0.5; ctgen simulate: a posture of greatest manipulability, printed)") \
    X(TASK_DELTA, "task-delta", "reference.delta", NUMBER, POINT, S_LINE | S_POSE, "V", "line, pose: displacement x,y,z of the tip [m] (default 0.1,0,0)") \
    X(TASK_ROTATE, "task-rotate", "reference.rotate", NUMBER, POINT, S_POSE, "V", "pose: rotation vector of the turn in the base frame [rad], |v| < pi (default 0,0,0.5)") \
    X(RADIUS, "radius", "reference.radius", POSITIVE, ONE, S_CIRCLE, "R", "circle: radius [m] (default 0.05)") \
    X(CIRCLE_PERIOD, "circle-period", "reference.circle_period", POSITIVE, ONE, S_CIRCLE, "S", "circle: time of one turn [s] (default 2)") \
    X(NORMAL, "normal", "reference.normal", NUMBER, POINT, S_CIRCLE, "V", "circle: normal x,y,z of its plane, not zero (default 0,0,1)") \
    X(DURATION, "duration", "timing.duration", POSITIVE, ONE, S_ANY, "S", "simulated time [s]; the run takes round(S / step) steps (default 5)") \
    X(STEP, "step", "timing.step", POSITIVE, ONE, S_ANY, "H", "integration step [s] (default 0.001)") \
    X(TIMING, "timing", "timing.mode", CHOICE, ONE, S_ANY, "continuous|book|sampled", "when the law sees state and reference: continuous, book (reference held over each step, TRESP), sampled (zero-order hold at the sample period) (default book)") \
    X(SAMPLE_PERIOD, "sample-period", "timing.sample_period", POSITIVE, ONE, S_ANY, "TS", "sampled timing: the controller's period [s], an integer multiple of the step (default the step)") \
    X(Q0, "q0", "initial.q", NUMBER, JOINTS, S_ANY, "V", "initial positions [rad or m] (default the reference's at t = 0)") \
    X(DQ0, "dq0", "initial.dq", NUMBER, JOINTS, S_ANY, "V", "initial velocities [rad/s or m/s] (default the reference's at t = 0)") \
    X(DISTURBANCE, "disturbance", "disturbance.constant", NUMBER, JOINTS, S_ANY, "V", "constant disturbance torque tau_d, M qdd + N + tau_d = tau [N m] (default 0)") \
    X(DISTURBANCE_AMP, "disturbance-amp", "disturbance.amplitude", NUMBER, JOINTS, S_ANY, "V", "amplitude of a sinusoidal tau_d [N m], with its period") \
    X(DISTURBANCE_PERIOD, "disturbance-period", "disturbance.period", POSITIVE, ONE, S_ANY, "S", "period of the sinusoidal tau_d [s], with its amplitude") \
    X(NOISE_Q, "noise-q", "noise.q", NONNEGATIVE, JOINTS, S_ANY, "STD", "std of Gaussian noise on the logged q [rad] (default 0)") \
    X(NOISE_DQ, "noise-dq", "noise.dq", NONNEGATIVE, JOINTS, S_ANY, "STD", "std of Gaussian noise on the logged dq [rad/s] (default 0)") \
    X(NOISE_TAU, "noise-tau", "noise.tau", NONNEGATIVE, JOINTS, S_ANY, "STD", "std of Gaussian noise on the logged tau [N m] (default 0)") \
    X(SEED, "seed", "noise.seed", SEED, ONE, S_ANY, "N", "seed of the noise, an integer in [0, 2^64) (default 1)") \
    X(NOISY_FEEDBACK, "noisy-feedback", "noise.feedback", SWITCH, ONE, S_ANY, "0|1", "1: the controller sees the noisy q and dq too (default 0: the true state; only the log is noisy)") \
    X(LOG_EVERY, "log-every", "logging.every", COUNT, ONE, S_ANY, "K", "log a row every K steps (default 1)") \
    X(PLANT_P, "plant-p", "", NUMBER, PARAMS, S_ANY, "V", "the plant's parameters p, exactly np values (default nominal; a robot generated with symbolic parameters)") \
    X(CTRL_P, "ctrl-p", "", NUMBER, PARAMS, S_ANY, "V", "the controller's parameters p, exactly np values (default nominal)") \
    X(MUJOCO_MODEL, "mujoco-model", "", PATH, ONE, S_ANY, "FILE", "MuJoCo's physics as the plant: a binary model (MJB) ctgen prepared (a build with MUJOCO_DIR)") \
    X(CSV, "csv", "", PATH, ONE, S_ANY, "FILE", "the logged run's file, written whole or not at all (default standard output)") \
    X(PRINT_REFERENCE, "print-reference", "", SWITCH, ONE, S_JOINT, "0|1", "1: write the joint reference t,qr..,dqr..,ddqr.. at every logged step instead of running (a --trajectory-file)")
/* clang-format on */

#endif /* CTGEN_SIM_OPTIONS_H */
