/*
 * sim_main.c -- ctgen_sim, the command-line closed-loop simulator for one
 * bound robot. `ctgen_sim --help` lists the options, which are declared once
 * in sim_options.h; README.md describes them. Exit status: 0 success, 1 other
 * runtime failure (I/O, a failing generated function), 2 bad options, 3
 * simulation diverged.
 *
 * Arguments are parsed in two passes: first every option is matched to
 * its raw text (unknown or value-less options fail here; a repeated
 * option overrides the earlier one), then each value is interpreted and
 * checked by its entry of the table (kind, size, scope), and the options
 * are checked against each other. Nothing is written until both passes
 * succeed.
 */
#include <errno.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "ctgen_defaults.h"
#include "ctgen_math.h"
#include "robot_binding.h"
#include "sample_file.h"
#include "sim_options.h"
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

/* Room for one vector option: joints, runtime parameters or theta_hat. */
#define CLI_MAX_OF(a, b) ((a) > (b) ? (a) : (b))
#define CLI_MAX_VALUES CLI_MAX_OF(CLI_MAX_OF(CTGEN_ROBOT_NP, CTGEN_ROBOT_NTHETA), CTGEN_MAX_NQ)

/* The KIND and SIZE columns of sim_options.h. */
typedef enum value_kind {
    NUMBER, POSITIVE, NONNEGATIVE, COUNT, SEED, CHOICE, LAW, SWITCH, PATH, BOUND
} value_kind;
typedef enum value_size {
    ONE, JOINTS, GAINS, POINT, PARAMS, THETA
} value_size;

typedef enum opt_id {
#define X(id, flag, field, kind, size, scope, meta, help) OPT_##id,
    CTGEN_SIM_OPTIONS(X)
#undef X
    N_OPTS
} opt_id;

typedef struct option_spec {
    const char *name;   /* without the leading "--" */
    value_kind kind;
    value_size size;
    int scope;          /* S_ bits: the references it is used with */
    const char *arg;    /* metavariable for --help; a CHOICE's choices */
    const char *help;
} option_spec;

/* Indexed by opt_id. */
static const option_spec options[N_OPTS] = {
#define X(id, flag, field, kind, size, scope, meta, help) {flag, kind, size, scope, meta, help},
    CTGEN_SIM_OPTIONS(X)
#undef X
};

/* Defaults of the task-space runs (documented in the table). */
#define TASK_DEFAULT_Q_REST 0.5
#define TASK_DEFAULT_DELTA_X 0.1
#define TASK_DEFAULT_ROTATE_Z 0.5
#define TASK_DEFAULT_RADIUS 0.05
#define TASK_DEFAULT_CIRCLE_PERIOD 2.0
#define TASK_DEFAULT_KP_NULL 25.0
#define TASK_DEFAULT_KV_NULL 10.0

/* The adaptive laws' header columns: s<i> and theta_hat.<name>. */
#define STATE_NAME_MAX 48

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
    ctgen_sample_table samples; /* --trajectory csv; freed by main */
    /* Task-space runs: the reference is built in run(), from fk(q_rest)
     * with the controller's parameters. */
    int task;
    int scope;                  /* the S_ bit of the run's reference */
    ctgen_real kp_null[CTGEN_MAX_NQ], kv_null[CTGEN_MAX_NQ], damping;
    ctgen_task_settings task_settings;
    ctgen_real q_rest[CTGEN_MAX_NQ];
    ctgen_task_trajectory task_traj;
    const char *mujoco_model;   /* NULL: the generated fd is the plant */
    /* Adaptive laws: their settings; kd from the model when not given. */
    int adaptive;
    int kd_given;
    int adaptive_ct;            /* an adaptive computed torque: kp, kv; no Lambda, Kd, s */
    ctgen_adaptation adaptation;
    /* Robust laws: rho and eps. */
    int robust;
    ctgen_real rho, eps;
    /* --print-reference: the reference instead of a run. */
    int print_reference;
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
                 "CSV rows t,q,dq,qr,e,tau (adaptive laws: then s (slotine_li), theta_hat). Vector values are\n"
                 "comma-separated; a single value\n"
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

/* -- values, by the table's KIND and SIZE -------------------------------- */

/* One finite number occupying all of text[0..len), or for a BOUND also
 * inf or -inf. Returns 0 on success. */
static int parse_number(const char *text, size_t len, int bound, ctgen_real *out)
{
    char buf[64];
    char *end;
    double v;
    if (len == 0 || len >= sizeof buf) {
        return -1;
    }
    memcpy(buf, text, len);
    buf[len] = '\0';
    if (bound && (strcmp(buf, "inf") == 0 || strcmp(buf, "-inf") == 0)) {
        *out = buf[0] == '-' ? -CTGEN_INFINITY : CTGEN_INFINITY;
        return 0;
    }
    errno = 0;
    v = strtod(buf, &end);
    if (end == buf || *end != '\0' || !isfinite(v)) {
        return -1;
    }
    *out = (ctgen_real)v;
    /* A double that overflows float is caught here in float builds. */
    return ctgen_is_finite(*out) ? 0 : -1;
}

