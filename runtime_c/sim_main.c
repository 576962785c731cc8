/*
 * sim_main.c -- ctgen_sim, the command-line closed-loop simulator for one
 * bound robot. `ctgen_sim --help` lists the options; README.md describes
 * them. Exit status: 0 success, 1 other runtime failure (I/O, a failing
 * generated function), 2 bad options, 3 simulation diverged.
 *
 * Arguments are parsed in two passes: first every option is matched to
 * its raw text (unknown or value-less options fail here; a repeated
 * option overrides the earlier one), then
 * each value is interpreted and checked. Nothing is written until both
 * passes succeed.
 */
#include <errno.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "ctgen_defaults.h"
#include "ctgen_math.h"
#include "robot_binding.h"
#include "sample_file.h"
#include "task_trajectory.h"
#ifdef CTGEN_WITH_MUJOCO
#include <mujoco/mujoco.h>

#include "mujoco_plant.h"
#endif

#define PROGRAM "ctgen_sim"

enum {
    EXIT_USAGE = 2,
    EXIT_DIVERGED = 3
};

/* Room for one vector option: joints or runtime parameters. */
#define CLI_MAX_VALUES \
    (CTGEN_ROBOT_NP > CTGEN_MAX_NQ ? CTGEN_ROBOT_NP : CTGEN_MAX_NQ)


typedef enum opt_id {
    OPT_T_END, OPT_STEP, OPT_TIMING, OPT_SAMPLE_PERIOD, OPT_CONTROLLER,
    OPT_KP, OPT_KV, OPT_TRAJ, OPT_AMP, OPT_PERIOD, OPT_PHASE, OPT_OFFSET,
    OPT_Q_START, OPT_Q_END, OPT_MOVE_TIME, OPT_Q0, OPT_DQ0, OPT_PLANT_P,
    OPT_CTRL_P, OPT_LOG_EVERY, OPT_CSV, OPT_KI, OPT_TAU_MAX, OPT_DIST,
    OPT_DIST_AMP, OPT_DIST_PERIOD, OPT_NOISE_Q, OPT_NOISE_DQ, OPT_NOISE_TAU,
    OPT_SEED, OPT_NOISY_FEEDBACK, OPT_TRAJ_FILE,
    /* task-space runs (task_trajectory.h) */
    OPT_TASK_TRAJ, OPT_Q_REST, OPT_TASK_DELTA, OPT_TASK_ROTATE, OPT_RADIUS, OPT_CIRCLE_PERIOD,
    OPT_NORMAL, OPT_KP_NULL, OPT_KV_NULL, OPT_DAMPING,
    /* MuJoCo as the plant (mujoco_plant.h) */
    OPT_MUJOCO_MODEL, N_OPTS
} opt_id;

typedef struct option_spec {
    const char *name;   /* without the leading "--" */
    const char *arg;    /* metavariable for --help */
    const char *help;
} option_spec;

/* Indexed by opt_id. */
static const option_spec options[N_OPTS] = {
    {"t-end", "S", "final time [s], > 0 (default 5)"},
    {"step", "H", "RK4 step [s], > 0 (default 0.001)"},
    {"timing", "MODE", "continuous | book | sampled (default book)"},
    {"sample-period", "TS", "controller sample period [s], sampled timing only; an integer multiple of --step (default: the step)"},
    {"controller", "NAME", "torque law (default ct_pd)"},
    {"kp", "V", "proportional gains [1/s^2] (default 100)"},
    {"kv", "V", "derivative gains [1/s] (default 20)"},
    {"traj", "KIND", "sine | quintic (default sine)"},
    {"amp", "V", "sine amplitudes [rad] (default 0.1)"},
    {"period", "S", "sine period [s], > 0 (default 2)"},
    {"phase", "V", "sine phases [rad] (default (i-1)*pi/2)"},
    {"offset", "V", "sine offsets [rad] (default 0)"},
    {"q-start", "V", "quintic start positions [rad] (default 0)"},
    {"q-end", "V", "quintic end positions [rad] (default 0.5)"},
    {"move-time", "S", "quintic move duration [s], > 0 (default 1)"},
    {"q0", "V", "initial positions [rad] (default qr(0))"},
    {"dq0", "V", "initial velocities [rad/s] (default dqr(0))"},
    {"plant-p", "V", "plant parameters, exactly NP values (default nominal; only when NP > 0)"},
    {"ctrl-p", "V", "controller parameters, exactly NP values (default nominal; only when NP > 0)"},
    {"log-every", "K", "log a row every K steps, integer >= 1 (default 1)"},
    {"csv", "FILE", "output file (default stdout)"},
    {"ki", "V", "integral gains of ct_pid [1/s^3] and pid_joint [N m/(rad s)] (default 100)"},
    {"tau-max", "V", "torque limits [N m], > 0: saturate every commanded torque (default none)"},
    {"disturbance", "V", "constant disturbance torque tau_d [N m] (default 0)"},
    {"disturbance-amp", "V", "amplitude of a sinusoidal disturbance [N m] (needs --disturbance-period)"},
    {"disturbance-period", "S", "period of the sinusoidal disturbance [s], > 0"},
    {"noise-q", "V", "std of Gaussian noise on the logged q [rad], >= 0 (default 0)"},
    {"noise-dq", "V", "std of Gaussian noise on the logged dq [rad/s], >= 0 (default 0)"},
    {"noise-tau", "V", "std of Gaussian noise on the logged tau [N m], >= 0 (default 0)"},
    {"seed", "N", "seed of the noise, an integer in [0, 2^64) (default 1)"},
    {"noisy-feedback", "0|1", "1: the controller sees the noisy q and dq too (default 0: the true state)"},
    {"traj-file", "FILE", "--traj csv: samples t,qr1..,dqr1..,ddqr1.. ('-': standard input)"},
    {"task-trajectory", "KIND", "line | circle | pose: a Cartesian reference of the tip for ct_task and osc, from fk(q-rest)"},
    {"q-rest", "V", "task runs: posture held in the null space and start of the reference [rad] (default 0.5)"},
    {"task-delta", "V", "line, pose: displacement of the tip x,y,z [m] (default 0.1,0,0)"},
    {"task-rotate", "V", "pose: rotation vector of the turn, base frame [rad], |v| < pi (default 0,0,0.5)"},
    {"radius", "R", "circle: radius [m], > 0 (default 0.05)"},
    {"circle-period", "S", "circle: time of one turn [s], > 0 (default 2)"},
    {"normal", "V", "circle: normal of its plane x,y,z (default 0,0,1)"},
    {"kp-null", "V", "task runs: posture stiffness in the null space [1/s^2] (default 25)"},
    {"kv-null", "V", "task runs: posture damping in the null space [1/s] (default 10)"},
    {"damping", "L", "task runs: lambda of the damped least-squares inverse, >= 0 (default 0, the exact inverse)"},
    {"mujoco-model", "FILE", "MuJoCo's physics as the plant: a binary model (MJB) ctgen prepared (a build with MUJOCO_DIR)"},
};

/* Defaults of the task-space runs (documented in the table above). */
#define TASK_DEFAULT_Q_REST 0.5
#define TASK_DEFAULT_DELTA_X 0.1
#define TASK_DEFAULT_ROTATE_Z 0.5
#define TASK_DEFAULT_RADIUS 0.05
#define TASK_DEFAULT_CIRCLE_PERIOD 2.0
#define TASK_DEFAULT_KP_NULL 25.0
#define TASK_DEFAULT_KV_NULL 10.0

/* Raw option text from pass one; NULL when not given. */
typedef struct raw_args {
    const char *value[N_OPTS];
} raw_args;

/* Everything pass two derives. */
typedef struct sim_request {
    ctgen_sim_config cfg;
    ctgen_trajectory traj;
    ctgen_gains gains;
    const char *controller;
    const char *csv_path;       /* NULL: stdout */
    int plant_p_given, ctrl_p_given;
    ctgen_real plant_p[CLI_MAX_VALUES];
    ctgen_real ctrl_p[CLI_MAX_VALUES];
    int noisy;                  /* a --noise-* option was given */
    int noisy_feedback;
    ctgen_noise noise;
    ctgen_sample_table samples; /* --traj csv; freed by main */
    /* Task-space runs: the reference is built in run(), from fk(q_rest)
     * with the controller's parameters. */
    int task;
    ctgen_real kp_null[CTGEN_MAX_NQ], kv_null[CTGEN_MAX_NQ], damping;
    ctgen_task_settings task_settings;
    ctgen_real q_rest[CTGEN_MAX_NQ];
    ctgen_task_trajectory task_traj;
    const char *mujoco_model;   /* NULL: the generated fd is the plant */
} sim_request;

/* Print "ctgen_sim: --OPT: message" and return the usage exit status. */
static int option_error(opt_id id, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, PROGRAM ": --%s: ", options[id].name);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    return EXIT_USAGE;
}

static void print_usage(FILE *out)
{
    int i;
    fprintf(out, "usage: " PROGRAM " [--OPTION VALUE]...\n"
                 "Closed-loop simulation of robot '%s' (%d joints, %d runtime parameters);\n"
                 "CSV rows t,q,dq,qr,e,tau. Vector values are comma-separated; a single value\n"
                 "applies to every joint.\n\n",
            ctgen_robot_name(), ctgen_robot_nq(), ctgen_robot_np());
    for (i = 0; i < N_OPTS; ++i) {
        fprintf(out, "  --%s %s\n      %s\n", options[i].name, options[i].arg,
                options[i].help);
    }
    fprintf(out, "\nexit status: 0 success, 1 runtime failure, 2 bad options, 3 diverged\n");
}

static int find_option(const char *name, size_t len)
{
    int i;
    for (i = 0; i < N_OPTS; ++i) {
        if (strlen(options[i].name) == len && strncmp(options[i].name, name, len) == 0) {
            return i;
        }
    }
    return -1;
}

/* Pass one. Accepts "--name value" and "--name=value". Returns 0, or an
 * exit status (EXIT_SUCCESS after --help). */
static int collect_args(int argc, char **argv, raw_args *raw, int *done)
{
    int i;
    *done = 0;
    for (i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *eq, *name, *value;
        size_t len;
        int id;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            print_usage(stdout);
            *done = 1;
            return EXIT_SUCCESS;
        }
        if (strncmp(a, "--", 2) != 0) {
            fprintf(stderr, PROGRAM ": unexpected argument '%s' (options start with --)\n", a);
            return EXIT_USAGE;
        }
        name = a + 2;
        eq = strchr(name, '=');
        len = eq != NULL ? (size_t)(eq - name) : strlen(name);
        id = find_option(name, len);
        if (id < 0) {
            fprintf(stderr, PROGRAM ": unknown option '%.*s' (see --help)\n",
                    (int)(len + 2), a);
            return EXIT_USAGE;
        }
        if (eq != NULL) {
            value = eq + 1;
        } else if (i + 1 < argc) {
            value = argv[++i];
        } else {
            return option_error((opt_id)id, "missing value");
        }
        /* A repeated option overrides the earlier one, as with getopt, so
         * a driver can append overrides to a base argument list. */
        raw->value[id] = value;
    }
    return 0;
}

/* One finite number occupying all of text[0..len). Returns 0 on success. */
static int parse_number(const char *text, size_t len, ctgen_real *out)
{
    char buf[64];
    char *end;
    double v;
    if (len == 0 || len >= sizeof buf) {
        return -1;
    }
    memcpy(buf, text, len);
    buf[len] = '\0';
    errno = 0;
    v = strtod(buf, &end);
    if (end == buf || *end != '\0' || !isfinite(v)) {
        return -1;
    }
    *out = (ctgen_real)v;
    /* A double that overflows float is caught here in float builds. */
    return ctgen_is_finite(*out) ? 0 : -1;
}