/* How many values an option of this SIZE takes in this run; *broadcast:
 * whether one value may stand for all. */
static int size_count(value_size size, int task, int *broadcast)
{
    *broadcast = size == JOINTS || size == GAINS || size == THETA;
    switch (size) {
    case ONE:
        return 1;
    case JOINTS:
        return ctgen_robot_nq();
    case GAINS:
        return task ? 6 : ctgen_robot_nq();
    case POINT:
        return 3;
    case PARAMS:
        return ctgen_robot_np();
    case THETA:
        return ctgen_robot_ntheta();
    }
    return 1;
}

/* The sign rule of the option's KIND; 0 when v keeps it. */
static int sign_problem(opt_id id, int index, ctgen_real v)
{
    const value_kind kind = options[id].kind;
    if (kind == POSITIVE && !(v > 0)) {
        return option_error(id, "value %d must be > 0, got %.17g", index + 1, (double)v);
    }
    if (kind == NONNEGATIVE && !(v >= 0)) {
        return option_error(id, "value %d must be >= 0, got %.17g", index + 1, (double)v);
    }
    return 0;
}

/* The numbers of a NUMBER, POSITIVE or NONNEGATIVE option into out (its
 * size_count of them, one broadcast where the size allows). Not given: out
 * untouched. */
static int parse_reals(const raw_args *raw, opt_id id, int task, ctgen_real *out)
{
    const char *s = raw->value[id];
    ctgen_real vals[CLI_MAX_VALUES];
    int broadcast;
    const int n = size_count(options[id].size, task, &broadcast);
    int count = 0, i, rc;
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
        if (parse_number(s, len, options[id].kind == BOUND, &v) != 0) {
            return option_error(id, options[id].kind == BOUND ? "value %d is not a number, inf or -inf: '%.*s'"
                                                              : "value %d is not a finite number: '%.*s'",
                                count + 1, (int)len, s);
        }
        if ((rc = sign_problem(id, count, v)) != 0) {
            return rc;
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

/* A CHOICE or SWITCH: the index of the value among the '|'-separated
 * choices of the table's META, which for a CHOICE is the order of its C
 * enum. Not given: out untouched. */
static int parse_choice(const raw_args *raw, opt_id id, int *out)
{
    const char *s = raw->value[id];
    const char *choice = options[id].arg;
    const size_t len = s != NULL ? strlen(s) : 0;
    int index = 0;
    if (s == NULL) {
        return 0;
    }
    for (;;) {
        const char *bar = strchr(choice, '|');
        const size_t n = bar != NULL ? (size_t)(bar - choice) : strlen(choice);
        if (n == len && strncmp(choice, s, n) == 0) {
            *out = index;
            return 0;
        }
        if (bar == NULL) {
            break;
        }
        choice = bar + 1;
        ++index;
    }
    return option_error(id, "expected one of %s, got '%s'", options[id].arg, s);
}

/* A COUNT: a decimal integer >= 1. */
static int parse_count(const raw_args *raw, opt_id id, long *out)
{
    const char *s = raw->value[id];
    char *end;
    long v;
    if (s == NULL) {
        return 0;
    }
    errno = 0;
    v = strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno == ERANGE || v < 1) {
        return option_error(id, "expected an integer >= 1, got '%s'", s);
    }
    *out = v;
    return 0;
}

/* A SEED: a decimal integer in [0, 2^64). */
static int parse_seed(const raw_args *raw, opt_id id, uint64_t *out)
{
    const char *s = raw->value[id];
    uint64_t v = 0;
    const char *c;
    if (s == NULL) {
        return 0;
    }
    for (c = s; *c != '\0'; ++c) {
        const uint64_t digit = (uint64_t)(*c - '0');
        if (*c < '0' || *c > '9' || v > (UINT64_MAX - digit) / 10) {
            return option_error(id, "expected an integer in [0, 2^64), got '%s'", s);
        }
        v = 10 * v + digit;
    }
    if (c == s) {
        return option_error(id, "empty");
    }
    *out = v;
    return 0;
}

/* A PATH: a non-empty file name. Not given: out untouched. */
static int parse_file(const raw_args *raw, opt_id id, const char **out)
{
    const char *s = raw->value[id];
    if (s == NULL) {
        return 0;
    }
    if (s[0] == '\0') {
        return option_error(id, "empty file name");
    }
    *out = s;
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

/* -- scopes: which reference an option belongs to ------------------------ */

/* The references of a scope's bits, as the options that choose them:
 * "--trajectory quintic or --task-trajectory line or pose". */
static void scope_text(int scope, char *out, size_t size)
{
    static const char *const names[] = {"sine", "quintic", "csv", "line", "circle", "pose"};
    size_t used = 0;
    int part, bit;
    out[0] = '\0';
    if (scope == S_ADAPTIVE || scope == S_ROBUST || scope == S_LAMBDA_KD) {
        snprintf(out, size, scope == S_ADAPTIVE ? "an adaptive law (--controller slotine_li or adaptive_ct)"
                            : scope == S_ROBUST ? "a robust law (--controller robust_ct)"
                                                : "an adaptive law of gains Lambda and Kd (--controller slotine_li)");
        return;
    }
    if (scope == S_JOINT || scope == S_TASK) {
        snprintf(out, size, scope == S_JOINT ? "a joint-space law (not with --task-trajectory)"
                                             : "--task-trajectory (a task-space law)");
        return;
    }
    for (part = 0; part < 2; ++part) {
        int first = 1, last = -1;
        for (bit = 3 * part; bit < 3 * part + 3; ++bit) {
            last = (scope >> bit) & 1 ? bit : last;
        }
        for (bit = 3 * part; bit < 3 * part + 3 && used < size; ++bit) {
            if (!((scope >> bit) & 1)) {
                continue;
            }
            used += (size_t)snprintf(out + used, size - used, "%s%s%s",
                                     first ? (used > 0 ? " or " : "") : (bit == last ? " or " : ", "),
                                     first ? (part == 0 ? "--trajectory " : "--task-trajectory ") : "",
                                     names[bit]);
            first = 0;
        }
    }
}

/* The run's reference as a scope bit: --trajectory's (default sine) for a
 * joint law, --task-trajectory's for a task law; with S_ADAPTIVE_LAW for an
 * adaptive law (and S_LAMBDA_KD_LAW unless it is an adaptive computed
 * torque), S_ROBUST_LAW for a robust law. */
static int run_scope(const raw_args *raw, int task, int adaptive, int computed_torque, int robust)
{
    int index = 0;
    const opt_id kind = task ? OPT_TASK_TRAJECTORY : OPT_TRAJECTORY;
    if (parse_choice(raw, kind, &index) != 0) {
        return -1;
    }
    return (1 << (index + (task ? 3 : 0))) | (adaptive ? S_ADAPTIVE_LAW : 0)
           | (adaptive && !computed_torque ? S_LAMBDA_KD_LAW : 0) | (robust ? S_ROBUST_LAW : 0);
}

/* Whether an option of this scope is used in a run of that one: its
 * reference, and the run's kind of law if the option is one kind's. */
static int in_scope(int option_scope, int run)
{
    return (option_scope & run & S_ANY) != 0
           && (!(option_scope & S_LAWS) || (option_scope & run & S_LAWS) != 0);
}

/* Every option given is used with the run's reference (the table's scope). */
static int check_scopes(const raw_args *raw, int scope)
{
    char text[160];
    int i;
    for (i = 0; i < N_OPTS; ++i) {
        if (raw->value[i] != NULL && !in_scope(options[i].scope, scope)) {
            scope_text(options[i].scope, text, sizeof text);
            return option_error((opt_id)i, "only used with %s", text);
        }
    }
    return 0;
}

/* -- pass two: the run's settings ---------------------------------------- */

static int build_sine(const raw_args *raw, int nq, ctgen_trajectory *traj)
{
    ctgen_real amp[CTGEN_MAX_NQ], phase[CTGEN_MAX_NQ], offset[CTGEN_MAX_NQ];
    ctgen_real period = CTGEN_R(CTGEN_DEFAULT_PERIOD);
    int i, rc;
    for (i = 0; i < nq; ++i) {
        amp[i] = CTGEN_R(CTGEN_DEFAULT_AMP);
        phase[i] = (ctgen_real)i * CTGEN_PI / CTGEN_R(2);
        offset[i] = CTGEN_R(CTGEN_DEFAULT_OFFSET);
    }
    if ((rc = parse_reals(raw, OPT_AMPLITUDE, 0, amp)) != 0
        || (rc = parse_reals(raw, OPT_PERIOD, 0, &period)) != 0
        || (rc = parse_reals(raw, OPT_PHASE, 0, phase)) != 0
        || (rc = parse_reals(raw, OPT_OFFSET, 0, offset)) != 0) {
        return rc;
    }
    if (ctgen_trajectory_init_sine(traj, nq, amp, period, phase, offset) != CTGEN_OK) {
        return option_error(OPT_TRAJECTORY, "invalid sine parameters");
    }
    return 0;
}

static int build_quintic(const raw_args *raw, int nq, ctgen_trajectory *traj)
{
    ctgen_real q_start[CTGEN_MAX_NQ], q_end[CTGEN_MAX_NQ];
    ctgen_real move_time = CTGEN_R(CTGEN_DEFAULT_MOVE_TIME);
    int i, rc;
    for (i = 0; i < nq; ++i) {
        q_start[i] = CTGEN_R(CTGEN_DEFAULT_Q_START);
        q_end[i] = CTGEN_R(CTGEN_DEFAULT_Q_END);
    }
    if ((rc = parse_reals(raw, OPT_Q_START, 0, q_start)) != 0
        || (rc = parse_reals(raw, OPT_Q_END, 0, q_end)) != 0
        || (rc = parse_reals(raw, OPT_MOVE_TIME, 0, &move_time)) != 0) {
        return rc;
    }
    if (ctgen_trajectory_init_quintic(traj, nq, q_start, q_end, move_time) != CTGEN_OK) {
        return option_error(OPT_TRAJECTORY, "invalid quintic parameters");
    }
    return 0;
}

/* --trajectory csv --trajectory-file FILE: the samples, read into req->samples. */
static int build_samples(const raw_args *raw, int nq, sim_request *req)
{
    char message[512];
    const char *path = NULL;
    ctgen_samples view;
    int rc;
    if ((rc = parse_file(raw, OPT_TRAJECTORY_FILE, &path)) != 0) {
        return rc;
    }
    if (path == NULL) {
        return option_error(OPT_TRAJECTORY_FILE, "--trajectory csv needs --trajectory-file FILE");
    }
    if (ctgen_sample_table_read(path, nq, &req->samples, message, sizeof message) != 0) {
        return option_error(OPT_TRAJECTORY_FILE, "%s", message);
    }
    view = ctgen_sample_table_view(&req->samples);
    if (ctgen_trajectory_init_samples(&req->traj, nq, &view) != CTGEN_OK) {
        return option_error(OPT_TRAJECTORY_FILE, "invalid samples");
    }
    return 0;
}

static int build_trajectory(const raw_args *raw, int nq, sim_request *req)
{
    switch (req->scope & S_ANY) { /* the reference's bit, without the law's */
    case S_QUINTIC:
        return build_quintic(raw, nq, &req->traj);
    case S_CSV:
        return build_samples(raw, nq, req);
    default:
        return build_sine(raw, nq, &req->traj);
    }
}

/* --noise-q/--noise-dq/--noise-tau, --seed, --noisy-feedback. */
static int build_noise(const raw_args *raw, int nq, sim_request *req)
{
    static const opt_id stds[] = {OPT_NOISE_Q, OPT_NOISE_DQ, OPT_NOISE_TAU};
    ctgen_real values[3][CTGEN_MAX_NQ];
    uint64_t seed = 1;
    int g, i, rc;
    for (g = 0; g < 3; ++g) {
        for (i = 0; i < nq; ++i) {
            values[g][i] = 0;
        }
        if ((rc = parse_reals(raw, stds[g], 0, values[g])) != 0) {
            return rc;
        }
        req->noisy |= raw->value[stds[g]] != NULL;
    }
    if ((rc = parse_seed(raw, OPT_SEED, &seed)) != 0
        || (rc = parse_choice(raw, OPT_NOISY_FEEDBACK, &req->noisy_feedback)) != 0) {
        return rc;
    }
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
        return option_error(OPT_TRAJECTORY, "cannot evaluate the trajectory");
    }
    for (i = 0; i < nq; ++i) {
        req->cfg.q0[i] = ref0.qr[i];
        req->cfg.dq0[i] = ref0.dqr[i];
    }
    if ((rc = parse_reals(raw, OPT_Q0, 0, req->cfg.q0)) != 0
        || (rc = parse_reals(raw, OPT_DQ0, 0, req->cfg.dq0)) != 0) {
        return rc;
    }
    return 0;
}

static int parse_params(const raw_args *raw, opt_id id, ctgen_real *p, int *given)
{
    if (raw->value[id] == NULL) {
        return 0;
    }
    if (ctgen_robot_np() == 0) {
        return option_error(id, "robot '%s' has no runtime parameters "
                                "(generate it with --symbolic-params)",
                            ctgen_robot_name());
    }
    *given = 1;
    return parse_reals(raw, id, 0, p);
}

/* kp and kv: nq joint gains, or for a task law the six task gains. */
static int build_gains(const raw_args *raw, sim_request *req)
{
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
    if ((rc = parse_reals(raw, OPT_KP, req->task, gains->kp)) != 0
        || (rc = parse_reals(raw, OPT_KV, req->task, gains->kv)) != 0
        || (rc = parse_reals(raw, OPT_KI, req->task, gains->ki)) != 0
        || (rc = parse_reals(raw, OPT_KP_NULL, req->task, req->kp_null)) != 0
        || (rc = parse_reals(raw, OPT_KV_NULL, req->task, req->kv_null)) != 0
        || (rc = parse_reals(raw, OPT_DAMPING, req->task, &req->damping)) != 0) {
        return rc;
    }
    return 0;
}

/* An adaptive computed torque's default Gamma of entry i: CT_GAMMA times
 * CT_LENGTH^(2 k), its unit kg m^k (ctgen_defaults.h). */
static ctgen_real unit_scaled_gamma(int i)
{
#if CTGEN_ROBOT_NTHETA > 0
    static const int powers[CTGEN_ROBOT_NTHETA] = CTGEN_UC(_THETA_LENGTH_POWERS);
    ctgen_real gamma = CTGEN_R(CTGEN_ADAPTIVE_DEFAULT_CT_GAMMA);
    int k;
    for (k = 0; k < 2 * powers[i]; ++k) {
        gamma *= CTGEN_R(CTGEN_ADAPTIVE_DEFAULT_CT_LENGTH);
    }
    return gamma;
#else
    (void)i;
    return 0;
#endif
}

/* --lambda, --kd, --gamma, --theta-min, --theta-max of an adaptive law;
 * without --kd, setup_robot scales it by the model's inertia at q0. */
static int build_adaptation(const raw_args *raw, sim_request *req)
{
    ctgen_adaptation *a = &req->adaptation;
    int i, rc;
    for (i = 0; i < CTGEN_MAX_NQ; ++i) {
        a->lambda[i] = CTGEN_R(CTGEN_ADAPTIVE_DEFAULT_LAMBDA);
        a->kd[i] = 0;
    }
    for (i = 0; i < CTGEN_AT_LEAST_1(CTGEN_ROBOT_NTHETA); ++i) {
        a->gamma[i] = req->adaptive_ct ? unit_scaled_gamma(i) : CTGEN_R(CTGEN_ADAPTIVE_DEFAULT_GAMMA);
        a->lower[i] = -CTGEN_INFINITY;
        a->upper[i] = CTGEN_INFINITY;
    }
    req->kd_given = raw->value[OPT_KD] != NULL;
    if ((rc = parse_reals(raw, OPT_LAMBDA, 0, a->lambda)) != 0
        || (rc = parse_reals(raw, OPT_KD, 0, a->kd)) != 0
        || (rc = parse_reals(raw, OPT_GAMMA, 0, a->gamma)) != 0
        || (rc = parse_reals(raw, OPT_THETA_MIN, 0, a->lower)) != 0
        || (rc = parse_reals(raw, OPT_THETA_MAX, 0, a->upper)) != 0) {
        return rc;
    }
    for (i = 0; i < ctgen_robot_ntheta(); ++i) {
        if (!(a->lower[i] <= a->upper[i])) {
            return option_error(OPT_THETA_MIN, "value %d (%s) is above --theta-max's, %.17g > %.17g", i + 1,
                                ctgen_robot_theta_name(i), (double)a->lower[i], (double)a->upper[i]);
        }
    }
    return 0;
}

/* --rho and --eps of a robust law. */
static int build_robust(const raw_args *raw, sim_request *req)
{
    int rc;
    req->rho = 0;
    req->eps = CTGEN_R(CTGEN_ROBUST_DEFAULT_EPS);
    if ((rc = parse_reals(raw, OPT_RHO, 0, &req->rho)) != 0
        || (rc = parse_reals(raw, OPT_EPS, 0, &req->eps)) != 0) {
        return rc;
    }
    return 0;
}

/* --task-trajectory and its options; the start pose comes later (run). */
static int build_task_settings(const raw_args *raw, int nq, sim_request *req)
{
    ctgen_task_settings *ts = &req->task_settings;
    int i, rc;
    for (i = 0; i < nq; ++i) {
        req->q_rest[i] = CTGEN_R(TASK_DEFAULT_Q_REST);
    }
    for (i = 0; i < 3; ++i) {
        ts->delta[i] = i == 0 ? CTGEN_R(TASK_DEFAULT_DELTA_X) : CTGEN_R(0);
        ts->rotation[i] = i == 2 && (req->scope & S_ANY) == S_POSE ? CTGEN_R(TASK_DEFAULT_ROTATE_Z) : CTGEN_R(0);
        ts->normal[i] = i == 2 ? CTGEN_R(1) : CTGEN_R(0);
    }
    ts->kind = (req->scope & S_ANY) == S_LINE ? CTGEN_TASK_LINE : (req->scope & S_ANY) == S_POSE ? CTGEN_TASK_POSE : CTGEN_TASK_CIRCLE;
    ts->move_time = CTGEN_R(CTGEN_DEFAULT_MOVE_TIME);
    ts->radius = CTGEN_R(TASK_DEFAULT_RADIUS);
    ts->period = CTGEN_R(TASK_DEFAULT_CIRCLE_PERIOD);
    if ((rc = parse_reals(raw, OPT_Q_REST, 1, req->q_rest)) != 0
        || (rc = parse_reals(raw, OPT_TASK_DELTA, 1, ts->delta)) != 0
        || (rc = parse_reals(raw, OPT_TASK_ROTATE, 1, ts->rotation)) != 0
        || (rc = parse_reals(raw, OPT_NORMAL, 1, ts->normal)) != 0
        || (rc = parse_reals(raw, OPT_MOVE_TIME, 1, &ts->move_time)) != 0
        || (rc = parse_reals(raw, OPT_RADIUS, 1, &ts->radius)) != 0
        || (rc = parse_reals(raw, OPT_CIRCLE_PERIOD, 1, &ts->period)) != 0) {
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
    if ((rc = parse_reals(raw, OPT_Q0, 1, req->cfg.q0)) != 0
        || (rc = parse_reals(raw, OPT_DQ0, 1, req->cfg.dq0)) != 0) {
        return rc;
    }
    return 0;
}

/* A task law needs a Cartesian reference and a joint law a joint one; then
 * every option given must belong to the reference (check_scopes). */
static int build_scope(const raw_args *raw, sim_request *req)
{
    req->task = ctgen_robot_controller_is_task(req->controller);
    if (req->task && raw->value[OPT_TASK_TRAJECTORY] == NULL) {
        return option_error(OPT_CONTROLLER, "'%s' is a task-space law: give --task-trajectory line, circle or pose",
                            req->controller);
    }
    if (!req->task && raw->value[OPT_TASK_TRAJECTORY] != NULL) {
        return option_error(OPT_TASK_TRAJECTORY, "needs a task-space --controller (ct_task or osc)");
    }
    req->adaptive = ctgen_robot_controller_is_adaptive(req->controller);
    req->robust = ctgen_robot_controller_is_robust(req->controller);
    req->adaptive_ct = ctgen_robot_controller_uses_acceleration(req->controller);
    req->scope = run_scope(raw, req->task, req->adaptive, req->adaptive_ct, req->robust);
    return req->scope < 0 ? EXIT_USAGE : check_scopes(raw, req->scope);
}

/* Step count and sample ratio, with messages naming the option at fault. */
static int check_timing(const raw_args *raw, const ctgen_sim_config *cfg)
{
    ctgen_status st;
    const ctgen_real ratio = cfg->t_end / cfg->step;
    if (!(ratio <= (ctgen_real)CTGEN_MAX_STEPS)) {
        return option_error(OPT_DURATION, "duration / step exceeds %ld steps", CTGEN_MAX_STEPS);
    }
    if (!(ratio >= CTGEN_R(0.5))) {
        return option_error(OPT_DURATION, "shorter than half a step");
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

/* --tau-max: all limits > 0 (the table's kind). */
static int build_saturation(const raw_args *raw, int nq, ctgen_sim_config *cfg)
{
    int i, rc;
    if (raw->value[OPT_TAU_MAX] == NULL) {
        return 0;
    }
    if ((rc = parse_reals(raw, OPT_TAU_MAX, 0, cfg->tau_max)) != 0) {
        return rc;
    }
    /* Joints beyond nq are never clipped, but the check wants them valid. */
    for (i = nq; i < CTGEN_MAX_NQ; ++i) {
        cfg->tau_max[i] = cfg->tau_max[0];
    }
    cfg->saturate = 1;
    return 0;
}

/* --disturbance, --disturbance-amp with --disturbance-period. */
static int build_disturbance(const raw_args *raw, ctgen_sim_config *cfg)
{
    int rc;
    if ((raw->value[OPT_DISTURBANCE_AMP] == NULL) != (raw->value[OPT_DISTURBANCE_PERIOD] == NULL)) {
        return option_error(raw->value[OPT_DISTURBANCE_AMP] == NULL ? OPT_DISTURBANCE_PERIOD : OPT_DISTURBANCE_AMP,
                            "--disturbance-amp and --disturbance-period go together");
    }
    if ((rc = parse_reals(raw, OPT_DISTURBANCE, 0, cfg->dist_const)) != 0
        || (rc = parse_reals(raw, OPT_DISTURBANCE_AMP, 0, cfg->dist_amp)) != 0
        || (rc = parse_reals(raw, OPT_DISTURBANCE_PERIOD, 0, &cfg->dist_period)) != 0) {
        return rc;
    }
    return 0;
}

static int build_config(const raw_args *raw, ctgen_sim_config *cfg)
{
    int rc, timing = (int)cfg->timing;
    if ((rc = parse_reals(raw, OPT_DURATION, 0, &cfg->t_end)) != 0
        || (rc = parse_reals(raw, OPT_STEP, 0, &cfg->step)) != 0
        || (rc = parse_choice(raw, OPT_TIMING, &timing)) != 0
        || (rc = parse_count(raw, OPT_LOG_EVERY, &cfg->log_every)) != 0) {
        return rc;
    }
    cfg->timing = (ctgen_timing)timing;
    cfg->sample_period = cfg->step;
    if ((rc = parse_reals(raw, OPT_SAMPLE_PERIOD, 0, &cfg->sample_period)) != 0
        || (rc = build_saturation(raw, ctgen_robot_nq(), cfg)) != 0
        || (rc = build_disturbance(raw, cfg)) != 0) {
        return rc;
    }
    return check_timing(raw, cfg);
}

/* --mujoco-model FILE: MuJoCo's physics as the plant, whose parameters are
 * in the model (so no --plant-p); only in a build with MuJoCo. */
static int parse_mujoco_model(const raw_args *raw, sim_request *req)
{
    int rc = parse_file(raw, OPT_MUJOCO_MODEL, &req->mujoco_model);
    if (rc != 0 || req->mujoco_model == NULL) {
        return rc;
    }
#ifndef CTGEN_WITH_MUJOCO
    return option_error(OPT_MUJOCO_MODEL, "this ctgen_sim was built without MuJoCo (make MUJOCO_DIR=...)");
#else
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
    ctgen_sim_config_default(&req->cfg);
    req->controller = "ct_pd";
    if ((rc = parse_file(raw, OPT_CSV, &req->csv_path)) != 0
        || (rc = parse_controller(raw, &req->controller)) != 0
        || (rc = build_scope(raw, req)) != 0
        || (rc = build_config(raw, &req->cfg)) != 0
        || (rc = build_gains(raw, req)) != 0
        || (rc = req->adaptive ? build_adaptation(raw, req) : 0) != 0
        || (rc = req->robust ? build_robust(raw, req) : 0) != 0
        || (rc = parse_choice(raw, OPT_PRINT_REFERENCE, &req->print_reference)) != 0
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

/* Kd = CTGEN_ADAPTIVE_DEFAULT_KD_PER_INERTIA M_ii(q0), the controller's
 * inertia where the run starts: the s dynamics M s' = -Kd s + ... then
 * settle at about that rate on every joint, heavy or light. */
static ctgen_status default_kd(const ctgen_robot *robot, const ctgen_real *q0, ctgen_real *kd)
{
#if CTGEN_ROBOT_NTHETA > 0
    enum { NQ = CTGEN_ROBOT_NQ };
    CTGEN_FN_WORK(M) work;
    ctgen_real M[NQ * NQ];
    int i;
    work.arg[0] = q0;
#if CTGEN_ROBOT_NP > 0
    work.arg[1] = robot->ctrl_p;
#else
    (void)robot;
#endif
    work.res[0] = M;
    if (CTGEN_FN(M)(work.arg, work.res, work.iw, work.w, 0) != 0) {
        return CTGEN_ERR_CONTROLLER;
    }
    for (i = 0; i < NQ; ++i) {
        kd[i] = CTGEN_R(CTGEN_ADAPTIVE_DEFAULT_KD_PER_INERTIA) * M[i * NQ + i];
    }
    return CTGEN_OK;
#else
    /* Without the adaptive laws bound (LAWS=fixed) no run asks for it. */
    (void)robot;
    (void)q0;
    (void)kd;
    return CTGEN_ERR_ARG;
#endif
}

/* The model's value of every entry of theta_hat lies within its bounds
 * (the estimate starts there). */
static int check_start(ctgen_robot *robot, const ctgen_adaptation *a)
{
    ctgen_real theta[CTGEN_AT_LEAST_1(CTGEN_ROBOT_NTHETA)];
    int i;
    if (ctgen_robot_theta(robot, theta) != CTGEN_OK) {
        fprintf(stderr, PROGRAM ": cannot evaluate %s_theta\n", ctgen_robot_name());
        return EXIT_FAILURE;
    }
    for (i = 0; i < ctgen_robot_ntheta(); ++i) {
        if (!(theta[i] >= a->lower[i] && theta[i] <= a->upper[i])) {
            return option_error(theta[i] < a->lower[i] ? OPT_THETA_MIN : OPT_THETA_MAX,
                                "the model's %s = %.17g, where the estimate starts, is outside [%.17g, %.17g]",
                                ctgen_robot_theta_name(i), (double)theta[i], (double)a->lower[i],
                                (double)a->upper[i]);
        }
    }
    return 0;
}

/* The adaptive law's settings: the defaults that need the model, checked. */
static int setup_adaptation(const sim_request *req, ctgen_robot *robot)
{
    ctgen_adaptation a = req->adaptation;
    ctgen_status st = CTGEN_OK;
    int i;
    if (req->adaptive_ct) {
        for (i = 0; i < ctgen_robot_nq(); ++i) {
            a.kd[i] = 1; /* unread: the law's gains are kp and kv */
        }
    } else if (!req->kd_given && (st = default_kd(robot, req->cfg.q0, a.kd)) != CTGEN_OK) {
        fprintf(stderr, PROGRAM ": cannot evaluate %s_M for the default --kd: %s\n", ctgen_robot_name(),
                ctgen_status_string(st));
        return EXIT_FAILURE;
    }
    for (i = 0; i < ctgen_robot_nq(); ++i) {
        if (!(a.kd[i] > 0 && ctgen_is_finite(a.kd[i]))) {
            return option_error(OPT_KD, "the default, %g M_ii(q0), is %.17g at joint %d: give --kd",
                                CTGEN_ADAPTIVE_DEFAULT_KD_PER_INERTIA, (double)a.kd[i], i + 1);
        }
    }
    if (ctgen_robot_set_adaptation(robot, &a) != CTGEN_OK) {
        return option_error(OPT_GAMMA, "invalid adaptation settings");
    }
    return check_start(robot, &a);
}

static int setup_robot(const sim_request *req, ctgen_robot *robot,
                       ctgen_controller *ctrl)
{
    ctgen_status st = ctgen_robot_init(robot);
    int rc;
    if (st == CTGEN_OK && req->plant_p_given) {
        st = ctgen_robot_set_plant_params(robot, req->plant_p, ctgen_robot_np());
    }
    if (st == CTGEN_OK && req->ctrl_p_given) {
        st = ctgen_robot_set_ctrl_params(robot, req->ctrl_p, ctgen_robot_np());
    }
    if (st == CTGEN_OK && req->adaptive && (rc = setup_adaptation(req, robot)) != 0) {
        return rc;
    }
    if (st == CTGEN_OK && req->robust) {
        st = ctgen_robot_set_robust(robot, req->rho, req->eps);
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

/* The adaptive law's columns: s<i> = e'_i + lambda_i e_i (slotine_li's; not
 * for an adaptive computed torque), then theta_hat.<name> for every entry
 * that adapts (gamma > 0); the others stay at the model's. */
typedef struct state_columns {
    const ctgen_adaptation *adaptation;
    int n_s;                    /* nq, or 0 */
    int adapted[CTGEN_AT_LEAST_1(CTGEN_ROBOT_NTHETA)];  /* indices into theta_hat */
    int n_adapted;
    char text[CTGEN_MAX_NQ + CTGEN_AT_LEAST_1(CTGEN_ROBOT_NTHETA)][STATE_NAME_MAX];
    const char *names[CTGEN_MAX_NQ + CTGEN_AT_LEAST_1(CTGEN_ROBOT_NTHETA)];
    ctgen_csv_columns columns;
} state_columns;

static int state_column_values(void *ctx, const ctgen_log_row *row, ctgen_real *out)
{
    const state_columns *sc = (const state_columns *)ctx;
    int i;
    if (row->n_state != ctgen_robot_ntheta() || row->z == NULL) {
        return -1;
    }
    for (i = 0; i < sc->n_s; ++i) {
        out[i] = (row->ref->dqr[i] - row->dq[i]) + sc->adaptation->lambda[i] * row->e[i];
    }
    for (i = 0; i < sc->n_adapted; ++i) {
        out[sc->n_s + i] = row->z[sc->adapted[i]];
    }
    return 0;
}

static const ctgen_csv_columns *adaptive_columns(const ctgen_robot *robot, int with_s, state_columns *sc)
{
    int i, k = 0;
    sc->adaptation = &robot->adaptation;
    sc->n_adapted = 0;
    sc->n_s = with_s ? ctgen_robot_nq() : 0;
    for (i = 0; i < sc->n_s; ++i, ++k) {
        snprintf(sc->text[k], STATE_NAME_MAX, "s%d", i + 1);
        sc->names[k] = sc->text[k];
    }
    for (i = 0; i < ctgen_robot_ntheta(); ++i) {
        if (robot->adaptation.gamma[i] > 0) {
            snprintf(sc->text[k], STATE_NAME_MAX, "theta_hat.%s", ctgen_robot_theta_name(i));
            sc->names[k] = sc->text[k];
            sc->adapted[sc->n_adapted++] = i;
            ++k;
        }
    }
    sc->columns.count = k;
    sc->columns.names = sc->names;
    sc->columns.values = state_column_values;
    sc->columns.ctx = sc;
    return k > 0 ? &sc->columns : NULL; /* an adaptive computed torque that adapts nothing */
}

/* The Cartesian reference from the tip's pose at q_rest (controller parameters). */
static int build_task_trajectory(sim_request *req, ctgen_robot *robot)
{
    ctgen_real p0[3], R0[9];
    if (ctgen_robot_fk(robot, req->q_rest, p0, R0) != 0
        || ctgen_task_trajectory_init(&req->task_traj, &req->task_settings, ctgen_robot_nq(), req->q_rest,
                                      p0, R0) != CTGEN_OK
        || ctgen_trajectory_init_task(&req->traj, &req->task_traj) != CTGEN_OK) {
        return option_error(OPT_TASK_TRAJECTORY, "cannot build the reference from fk(q-rest)");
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

/* --print-reference: the joint reference at every logged step, in the form
 * --trajectory-file reads (t, qr<i>, dqr<i>, ddqr<i>), written whole or not at all. */
static int print_reference(const sim_request *req)
{
    const int nq = ctgen_robot_nq();
    long n_steps = 0, k;
    output out;
    int i, rc, ok = 1;
    if (ctgen_sim_check_config(&req->cfg, &n_steps, NULL) != CTGEN_OK) {
        return option_error(OPT_DURATION, "invalid timing");
    }
    if ((rc = open_output(req->csv_path, &out)) != 0) {
        return rc;
    }
    ok = fputs("t", out.stream) != EOF;
    for (i = 0; ok && i < 3 * nq; ++i) {
        ok = fprintf(out.stream, ",%s%d", i < nq ? "qr" : i < 2 * nq ? "dqr" : "ddqr", i % nq + 1) > 0;
    }
    ok = ok && fputc('\n', out.stream) != EOF;
    for (k = 0; ok && k <= n_steps; k += req->cfg.log_every) {
        const ctgen_real t = (ctgen_real)k * req->cfg.step;
        ctgen_reference ref;
        ok = ctgen_trajectory_eval(&req->traj, t, &ref) == CTGEN_OK && fprintf(out.stream, "%.17g", (double)t) > 0;
        for (i = 0; ok && i < 3 * nq; ++i) {
            const ctgen_real *v = i < nq ? ref.qr : i < 2 * nq ? ref.dqr : ref.ddqr;
            ok = fprintf(out.stream, ",%.17g", (double)v[i % nq]) > 0;
        }
        ok = ok && fputc('\n', out.stream) != EOF;
    }
    if (close_output(&out, ok) != 0 || !ok) {
        fprintf(stderr, PROGRAM ": cannot write the reference to '%s'\n",
                req->csv_path != NULL ? req->csv_path : "stdout");
        return EXIT_FAILURE;
    }
    return EXIT_SUCCESS;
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
    state_columns adaptive;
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
         : req->adaptive ? ctgen_csv_begin_columns(&writer, out.stream, plant.nq, NULL, NULL,
                                                   adaptive_columns(&robot, !req->adaptive_ct, &adaptive))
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
    if (req->print_reference) {
        return print_reference(req);
    }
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