static int parse_scalar(const raw_args *raw, opt_id id, ctgen_real *out)
{
    const char *s = raw->value[id];
    if (s == NULL) {
        return 0;
    }
    if (parse_number(s, strlen(s), out) != 0) {
        return option_error(id, "not a finite number: '%s'", s);
    }
    return 0;
}

static int parse_positive(const raw_args *raw, opt_id id, ctgen_real *out)
{
    int rc = parse_scalar(raw, id, out);
    if (rc == 0 && !(*out > 0)) {
        return option_error(id, "must be > 0, got '%s'", raw->value[id]);
    }
    return rc;
}

/* Comma-separated values into out[0..n): exactly n values, or (when
 * broadcast) one value repeated n times. Not given: out untouched. */
static int parse_vector(const raw_args *raw, opt_id id, int n, int broadcast,
                        ctgen_real *out)
{
    const char *s = raw->value[id];
    ctgen_real vals[CLI_MAX_VALUES];
    int count = 0, i;
    if (s == NULL) {
        return 0;
    }
    for (;;) {
        const char *comma = strchr(s, ',');
        const size_t len = comma != NULL ? (size_t)(comma - s) : strlen(s);
        ctgen_real v;
        if (len == 0) {
            return option_error(id, "value %d is empty", count + 1);
        }
        if (parse_number(s, len, &v) != 0) {
            return option_error(id, "value %d is not a finite number: '%.*s'",
                                count + 1, (int)len, s);
        }
        if (count < CLI_MAX_VALUES) {
            vals[count] = v;
        }
        ++count;
        if (comma == NULL) {
            break;
        }
        s = comma + 1;
    }
    if (count == 1 && broadcast) {
        for (i = 0; i < n; ++i) {
            out[i] = vals[0];
        }
        return 0;
    }
    if (count != n) {
        return broadcast
            ? option_error(id, "expected 1 or %d comma-separated values, got %d", n, count)
            : option_error(id, "expected %d comma-separated values, got %d", n, count);
    }
    for (i = 0; i < n; ++i) {
        out[i] = vals[i];
    }
    return 0;
}

static int parse_log_every(const raw_args *raw, long *out)
{
    const char *s = raw->value[OPT_LOG_EVERY];
    char *end;
    long v;
    if (s == NULL) {
        return 0;
    }
    errno = 0;
    v = strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno == ERANGE || v < 1) {
        return option_error(OPT_LOG_EVERY, "expected an integer >= 1, got '%s'", s);
    }
    *out = v;
    return 0;
}

static int parse_timing(const raw_args *raw, ctgen_timing *out)
{
    const char *s = raw->value[OPT_TIMING];
    if (s == NULL) {
        return 0;
    }
    if (strcmp(s, "continuous") == 0) {
        *out = CTGEN_TIMING_CONTINUOUS;
    } else if (strcmp(s, "book") == 0) {
        *out = CTGEN_TIMING_BOOK;
    } else if (strcmp(s, "sampled") == 0) {
        *out = CTGEN_TIMING_SAMPLED;
    } else {
        return option_error(OPT_TIMING, "expected continuous, book or sampled, got '%s'", s);
    }
    return 0;
}

static int parse_controller(const raw_args *raw, const char **out)
{
    const char *s = raw->value[OPT_CONTROLLER];
    int i;
    if (s == NULL) {
        return 0;
    }
    for (i = 0; i < ctgen_robot_controller_count(); ++i) {
        if (strcmp(s, ctgen_robot_controller_name(i)) == 0) {
            *out = ctgen_robot_controller_name(i);
            return 0;
        }
    }
    fprintf(stderr, PROGRAM ": --controller: unknown controller '%s'; known:", s);
    for (i = 0; i < ctgen_robot_controller_count(); ++i) {
        fprintf(stderr, " %s", ctgen_robot_controller_name(i));
    }
    fputc('\n', stderr);
    return EXIT_USAGE;
}

/* Options of one trajectory kind must not be given with the other: a
 * --q-end ignored because --traj was left at sine is a silent mistake. */
static int reject_foreign(const raw_args *raw, const opt_id *ids, int n,
                          const char *kind)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (raw->value[ids[i]] != NULL) {
            return option_error(ids[i], "only used with --traj %s", kind);
        }
    }
    return 0;
}

static int build_sine(const raw_args *raw, int nq, ctgen_trajectory *traj)
{
    static const opt_id quintic_only[] = {OPT_Q_START, OPT_Q_END, OPT_MOVE_TIME};
    ctgen_real amp[CTGEN_MAX_NQ], phase[CTGEN_MAX_NQ], offset[CTGEN_MAX_NQ];
    ctgen_real period = CTGEN_R(CTGEN_DEFAULT_PERIOD);
    int i, rc;
    for (i = 0; i < nq; ++i) {
        amp[i] = CTGEN_R(CTGEN_DEFAULT_AMP);
        phase[i] = (ctgen_real)i * CTGEN_PI / CTGEN_R(2);
        offset[i] = CTGEN_R(CTGEN_DEFAULT_OFFSET);
    }
    if ((rc = reject_foreign(raw, quintic_only, 3, "quintic")) != 0
        || (rc = parse_vector(raw, OPT_AMP, nq, 1, amp)) != 0
        || (rc = parse_positive(raw, OPT_PERIOD, &period)) != 0
        || (rc = parse_vector(raw, OPT_PHASE, nq, 1, phase)) != 0
        || (rc = parse_vector(raw, OPT_OFFSET, nq, 1, offset)) != 0) {
        return rc;
    }
    if (ctgen_trajectory_init_sine(traj, nq, amp, period, phase, offset) != CTGEN_OK) {
        return option_error(OPT_TRAJ, "invalid sine parameters");
    }
    return 0;
}

static int build_quintic(const raw_args *raw, int nq, ctgen_trajectory *traj)
{
    static const opt_id sine_only[] = {OPT_AMP, OPT_PERIOD, OPT_PHASE, OPT_OFFSET};
    ctgen_real q_start[CTGEN_MAX_NQ], q_end[CTGEN_MAX_NQ];
    ctgen_real move_time = CTGEN_R(CTGEN_DEFAULT_MOVE_TIME);
    int i, rc;
    for (i = 0; i < nq; ++i) {
        q_start[i] = CTGEN_R(CTGEN_DEFAULT_Q_START);
        q_end[i] = CTGEN_R(CTGEN_DEFAULT_Q_END);
    }
    if ((rc = reject_foreign(raw, sine_only, 4, "sine")) != 0
        || (rc = parse_vector(raw, OPT_Q_START, nq, 1, q_start)) != 0
        || (rc = parse_vector(raw, OPT_Q_END, nq, 1, q_end)) != 0
        || (rc = parse_positive(raw, OPT_MOVE_TIME, &move_time)) != 0) {
        return rc;
    }
    if (ctgen_trajectory_init_quintic(traj, nq, q_start, q_end, move_time) != CTGEN_OK) {
        return option_error(OPT_TRAJ, "invalid quintic parameters");
    }
    return 0;
}

/* --traj csv --traj-file FILE: the samples, read into req->samples. */
static int build_samples(const raw_args *raw, int nq, sim_request *req)
{
    static const opt_id others[] = {OPT_AMP, OPT_PERIOD, OPT_PHASE, OPT_OFFSET,
                                    OPT_Q_START, OPT_Q_END, OPT_MOVE_TIME};
    char message[512];
    ctgen_samples view;
    int rc;
    if ((rc = reject_foreign(raw, others, 7, "sine or quintic")) != 0) {
        return rc;
    }
    if (raw->value[OPT_TRAJ_FILE] == NULL) {
        return option_error(OPT_TRAJ_FILE, "--traj csv needs --traj-file FILE");
    }
    if (ctgen_sample_table_read(raw->value[OPT_TRAJ_FILE], nq, &req->samples, message,
                                sizeof message) != 0) {
        return option_error(OPT_TRAJ_FILE, "%s", message);
    }
    view = ctgen_sample_table_view(&req->samples);
    if (ctgen_trajectory_init_samples(&req->traj, nq, &view) != CTGEN_OK) {
        return option_error(OPT_TRAJ_FILE, "invalid samples");
    }
    return 0;
}

static int build_trajectory(const raw_args *raw, int nq, sim_request *req)
{
    const char *kind = raw->value[OPT_TRAJ];
    if ((kind == NULL || strcmp(kind, "csv") != 0) && raw->value[OPT_TRAJ_FILE] != NULL) {
        return option_error(OPT_TRAJ_FILE, "only used with --traj csv");
    }
    if (kind == NULL || strcmp(kind, "sine") == 0) {
        return build_sine(raw, nq, &req->traj);
    }
    if (strcmp(kind, "quintic") == 0) {
        return build_quintic(raw, nq, &req->traj);
    }
    if (strcmp(kind, "csv") == 0) {
        return build_samples(raw, nq, req);
    }
    return option_error(OPT_TRAJ, "expected sine, quintic or csv, got '%s'", kind);
}

/* --seed: a decimal integer in [0, 2^64). */
static int parse_seed(const raw_args *raw, uint64_t *out)
{
    const char *s = raw->value[OPT_SEED];
    uint64_t v = 0;
    const char *c;
    if (s == NULL) {
        return 0;
    }
    for (c = s; *c != '\0'; ++c) {
        const uint64_t digit = (uint64_t)(*c - '0');
        if (*c < '0' || *c > '9' || v > (UINT64_MAX - digit) / 10) {
            return option_error(OPT_SEED, "expected an integer in [0, 2^64), got '%s'", s);
        }
        v = 10 * v + digit;
    }
    if (c == s) {
        return option_error(OPT_SEED, "empty");
    }
    *out = v;
    return 0;
}

/* --noise-q/--noise-dq/--noise-tau, --seed, --noisy-feedback. */
static int build_noise(const raw_args *raw, int nq, sim_request *req)
{
    static const opt_id stds[] = {OPT_NOISE_Q, OPT_NOISE_DQ, OPT_NOISE_TAU};
    ctgen_real values[3][CTGEN_MAX_NQ];
    uint64_t seed = 1;
    const char *feedback = raw->value[OPT_NOISY_FEEDBACK];
    int g, i, rc;
    for (g = 0; g < 3; ++g) {
        for (i = 0; i < nq; ++i) {
            values[g][i] = 0;
        }
        if ((rc = parse_vector(raw, stds[g], nq, 1, values[g])) != 0) {
            return rc;
        }
        for (i = 0; i < nq; ++i) {
            if (values[g][i] < 0) {
                return option_error(stds[g], "a standard deviation must be >= 0, got %g",
                                    (double)values[g][i]);
            }
        }
        req->noisy |= raw->value[stds[g]] != NULL;
    }
    if ((rc = parse_seed(raw, &seed)) != 0) {
        return rc;
    }
    if (feedback != NULL && strcmp(feedback, "0") != 0 && strcmp(feedback, "1") != 0) {
        return option_error(OPT_NOISY_FEEDBACK, "expected 0 or 1, got '%s'", feedback);
    }
    req->noisy_feedback = feedback != NULL && strcmp(feedback, "1") == 0;
    if (ctgen_noise_init(&req->noise, nq, seed, values[0], values[1], values[2]) != CTGEN_OK) {
        return option_error(OPT_NOISE_Q, "invalid noise settings");
    }
    return 0;
}

/* Default start: on the trajectory, so the error starts at zero. */
static int build_initial_state(const raw_args *raw, int nq, sim_request *req)
{
    ctgen_reference ref0;
    int i, rc;
    if (ctgen_trajectory_eval(&req->traj, 0, &ref0) != CTGEN_OK) {
        return option_error(OPT_TRAJ, "cannot evaluate the trajectory");
    }
    for (i = 0; i < nq; ++i) {
        req->cfg.q0[i] = ref0.qr[i];
        req->cfg.dq0[i] = ref0.dqr[i];
    }
    if ((rc = parse_vector(raw, OPT_Q0, nq, 1, req->cfg.q0)) != 0
        || (rc = parse_vector(raw, OPT_DQ0, nq, 1, req->cfg.dq0)) != 0) {
        return rc;
    }
    return 0;
}

static int parse_params(const raw_args *raw, opt_id id, ctgen_real *p, int *given)
{
    const int np = ctgen_robot_np();
    if (raw->value[id] == NULL) {
        return 0;
    }
    if (np == 0) {
        return option_error(id, "robot '%s' has no runtime parameters "
                                "(generate it with --symbolic-params)",
                            ctgen_robot_name());
    }
    *given = 1;
    return parse_vector(raw, id, np, 0, p);
}

/* kp and kv: nq joint gains, or for a task law the six task gains. */
static int build_gains(const raw_args *raw, int nq, sim_request *req)
{
    const int n = req->task ? 6 : nq;
    ctgen_gains *gains = &req->gains;
    int i, rc;
    for (i = 0; i < CTGEN_MAX_NQ; ++i) {
        gains->kp[i] = CTGEN_R(CTGEN_DEFAULT_KP);
        gains->kv[i] = CTGEN_R(CTGEN_DEFAULT_KV);
        gains->ki[i] = CTGEN_R(CTGEN_DEFAULT_KI);
        req->kp_null[i] = CTGEN_R(TASK_DEFAULT_KP_NULL);
        req->kv_null[i] = CTGEN_R(TASK_DEFAULT_KV_NULL);
    }
    req->damping = 0;
    if ((rc = parse_vector(raw, OPT_KP, n, 1, gains->kp)) != 0
        || (rc = parse_vector(raw, OPT_KV, n, 1, gains->kv)) != 0
        || (rc = parse_vector(raw, OPT_KI, nq, 1, gains->ki)) != 0
        || (rc = parse_vector(raw, OPT_KP_NULL, nq, 1, req->kp_null)) != 0
        || (rc = parse_vector(raw, OPT_KV_NULL, nq, 1, req->kv_null)) != 0
        || (rc = parse_scalar(raw, OPT_DAMPING, &req->damping)) != 0) {
        return rc;
    }
    if (!(req->damping >= 0)) {
        return option_error(OPT_DAMPING, "must be >= 0, got '%s'", raw->value[OPT_DAMPING]);
    }
    return 0;
}

/* --task-trajectory and its options; the start pose comes later (run). */
static int build_task_settings(const raw_args *raw, int nq, sim_request *req)
{
    static const opt_id joint_only[] = {OPT_TRAJ, OPT_AMP, OPT_PERIOD, OPT_PHASE, OPT_OFFSET,
                                        OPT_Q_START, OPT_Q_END};
    static const opt_id circle_only[] = {OPT_RADIUS, OPT_CIRCLE_PERIOD, OPT_NORMAL};
    static const opt_id path_only[] = {OPT_TASK_DELTA, OPT_MOVE_TIME};
    ctgen_task_settings *ts = &req->task_settings;
    const char *kind = raw->value[OPT_TASK_TRAJ];
    int i, rc;
    for (i = 0; i < nq; ++i) {
        req->q_rest[i] = CTGEN_R(TASK_DEFAULT_Q_REST);
    }
    for (i = 0; i < 3; ++i) {
        ts->delta[i] = i == 0 ? CTGEN_R(TASK_DEFAULT_DELTA_X) : CTGEN_R(0);
        ts->rotation[i] = i == 2 ? CTGEN_R(TASK_DEFAULT_ROTATE_Z) : CTGEN_R(0);
        ts->normal[i] = i == 2 ? CTGEN_R(1) : CTGEN_R(0);
    }
    ts->move_time = CTGEN_R(CTGEN_DEFAULT_MOVE_TIME);
    ts->radius = CTGEN_R(TASK_DEFAULT_RADIUS);
    ts->period = CTGEN_R(TASK_DEFAULT_CIRCLE_PERIOD);
    if (strcmp(kind, "line") == 0 || strcmp(kind, "pose") == 0) {
        ts->kind = kind[0] == 'l' ? CTGEN_TASK_LINE : CTGEN_TASK_POSE;
        if (ts->kind == CTGEN_TASK_LINE) {
            ts->rotation[2] = 0;
            if (raw->value[OPT_TASK_ROTATE] != NULL) {
                return option_error(OPT_TASK_ROTATE, "only used with --task-trajectory pose");
            }
        }
        rc = reject_foreign(raw, circle_only, 3, "circle");
    } else if (strcmp(kind, "circle") == 0) {
        static const opt_id rotate[] = {OPT_TASK_ROTATE};
        ts->kind = CTGEN_TASK_CIRCLE;
        rc = reject_foreign(raw, path_only, 2, "line or pose");
        if (rc == 0) {
            rc = reject_foreign(raw, rotate, 1, "pose");
        }
    } else {
        return option_error(OPT_TASK_TRAJ, "expected line, circle or pose, got '%s'", kind);
    }
    for (i = 0; rc == 0 && i < (int)(sizeof joint_only / sizeof joint_only[0]); ++i) {
        if (raw->value[joint_only[i]] != NULL) {
            rc = option_error(joint_only[i], "not used with --task-trajectory (a joint trajectory option)");
        }
    }
    if (rc != 0
        || (rc = parse_vector(raw, OPT_Q_REST, nq, 1, req->q_rest)) != 0
        || (rc = parse_vector(raw, OPT_TASK_DELTA, 3, 0, ts->delta)) != 0
        || (rc = parse_vector(raw, OPT_TASK_ROTATE, 3, 0, ts->rotation)) != 0
        || (rc = parse_vector(raw, OPT_NORMAL, 3, 0, ts->normal)) != 0
        || (rc = parse_positive(raw, OPT_MOVE_TIME, &ts->move_time)) != 0
        || (rc = parse_positive(raw, OPT_RADIUS, &ts->radius)) != 0
        || (rc = parse_positive(raw, OPT_CIRCLE_PERIOD, &ts->period)) != 0) {
        return rc;
    }
    if (!(ts->rotation[0] * ts->rotation[0] + ts->rotation[1] * ts->rotation[1]
          + ts->rotation[2] * ts->rotation[2] < CTGEN_PI * CTGEN_PI)) {
        return option_error(OPT_TASK_ROTATE, "the angle |v| must be < pi");
    }
    if (ts->normal[0] == 0 && ts->normal[1] == 0 && ts->normal[2] == 0) {
        return option_error(OPT_NORMAL, "must not be zero");
    }
    for (i = 0; i < nq; ++i) {
        req->cfg.q0[i] = req->q_rest[i];
        req->cfg.dq0[i] = 0;
    }
    if ((rc = parse_vector(raw, OPT_Q0, nq, 1, req->cfg.q0)) != 0
        || (rc = parse_vector(raw, OPT_DQ0, nq, 1, req->cfg.dq0)) != 0) {
        return rc;
    }
    return 0;
}

/* A task law needs a Cartesian reference and a joint law a joint one; the
 * options of the other kind are errors. */
static int check_task_options(const raw_args *raw, int task)
{
    static const opt_id task_only[] = {OPT_Q_REST, OPT_TASK_DELTA, OPT_TASK_ROTATE, OPT_RADIUS,
                                       OPT_CIRCLE_PERIOD, OPT_NORMAL, OPT_KP_NULL, OPT_KV_NULL,
                                       OPT_DAMPING};
    int i;
    if (task && raw->value[OPT_TASK_TRAJ] == NULL) {
        return option_error(OPT_CONTROLLER, "'%s' is a task-space law: give --task-trajectory line, circle or pose",
                            raw->value[OPT_CONTROLLER]);
    }
    if (!task && raw->value[OPT_TASK_TRAJ] != NULL) {
        return option_error(OPT_TASK_TRAJ, "needs a task-space --controller (ct_task or osc)");
    }
    for (i = 0; !task && i < (int)(sizeof task_only / sizeof task_only[0]); ++i) {
        if (raw->value[task_only[i]] != NULL) {
            return option_error(task_only[i], "only used with --task-trajectory");
        }
    }
    return 0;
}

/* Step count and sample ratio, with messages naming the option at fault. */
static int check_timing(const raw_args *raw, const ctgen_sim_config *cfg)
{
    ctgen_status st;
    const ctgen_real ratio = cfg->t_end / cfg->step;
    if (!(ratio <= (ctgen_real)CTGEN_MAX_STEPS)) {
        return option_error(OPT_T_END, "t-end / step exceeds %ld steps", CTGEN_MAX_STEPS);
    }
    if (!(ratio >= CTGEN_R(0.5))) {
        return option_error(OPT_T_END, "shorter than half a step");
    }
    if (cfg->timing != CTGEN_TIMING_SAMPLED && raw->value[OPT_SAMPLE_PERIOD] != NULL) {
        return option_error(OPT_SAMPLE_PERIOD, "only used with --timing sampled");
    }
    st = ctgen_sim_check_config(cfg, NULL, NULL);
    if (st == CTGEN_ERR_SAMPLE_PERIOD) {
        return option_error(OPT_SAMPLE_PERIOD,
                            "%.17g s is not a positive integer multiple of the step %.17g s",
                            (double)cfg->sample_period, (double)cfg->step);
    }
    if (st != CTGEN_OK) {
        fprintf(stderr, PROGRAM ": invalid settings: %s\n", ctgen_status_string(st));
        return EXIT_USAGE;
    }
    return 0;
}

/* --tau-max: all limits > 0. */
static int build_saturation(const raw_args *raw, int nq, ctgen_sim_config *cfg)
{
    int i, rc;
    if (raw->value[OPT_TAU_MAX] == NULL) {
        return 0;
    }
    if ((rc = parse_vector(raw, OPT_TAU_MAX, nq, 1, cfg->tau_max)) != 0) {
        return rc;
    }
    for (i = 0; i < nq; ++i) {
        if (!(cfg->tau_max[i] > 0)) {
            return option_error(OPT_TAU_MAX, "limit %d must be > 0, got %g", i + 1,
                                (double)cfg->tau_max[i]);
        }
    }
    /* Joints beyond nq are never clipped, but the check wants them valid. */
    for (i = nq; i < CTGEN_MAX_NQ; ++i) {
        cfg->tau_max[i] = cfg->tau_max[0];
    }
    cfg->saturate = 1;
    return 0;
}

/* --disturbance, --disturbance-amp with --disturbance-period. */
static int build_disturbance(const raw_args *raw, int nq, ctgen_sim_config *cfg)
{
    int rc;
    if ((raw->value[OPT_DIST_AMP] == NULL) != (raw->value[OPT_DIST_PERIOD] == NULL)) {
        return option_error(raw->value[OPT_DIST_AMP] == NULL ? OPT_DIST_PERIOD : OPT_DIST_AMP,
                            "--disturbance-amp and --disturbance-period go together");
    }
    if ((rc = parse_vector(raw, OPT_DIST, nq, 1, cfg->dist_const)) != 0
        || (rc = parse_vector(raw, OPT_DIST_AMP, nq, 1, cfg->dist_amp)) != 0
        || (raw->value[OPT_DIST_PERIOD] != NULL
            && (rc = parse_positive(raw, OPT_DIST_PERIOD, &cfg->dist_period)) != 0)) {
        return rc;
    }
    return 0;
}

static int build_config(const raw_args *raw, ctgen_sim_config *cfg)
{
    int rc;
    ctgen_sim_config_default(cfg);
    if ((rc = parse_positive(raw, OPT_T_END, &cfg->t_end)) != 0
        || (rc = parse_positive(raw, OPT_STEP, &cfg->step)) != 0
        || (rc = parse_timing(raw, &cfg->timing)) != 0
        || (rc = parse_log_every(raw, &cfg->log_every)) != 0) {
        return rc;
    }
    cfg->sample_period = cfg->step;
    if ((rc = parse_positive(raw, OPT_SAMPLE_PERIOD, &cfg->sample_period)) != 0
        || (rc = build_saturation(raw, ctgen_robot_nq(), cfg)) != 0
        || (rc = build_disturbance(raw, ctgen_robot_nq(), cfg)) != 0) {
        return rc;
    }
    return check_timing(raw, cfg);
}

/* --mujoco-model FILE: MuJoCo's physics as the plant, whose parameters are
 * in the model (so no --plant-p); only in a build with MuJoCo. */
static int parse_mujoco_model(const raw_args *raw, sim_request *req)
{
    req->mujoco_model = raw->value[OPT_MUJOCO_MODEL];
    if (req->mujoco_model == NULL) {
        return 0;
    }
#ifndef CTGEN_WITH_MUJOCO
    return option_error(OPT_MUJOCO_MODEL, "this ctgen_sim was built without MuJoCo (make MUJOCO_DIR=...)");
#else
    if (req->mujoco_model[0] == '\0') {
        return option_error(OPT_MUJOCO_MODEL, "empty file name");
    }
    if (raw->value[OPT_PLANT_P] != NULL) {
        return option_error(OPT_PLANT_P, "not used with --mujoco-model (the plant's parameters are in the model)");
    }
    return 0;
#endif
}

/* Pass two: every value interpreted and checked. */
static int build_request(const raw_args *raw, sim_request *req)
{
    const int nq = ctgen_robot_nq();
    int rc;
    memset(req, 0, sizeof *req);
    req->controller = "ct_pd";
    req->csv_path = raw->value[OPT_CSV];
    if (req->csv_path != NULL && req->csv_path[0] == '\0') {
        return option_error(OPT_CSV, "empty file name");
    }
    if ((rc = build_config(raw, &req->cfg)) != 0
        || (rc = parse_controller(raw, &req->controller)) != 0) {
        return rc;
    }
    req->task = ctgen_robot_controller_is_task(req->controller);
    if ((rc = check_task_options(raw, req->task)) != 0
        || (rc = build_gains(raw, nq, req)) != 0
        || (rc = req->task ? build_task_settings(raw, nq, req) : build_trajectory(raw, nq, req)) != 0
        || (rc = build_noise(raw, nq, req)) != 0
        || (rc = req->task ? 0 : build_initial_state(raw, nq, req)) != 0
        || (rc = parse_params(raw, OPT_PLANT_P, req->plant_p, &req->plant_p_given)) != 0
        || (rc = parse_params(raw, OPT_CTRL_P, req->ctrl_p, &req->ctrl_p_given)) != 0
        || (rc = parse_mujoco_model(raw, req)) != 0) {
        return rc;
    }
    return 0;
}

static int setup_robot(const sim_request *req, ctgen_robot *robot,
                       ctgen_controller *ctrl)
{
    ctgen_status st = ctgen_robot_init(robot);
    if (st == CTGEN_OK && req->plant_p_given) {
        st = ctgen_robot_set_plant_params(robot, req->plant_p, ctgen_robot_np());
    }
    if (st == CTGEN_OK && req->ctrl_p_given) {
        st = ctgen_robot_set_ctrl_params(robot, req->ctrl_p, ctgen_robot_np());
    }
    if (st == CTGEN_OK) {
        st = ctgen_robot_controller(robot, req->controller, &req->gains, ctrl);
    }
    if (st == CTGEN_OK) {
        st = ctgen_robot_set_task_gains(robot, req->kp_null, req->kv_null, req->damping);
    }
    if (st != CTGEN_OK) {
        fprintf(stderr, PROGRAM ": cannot set up robot '%s': %s\n",
                ctgen_robot_name(), ctgen_status_string(st));
        return EXIT_USAGE;
    }
    return 0;
}

/* Rows go to "<FILE>.part", renamed to FILE only after a successful run,
 * so a failed run never leaves a plausible-looking partial FILE. */
#define PART_SUFFIX ".part"

typedef struct output {
    FILE *stream;
    const char *path;                  /* NULL: stdout */
    char part_path[FILENAME_MAX + sizeof PART_SUFFIX];
} output;

static int open_output(const char *path, output *out)
{
    out->path = path;
    if (path == NULL) {
        out->stream = stdout;
        return 0;
    }
    if (strlen(path) >= FILENAME_MAX) {
        return option_error(OPT_CSV, "file name too long");
    }
    strcpy(out->part_path, path);
    strcat(out->part_path, PART_SUFFIX);
    out->stream = fopen(out->part_path, "w");
    if (out->stream == NULL) {
        return option_error(OPT_CSV, "cannot write '%s': %s", out->part_path, strerror(errno));
    }
    return 0;
}

/* Close, then publish (ok) or discard (!ok). Returns 0 when all went well. */
static int close_output(output *out, int ok)
{
    int failed;
    if (out->path == NULL) {
        return fflush(stdout) != 0 ? -1 : 0;
    }
    failed = fclose(out->stream) != 0;
    if (ok && !failed && rename(out->part_path, out->path) == 0) {
        return 0;
    }
    remove(out->part_path);
    return ok ? -1 : 0;
}

/* The Cartesian reference from the tip's pose at q_rest (controller parameters). */
static int build_task_trajectory(sim_request *req, ctgen_robot *robot)
{
    ctgen_real p0[3], R0[9];
    if (ctgen_robot_fk(robot, req->q_rest, p0, R0) != 0
        || ctgen_task_trajectory_init(&req->task_traj, &req->task_settings, ctgen_robot_nq(), req->q_rest,
                                      p0, R0) != CTGEN_OK
        || ctgen_trajectory_init_task(&req->traj, &req->task_traj) != CTGEN_OK) {
        return option_error(OPT_TASK_TRAJ, "cannot build the reference from fk(q-rest)");
    }
    return 0;
}

/* The MuJoCo plant of a run, when there is one (closed by run()). */
#ifdef CTGEN_WITH_MUJOCO
typedef ctgen_mujoco_plant mujoco_slot;

/* MuJoCo's warnings are not printed: its default handler writes them to
 * standard output, where the CSV goes, and to a MUJOCO_LOG.TXT in the working
 * folder. The one that matters to a run, an unstable state, ends it as the
 * runtime's divergence does (mujoco_plant.c), with one line. */
static void mujoco_warning(const char *message)
{
    (void)message;
}
#else
typedef struct mujoco_slot {
    int unused;
} mujoco_slot;
#endif

/* --mujoco-model: the plant becomes MuJoCo's physics, loaded into slot. */
static int open_mujoco_plant(const char *path, mujoco_slot *slot, ctgen_plant *plant)
{
#ifdef CTGEN_WITH_MUJOCO
    char message[FILENAME_MAX + 100] = "";
    mju_user_warning = mujoco_warning;
    if (ctgen_mujoco_plant_open(slot, path, ctgen_robot_nq(), message, sizeof message) != CTGEN_OK) {
        return option_error(OPT_MUJOCO_MODEL, "%s", message);
    }
    *plant = ctgen_mujoco_plant_interface(slot);
    return 0;
#else
    (void)path;
    (void)slot;
    (void)plant;
    return option_error(OPT_MUJOCO_MODEL, "this ctgen_sim was built without MuJoCo");
#endif
}

static void close_mujoco_plant(mujoco_slot *slot)
{
#ifdef CTGEN_WITH_MUJOCO
    ctgen_mujoco_plant_close(slot);
#else
    (void)slot;
#endif
}

static int run_with(sim_request *req, mujoco_slot *mujoco)
{
    ctgen_robot robot;
    ctgen_task_logger logger;
    ctgen_controller law, ctrl;
    ctgen_noisy_feedback feedback;
    ctgen_noisy_log noisy_log;
    ctgen_plant plant;
    ctgen_csv_writer writer;
    ctgen_sim_result result;
    ctgen_row_fn row_fn = ctgen_csv_write_row;
    void *row_ctx = &writer;
    output out;
    ctgen_status st;
    int rc;

    memset(&result, 0, sizeof result);
    if ((rc = setup_robot(req, &robot, &law)) != 0) {
        return rc;
    }
    ctrl = law;
    if (req->noisy_feedback
        && ctgen_noisy_controller(&feedback, &law, &req->noise, req->cfg.step, &ctrl) != CTGEN_OK) {
        return option_error(OPT_NOISY_FEEDBACK, "cannot wrap the controller");
    }
    if (req->noisy) {
        noisy_log.noise = &req->noise;
        noisy_log.row_fn = ctgen_csv_write_row;
        noisy_log.row_ctx = &writer;
        row_fn = ctgen_noisy_log_row;
        row_ctx = &noisy_log;
    }
    plant = ctgen_robot_plant(&robot);
    if (req->mujoco_model != NULL && (rc = open_mujoco_plant(req->mujoco_model, mujoco, &plant)) != 0) {
        return rc;
    }
    if (req->task && (rc = build_task_trajectory(req, &robot)) != 0) {
        return rc;
    }
    if ((rc = open_output(req->csv_path, &out)) != 0) {
        return rc;
    }
    logger.fk = ctgen_robot_fk;
    logger.ctx = &robot;
    st = req->task ? ctgen_csv_begin_task(&writer, out.stream, plant.nq, ctgen_task_columns, &logger)
                   : ctgen_csv_begin(&writer, out.stream, plant.nq);
    if (st == CTGEN_OK) {
        st = ctgen_simulate(&req->cfg, &plant, &ctrl, &req->traj,
                            row_fn, row_ctx, &result);
    }
    if (close_output(&out, st == CTGEN_OK) != 0) {
        fprintf(stderr, PROGRAM ": cannot write '%s'\n",
                req->csv_path != NULL ? req->csv_path : "stdout");
        return EXIT_FAILURE;
    }
    if (st == CTGEN_ERR_DIVERGED) {
        fprintf(stderr, PROGRAM ": simulation diverged: the state became non-finite "
                        "in the step from t = %.17g s (step %ld of %ld)\n",
                (double)result.t, result.steps_done + 1, result.steps_total);
        return EXIT_DIVERGED;
    }
    if (st != CTGEN_OK) {
        fprintf(stderr, PROGRAM ": simulation failed after t = %.17g s: %s\n",
                (double)result.t, ctgen_status_string(st));
        return EXIT_FAILURE;
    }
    return EXIT_SUCCESS;
}

static int run(sim_request *req)
{
    mujoco_slot mujoco;
    int rc;
    memset(&mujoco, 0, sizeof mujoco);
    rc = run_with(req, &mujoco);
    close_mujoco_plant(&mujoco);
    return rc;
}

int main(int argc, char **argv)
{
    raw_args raw = {{NULL}};
    sim_request req;
    int done = 0;
    int rc = collect_args(argc, argv, &raw, &done);
    if (rc != 0 || done) {
        return rc;
    }
    rc = build_request(&raw, &req);
    if (rc == 0) {
        rc = run(&req);
    }
    ctgen_sample_table_free(&req.samples);
    return rc;
}
