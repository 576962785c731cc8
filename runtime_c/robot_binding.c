/*
 * robot_binding.c -- wraps the generated <r>_fd and every control law the
 * generated header lists in <R>_CONTROLLERS(X) (CasADi calling convention)
 * as the runtime's plant and torque-law callbacks. The list of laws lives
 * in ctgen's catalog (ctgen.codegen.laws) only; this file knows none by
 * name. No libc calls, so it links into firmware.
 */

#include "robot_binding.h"
#include "ctgen_math.h"

#define CTGEN_STR_(x) #x
#define CTGEN_STR(x) CTGEN_STR_(x)

/* With --symbolic-params every generated function takes p as its last
 * input, right after its documented ones. */
#define CTGEN_FD_N_ARGS 3

/* The documented inputs of a law: q, dq, qr, dqr, [ddqr], [z], kp, kv, [ki]. */
#define CTGEN_LAW_N_ARGS(with_ddqr, with_integral) (6 + (with_ddqr) + 2 * (with_integral))

/* Each function's documented inputs plus p fit its CasADi argument array. */
#define CTGEN_CHECK_ARGS(f, n) \
    typedef char CTGEN_CAT(ctgen_check_args_, f)[CTGEN_FN_SIZE(f, _SZ_ARG) >= (n) + (CTGEN_ROBOT_NP > 0) ? 1 : -1]
CTGEN_CHECK_ARGS(fd, CTGEN_FD_N_ARGS);
#define CTGEN_CHECK_LAW_ARGS(f, with_ddqr, with_integral) \
    CTGEN_CHECK_ARGS(f, CTGEN_LAW_N_ARGS(with_ddqr, with_integral));
CTGEN_ROBOT_CONTROLLERS(CTGEN_CHECK_LAW_ARGS)

/* The documented inputs of a task law: q, dq, pr, Rr, dxr, ddxr, qr, kp, kv,
 * kp_null, kv_null, damping (ctgen.codegen.laws.TASK_PORTS). */
#define CTGEN_TASK_LAW_N_ARGS 12
#define CTGEN_CHECK_TASK_LAW_ARGS(f) CTGEN_CHECK_ARGS(f, CTGEN_TASK_LAW_N_ARGS);
CTGEN_ROBOT_TASK_CONTROLLERS(CTGEN_CHECK_TASK_LAW_ARGS)
/* The documented inputs of an adaptive law: q, dq, qr, dqr, ddqr, theta_hat,
 * its two gains (lambda, kd; an adaptive computed torque's kp, kv), gamma,
 * and for an adaptive computed torque the measured ddq
 * (ctgen.codegen.laws.adaptive_law_function). */
#define CTGEN_ADAPTIVE_LAW_N_ARGS(computed_torque) (9 + (computed_torque))
#define CTGEN_CHECK_ADAPTIVE_LAW_ARGS(f, computed_torque) \
    CTGEN_CHECK_ARGS(f, CTGEN_ADAPTIVE_LAW_N_ARGS(computed_torque));
CTGEN_ROBOT_ADAPTIVE_CONTROLLERS(CTGEN_CHECK_ADAPTIVE_LAW_ARGS)
/* The documented inputs of a robust law: q, dq, qr, dqr, ddqr, kp, kv, rho, eps. */
#define CTGEN_ROBUST_LAW_N_ARGS 9
#define CTGEN_CHECK_ROBUST_LAW_ARGS(f) CTGEN_CHECK_ARGS(f, CTGEN_ROBUST_LAW_N_ARGS);
CTGEN_ROBOT_ROBUST_CONTROLLERS(CTGEN_CHECK_ROBUST_LAW_ARGS)
#if CTGEN_ROBOT_NTHETA > 0
CTGEN_CHECK_ARGS(theta, 0);
static const char *const theta_names[CTGEN_ROBOT_NTHETA] = CTGEN_UC(_THETA_NAMES);
#endif
#if CTGEN_ROBOT_HAS_KINEMATICS
/* The six task gains live in the first entries of ctgen_gains.kp, .kv. */
typedef char ctgen_check_task_gains_fit[CTGEN_MAX_NQ >= 6 ? 1 : -1];
#endif

#if CTGEN_ROBOT_NP > 0
static const ctgen_real nominal_params[CTGEN_ROBOT_NP] = CTGEN_UC(_P_NOMINAL);
#endif

const char *ctgen_robot_name(void)
{
    return CTGEN_STR(CTGEN_ROBOT);
}

int ctgen_robot_nq(void)
{
    return CTGEN_ROBOT_NQ;
}

int ctgen_robot_np(void)
{
    return CTGEN_ROBOT_NP;
}

const ctgen_real *ctgen_robot_nominal_params(void)
{
#if CTGEN_ROBOT_NP > 0
    return nominal_params;
#else
    return NULL;
#endif
}

static int positive_finite(ctgen_real v)
{
    return ctgen_is_finite(v) && v > 0;
}

static void copy_params(ctgen_real *dst, const ctgen_real *src, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        dst[i] = src[i];
    }
}

/* Element by element, not by struct assignment: a struct copy is a memcpy
 * call on many targets, and the firmware library calls nothing beyond libm. */
static void copy_gains(ctgen_gains *dst, const ctgen_gains *src)
{
    copy_params(dst->kp, src->kp, CTGEN_MAX_NQ);
    copy_params(dst->kv, src->kv, CTGEN_MAX_NQ);
    copy_params(dst->ki, src->ki, CTGEN_MAX_NQ);
}

/* Zero gains; the CasADi work vectors need no initial value (every call
 * sets arg and res, and CasADi writes iw and w before reading them). */
static void clear_gains(ctgen_gains *gains)
{
    int i;
    for (i = 0; i < CTGEN_MAX_NQ; ++i) {
        gains->kp[i] = 0;
        gains->kv[i] = 0;
        gains->ki[i] = 0;
    }
}

/* Zero gains and rates, no bounds. */
static void clear_adaptation(ctgen_adaptation *a)
{
    int i;
    for (i = 0; i < CTGEN_MAX_NQ; ++i) {
        a->lambda[i] = 0;
        a->kd[i] = 0;
    }
    for (i = 0; i < CTGEN_AT_LEAST_1(CTGEN_ROBOT_NTHETA); ++i) {
        a->gamma[i] = 0;
        a->lower[i] = -CTGEN_INFINITY;
        a->upper[i] = CTGEN_INFINITY;
    }
}

ctgen_status ctgen_robot_init(ctgen_robot *robot)
{
    int i;
    if (robot == NULL) {
        return CTGEN_ERR_ARG;
    }
    /* Also enforced at compile time; kept so a start-up check exists even
     * where that typedef is patched out. */
    if (CTGEN_ROBOT_NQ < 1 || CTGEN_ROBOT_NQ > CTGEN_MAX_NQ) {
        return CTGEN_ERR_NQ;
    }
    clear_gains(&robot->gains);
    for (i = 0; i < CTGEN_MAX_NQ; ++i) {
        robot->kp_null[i] = 0;
        robot->kv_null[i] = 0;
    }
    robot->damping = 0;
    clear_adaptation(&robot->adaptation);
    robot->rho = 0;
    robot->eps = 1;
#if CTGEN_ROBOT_NP > 0
    copy_params(robot->plant_p, nominal_params, CTGEN_ROBOT_NP);
    copy_params(robot->ctrl_p, nominal_params, CTGEN_ROBOT_NP);
#endif
    return CTGEN_OK;
}

static ctgen_status set_params(ctgen_real *dst, const ctgen_real *p, int np)
{
    int i;
    if (p == NULL || np != CTGEN_ROBOT_NP || np < 1) {
        return CTGEN_ERR_ARG;
    }
    for (i = 0; i < np; ++i) {
        if (!ctgen_is_finite(p[i])) {
            return CTGEN_ERR_ARG;
        }
    }
    copy_params(dst, p, np);
    return CTGEN_OK;
}

ctgen_status ctgen_robot_set_plant_params(ctgen_robot *robot,
                                          const ctgen_real *p, int np)
{
    return robot == NULL ? CTGEN_ERR_ARG : set_params(robot->plant_p, p, np);
}

ctgen_status ctgen_robot_set_ctrl_params(ctgen_robot *robot,
                                         const ctgen_real *p, int np)
{
    return robot == NULL ? CTGEN_ERR_ARG : set_params(robot->ctrl_p, p, np);
}

/* qdd = <r>_fd(q, dq, tau[, plant_p]). */
static int robot_fd(void *ctx, const ctgen_real *q, const ctgen_real *dq,
                    const ctgen_real *tau, ctgen_real *qdd)
{
    ctgen_robot *robot = (ctgen_robot *)ctx;
    robot->fd_work.arg[0] = q;
    robot->fd_work.arg[1] = dq;
    robot->fd_work.arg[2] = tau;
#if CTGEN_ROBOT_NP > 0
    robot->fd_work.arg[CTGEN_FD_N_ARGS] = robot->plant_p;
#endif
    robot->fd_work.res[0] = qdd;
    return CTGEN_FN(fd)(robot->fd_work.arg, robot->fd_work.res,
                        robot->fd_work.iw, robot->fd_work.w, 0);
}

/* Point arg[0..] at the inputs every law starts with, q, dq, qr, dqr and,
 * for the computed-torque family, ddqr; then z when the law has a state;
 * then the gains kp, kv[, ki]. Returns the number of pointers set. */
static int law_args(const casadi_real **arg, const ctgen_robot *robot,
                    const ctgen_real *q, const ctgen_real *dq,
                    const ctgen_real *z, const ctgen_reference *ref,
                    int with_ddqr, int with_integral)
{
    int n = 0;
    arg[n++] = q;
    arg[n++] = dq;
    arg[n++] = ref->qr;
    arg[n++] = ref->dqr;
    if (with_ddqr) {
        arg[n++] = ref->ddqr;
    }
    if (with_integral) {
        arg[n++] = z;
    }
    arg[n++] = robot->gains.kp;
    arg[n++] = robot->gains.kv;
    if (with_integral) {
        arg[n++] = robot->gains.ki;
    }
    return n;
}

/* Call generated law f with its arguments set up by law_args, ctrl_p last
 * when the robot has runtime parameters, and res[0] = tau, res[1] = dz
 * (either may be NULL: CasADi then skips that output). */
#define CTGEN_CALL_LAW(f, with_ddqr, with_integral, tau, dz)                  \
    do {                                                                    \
        const int n_ = law_args(robot->f##_work.arg, robot, q, dq, z, ref,  \
                                (with_ddqr), (with_integral));              \
        if (CTGEN_ROBOT_NP > 0) {                                           \
            robot->f##_work.arg[n_] = robot->ctrl_p;                        \
        }                                                                   \
        robot->f##_work.res[0] = (tau);                                     \
        if (with_integral) {                                                \
            robot->f##_work.res[(with_integral)] = (dz);                    \
        }                                                                   \
        return CTGEN_FN(f)(robot->f##_work.arg, robot->f##_work.res,        \
                           robot->f##_work.iw, robot->f##_work.w, 0);       \
    } while (0)

/* The laws are time-invariant: t is unused; stateless laws ignore z. */
#define CTGEN_LAW_PARAMS                                                    \
    void *ctx, ctgen_real t, const ctgen_real *q, const ctgen_real *dq,     \
    const ctgen_real *z, const ctgen_reference *ref
/* ... and the rates of their state, ddq the measured accelerations. */
#define CTGEN_RATE_PARAMS                                                   \
    void *ctx, ctgen_real t, const ctgen_real *q, const ctgen_real *dq,     \
    const ctgen_real *ddq, const ctgen_real *z, const ctgen_reference *ref

/* Two callbacks per law f: robot_f, the torque (output 0), and robot_f_dz,
 * the derivative of the integral state (output 1; used only by laws that
 * have that state, the table below references it for the others too so
 * that no static function is unused). */
#define CTGEN_DEFINE_LAW(f, with_ddqr, with_integral)                         \
    static int CTGEN_CAT(robot_, f)(CTGEN_LAW_PARAMS, ctgen_real *tau)        \
    {                                                                       \
        ctgen_robot *robot = (ctgen_robot *)ctx;                            \
        (void)t;                                                            \
        CTGEN_CALL_LAW(f, with_ddqr, with_integral, tau, NULL);             \
    }                                                                       \
    static int CTGEN_CAT(CTGEN_CAT(robot_, f), _dz)(CTGEN_RATE_PARAMS,       \
                                                    ctgen_real *dz)         \
    {                                                                       \
        ctgen_robot *robot = (ctgen_robot *)ctx;                            \
        (void)t;                                                            \
        (void)ddq;                                                          \
        CTGEN_CALL_LAW(f, with_ddqr, with_integral, NULL, dz);              \
    }
CTGEN_ROBOT_CONTROLLERS(CTGEN_DEFINE_LAW)

/* Call law f whose documented inputs arg[0..n_args) are set: ctrl_p after them
 * when the robot has runtime parameters, res[0] = tau; return its status. */
#define CTGEN_CALL_TORQUE(f, n_args, tau)                                     \
    do {                                                                    \
        if (CTGEN_ROBOT_NP > 0) {                                           \
            robot->f##_work.arg[(n_args)] = robot->ctrl_p;                  \
        }                                                                   \
        robot->f##_work.res[0] = (tau);                                     \
        return CTGEN_FN(f)(robot->f##_work.arg, robot->f##_work.res,        \
                           robot->f##_work.iw, robot->f##_work.w, 0);       \
    } while (0)

/* A task law f: the task reference and the posture from ref, the task
 * gains from robot->gains, the null-space gains and the damping from robot,
 * ctrl_p last. */
#define CTGEN_DEFINE_TASK_LAW(f)                                              \
    static int CTGEN_CAT(robot_, f)(CTGEN_LAW_PARAMS, ctgen_real *tau)        \
    {                                                                       \
        ctgen_robot *robot = (ctgen_robot *)ctx;                            \
        const casadi_real **arg = robot->f##_work.arg;                      \
        (void)t;                                                            \
        (void)z;                                                            \
        arg[0] = q;                                                         \
        arg[1] = dq;                                                        \
        arg[2] = ref->task.p;                                               \
        arg[3] = ref->task.R;                                               \
        arg[4] = ref->task.v;                                               \
        arg[5] = ref->task.a;                                               \
        arg[6] = ref->qr;                                                   \
        arg[7] = robot->gains.kp;                                           \
        arg[8] = robot->gains.kv;                                           \
        arg[9] = robot->kp_null;                                            \
        arg[10] = robot->kv_null;                                           \
        arg[11] = &robot->damping;                                          \
        CTGEN_CALL_TORQUE(f, CTGEN_TASK_LAW_N_ARGS, tau);                    \
    }
CTGEN_ROBOT_TASK_CONTROLLERS(CTGEN_DEFINE_TASK_LAW)

/* An adaptive law f: q, dq, the reference, theta_hat = z, its gains (lambda
 * and kd from robot->adaptation; an adaptive computed torque's kp and kv
 * from robot->gains), gamma, then an adaptive computed torque's ddq (the
 * torque does not read it: NULL is passed there), ctrl_p last; res[0] = tau,
 * res[1] = dtheta_hat (either may be NULL). */
#define CTGEN_CALL_ADAPTIVE_LAW(f, computed_torque, ddq, tau, dz)             \
    do {                                                                    \
        const casadi_real **arg = robot->f##_work.arg;                      \
        arg[0] = q;                                                         \
        arg[1] = dq;                                                        \
        arg[2] = ref->qr;                                                   \
        arg[3] = ref->dqr;                                                  \
        arg[4] = ref->ddqr;                                                 \
        arg[5] = z;                                                         \
        arg[6] = (computed_torque) ? robot->gains.kp : robot->adaptation.lambda; \
        arg[7] = (computed_torque) ? robot->gains.kv : robot->adaptation.kd; \
        arg[8] = robot->adaptation.gamma;                                   \
        if (computed_torque) {                                              \
            arg[9] = (ddq);                                                 \
        }                                                                   \
        if (CTGEN_ROBOT_NP > 0) {                                           \
            arg[CTGEN_ADAPTIVE_LAW_N_ARGS(computed_torque)] = robot->ctrl_p; \
        }                                                                   \
        robot->f##_work.res[0] = (tau);                                     \
        robot->f##_work.res[1] = (dz);                                      \
        return CTGEN_FN(f)(arg, robot->f##_work.res, robot->f##_work.iw,    \
                           robot->f##_work.w, 0);                           \
    } while (0)

#if CTGEN_ROBOT_NTHETA > 0
/* The projection's rate: an entry at (or past) a bound stops moving outward,
 * so theta_hat stays in the box while the rest adapts freely. */
static void project_rate(const ctgen_adaptation *a, const ctgen_real *theta, ctgen_real *rate)
{
    int i;
    for (i = 0; i < CTGEN_ROBOT_NTHETA; ++i) {
        if ((theta[i] >= a->upper[i] && rate[i] > 0) || (theta[i] <= a->lower[i] && rate[i] < 0)) {
            rate[i] = 0;
        }
    }
}
#endif

/* The projection's clamp, after every update of theta_hat (RK4's stages can
 * step past a bound that the rate alone respects only at the stage points). */
static int project_theta(void *ctx, ctgen_real *theta)
{
    const ctgen_adaptation *a = &((const ctgen_robot *)ctx)->adaptation;
    int i;
    for (i = 0; i < CTGEN_ROBOT_NTHETA; ++i) {
        theta[i] = theta[i] > a->upper[i] ? a->upper[i] : theta[i] < a->lower[i] ? a->lower[i] : theta[i];
    }
    return 0;
}

/* Two callbacks per adaptive law f: robot_f, the torque, and robot_f_dz, the
 * projected rate of theta_hat (an adaptive computed torque's reads ddq,
 * which must then be given). */
#define CTGEN_DEFINE_ADAPTIVE_LAW(f, computed_torque)                         \
    static int CTGEN_CAT(robot_, f)(CTGEN_LAW_PARAMS, ctgen_real *tau)        \
    {                                                                       \
        ctgen_robot *robot = (ctgen_robot *)ctx;                            \
        (void)t;                                                            \
        CTGEN_CALL_ADAPTIVE_LAW(f, computed_torque, NULL, tau, NULL);       \
    }                                                                       \
    static int CTGEN_CAT(robot_rate_, f)(ctgen_robot *robot, const ctgen_real *q, \
                                         const ctgen_real *dq, const ctgen_real *ddq, \
                                         const ctgen_real *z, const ctgen_reference *ref, \
                                         ctgen_real *dz)                    \
    {                                                                       \
        if ((computed_torque) && ddq == NULL) {                             \
            return CTGEN_ERR_ARG;                                           \
        }                                                                   \
        CTGEN_CALL_ADAPTIVE_LAW(f, computed_torque, ddq, NULL, dz);         \
    }                                                                       \
    static int CTGEN_CAT(CTGEN_CAT(robot_, f), _dz)(CTGEN_RATE_PARAMS,       \
                                                    ctgen_real *dz)         \
    {                                                                       \
        ctgen_robot *robot = (ctgen_robot *)ctx;                            \
        const int rc = CTGEN_CAT(robot_rate_, f)(robot, q, dq, ddq, z, ref, dz); \
        (void)t;                                                            \
        if (rc == 0) {                                                      \
            project_rate(&robot->adaptation, z, dz);                        \
        }                                                                   \
        return rc;                                                          \
    }
CTGEN_ROBOT_ADAPTIVE_CONTROLLERS(CTGEN_DEFINE_ADAPTIVE_LAW)

/* A robust law f: a computed-torque law's inputs, then rho and eps from robot. */
#define CTGEN_DEFINE_ROBUST_LAW(f)                                            \
    static int CTGEN_CAT(robot_, f)(CTGEN_LAW_PARAMS, ctgen_real *tau)        \
    {                                                                       \
        ctgen_robot *robot = (ctgen_robot *)ctx;                            \
        const casadi_real **arg = robot->f##_work.arg;                      \
        (void)t;                                                            \
        (void)z;                                                            \
        arg[0] = q;                                                         \
        arg[1] = dq;                                                        \
        arg[2] = ref->qr;                                                   \
        arg[3] = ref->dqr;                                                  \
        arg[4] = ref->ddqr;                                                 \
        arg[5] = robot->gains.kp;                                           \
        arg[6] = robot->gains.kv;                                           \
        arg[7] = &robot->rho;                                               \
        arg[8] = &robot->eps;                                               \
        CTGEN_CALL_TORQUE(f, CTGEN_ROBUST_LAW_N_ARGS, tau);                  \
    }
CTGEN_ROBOT_ROBUST_CONTROLLERS(CTGEN_DEFINE_ROBUST_LAW)

/* The controllers this binding knows: one row per entry of the generated
 * header's <R>_CONTROLLERS(X), <R>_TASK_CONTROLLERS(X) and
 * <R>_ADAPTIVE_CONTROLLERS(X). */
typedef struct controller_entry {
    const char *name;
    int n_state;
    ctgen_torque_fn torque;
    ctgen_ctrl_state_fn state_deriv;
    int task;
    int adaptive;
    int robust;
    int uses_acceleration; /* an adaptive computed torque */
} controller_entry;

#define CTGEN_LAW_ROW(f, with_ddqr, with_integral)                            \
    {CTGEN_STR(f), (with_integral) ? CTGEN_ROBOT_NQ : 0, CTGEN_CAT(robot_, f), \
     (with_integral) ? CTGEN_CAT(CTGEN_CAT(robot_, f), _dz) : NULL, 0, 0, 0, 0},
#define CTGEN_TASK_LAW_ROW(f) {CTGEN_STR(f), 0, CTGEN_CAT(robot_, f), NULL, 1, 0, 0, 0},
#define CTGEN_ADAPTIVE_LAW_ROW(f, computed_torque) \
    {CTGEN_STR(f), CTGEN_ROBOT_NTHETA, CTGEN_CAT(robot_, f), CTGEN_CAT(CTGEN_CAT(robot_, f), _dz), 0, 1, 0, \
     (computed_torque)},
#define CTGEN_ROBUST_LAW_ROW(f) {CTGEN_STR(f), 0, CTGEN_CAT(robot_, f), NULL, 0, 0, 1, 0},
/* The joint laws first (never empty), then the task and the adaptive laws:
 * one table, in catalog order. */
static const controller_entry controllers[] = {CTGEN_ROBOT_CONTROLLERS(CTGEN_LAW_ROW)
                                               CTGEN_ROBOT_TASK_CONTROLLERS(CTGEN_TASK_LAW_ROW)
                                               CTGEN_ROBOT_ADAPTIVE_CONTROLLERS(CTGEN_ADAPTIVE_LAW_ROW)
                                               CTGEN_ROBOT_ROBUST_CONTROLLERS(CTGEN_ROBUST_LAW_ROW)};

#define N_CONTROLLERS ((int)(sizeof controllers / sizeof controllers[0]))

ctgen_plant ctgen_robot_plant(ctgen_robot *robot)
{
    ctgen_plant plant;
    plant.nq = CTGEN_ROBOT_NQ;
    plant.fd = robot_fd;
    plant.step = NULL;
    plant.ctx = robot;
    return plant;
}

int ctgen_robot_controller_count(void)
{
    return N_CONTROLLERS;
}

const char *ctgen_robot_controller_name(int i)
{
    return (i >= 0 && i < N_CONTROLLERS) ? controllers[i].name : NULL;
}

/* strcmp(a, b) == 0 without libc, so the binding links into firmware. */
static int same_name(const char *a, const char *b)
{
    while (*a != '\0' && *a == *b) {
        ++a;
        ++b;
    }
    return *a == *b;
}

ctgen_status ctgen_robot_set_task_gains(ctgen_robot *robot, const ctgen_real *kp_null,
                                        const ctgen_real *kv_null, ctgen_real damping)
{
    int i;
    if (robot == NULL || kp_null == NULL || kv_null == NULL || !ctgen_is_finite(damping) || damping < 0) {
        return CTGEN_ERR_ARG;
    }
    for (i = 0; i < CTGEN_ROBOT_NQ; ++i) {
        if (!ctgen_is_finite(kp_null[i]) || !ctgen_is_finite(kv_null[i])) {
            return CTGEN_ERR_ARG;
        }
    }
    copy_params(robot->kp_null, kp_null, CTGEN_ROBOT_NQ);
    copy_params(robot->kv_null, kv_null, CTGEN_ROBOT_NQ);
    robot->damping = damping;
    return CTGEN_OK;
}

/* The table's row of controller `name`, or NULL. */
static const controller_entry *find_controller(const char *name)
{
    int i;
    for (i = 0; name != NULL && i < N_CONTROLLERS; ++i) {
        if (same_name(controllers[i].name, name)) {
            return &controllers[i];
        }
    }
    return NULL;
}

int ctgen_robot_controller_is_task(const char *name)
{
    const controller_entry *entry = find_controller(name);
    return entry != NULL && entry->task;
}

int ctgen_robot_controller_is_adaptive(const char *name)
{
    const controller_entry *entry = find_controller(name);
    return entry != NULL && entry->adaptive;
}

int ctgen_robot_controller_uses_acceleration(const char *name)
{
    const controller_entry *entry = find_controller(name);
    return entry != NULL && entry->uses_acceleration;
}

int ctgen_robot_controller_is_robust(const char *name)
{
    const controller_entry *entry = find_controller(name);
    return entry != NULL && entry->robust;
}

ctgen_status ctgen_robot_set_robust(ctgen_robot *robot, ctgen_real rho, ctgen_real eps)
{
    if (robot == NULL || !ctgen_is_finite(rho) || !(rho >= 0) || !positive_finite(eps)) {
        return CTGEN_ERR_ARG;
    }
    robot->rho = rho;
    robot->eps = eps;
    return CTGEN_OK;
}

int ctgen_robot_ntheta(void)
{
    return CTGEN_ROBOT_NTHETA;
}

const char *ctgen_robot_theta_name(int i)
{
#if CTGEN_ROBOT_NTHETA > 0
    return (i >= 0 && i < CTGEN_ROBOT_NTHETA) ? theta_names[i] : NULL;
#else
    (void)i;
    return NULL;
#endif
}

ctgen_status ctgen_robot_set_adaptation(ctgen_robot *robot, const ctgen_adaptation *adaptation)
{
    int i;
    if (robot == NULL || adaptation == NULL) {
        return CTGEN_ERR_ARG;
    }
    for (i = 0; i < CTGEN_ROBOT_NQ; ++i) {
        if (!positive_finite(adaptation->lambda[i]) || !positive_finite(adaptation->kd[i])) {
            return CTGEN_ERR_ARG;
        }
    }
    for (i = 0; i < CTGEN_ROBOT_NTHETA; ++i) {
        /* Written so that NaN fails: bounds may be infinite, not NaN. */
        if (!ctgen_is_finite(adaptation->gamma[i]) || !(adaptation->gamma[i] >= 0)
            || !(adaptation->lower[i] <= adaptation->upper[i])) {
            return CTGEN_ERR_ARG;
        }
    }
    copy_params(robot->adaptation.lambda, adaptation->lambda, CTGEN_MAX_NQ);
    copy_params(robot->adaptation.kd, adaptation->kd, CTGEN_MAX_NQ);
    copy_params(robot->adaptation.gamma, adaptation->gamma, CTGEN_AT_LEAST_1(CTGEN_ROBOT_NTHETA));
    copy_params(robot->adaptation.lower, adaptation->lower, CTGEN_AT_LEAST_1(CTGEN_ROBOT_NTHETA));
    copy_params(robot->adaptation.upper, adaptation->upper, CTGEN_AT_LEAST_1(CTGEN_ROBOT_NTHETA));
    return CTGEN_OK;
}

ctgen_status ctgen_robot_theta(ctgen_robot *robot, ctgen_real *theta)
{
#if CTGEN_ROBOT_NTHETA > 0
    if (robot == NULL || theta == NULL) {
        return CTGEN_ERR_ARG;
    }
#if CTGEN_ROBOT_NP > 0
    robot->theta_work.arg[0] = robot->ctrl_p;
#endif
    robot->theta_work.res[0] = theta;
    return CTGEN_FN(theta)(robot->theta_work.arg, robot->theta_work.res, robot->theta_work.iw,
                           robot->theta_work.w, 0) != 0 ? CTGEN_ERR_CONTROLLER : CTGEN_OK;
#else
    (void)robot;
    (void)theta;
    return CTGEN_ERR_ARG;
#endif
}

int ctgen_robot_has_kinematics(void)
{
    return CTGEN_ROBOT_HAS_KINEMATICS;
}

int ctgen_robot_fk(void *ctx, const ctgen_real *q, ctgen_real *p, ctgen_real *R)
{
#if CTGEN_ROBOT_HAS_KINEMATICS
    ctgen_robot *robot = (ctgen_robot *)ctx;
    if (robot == NULL || q == NULL || p == NULL || R == NULL) {
        return CTGEN_ERR_ARG;
    }
    robot->fk_work.arg[0] = q;
#if CTGEN_ROBOT_NP > 0
    robot->fk_work.arg[1] = robot->ctrl_p;
#endif
    robot->fk_work.res[0] = p;
    robot->fk_work.res[1] = R;
    return CTGEN_FN(fk)(robot->fk_work.arg, robot->fk_work.res, robot->fk_work.iw,
                        robot->fk_work.w, 0);
#else
    (void)ctx;
    (void)q;
    (void)p;
    (void)R;
    return CTGEN_ERR_ARG;
#endif
}

ctgen_status ctgen_robot_controller(ctgen_robot *robot, const char *name,
                                    const ctgen_gains *gains,
                                    ctgen_controller *ctrl)
{
    const controller_entry *entry = find_controller(name);
    ctgen_status st;
    if (robot == NULL || name == NULL || gains == NULL || ctrl == NULL) {
        return CTGEN_ERR_ARG;
    }
    if (entry == NULL) {
        return CTGEN_ERR_UNKNOWN_CONTROLLER;
    }
    if (entry->adaptive) {
        /* The estimate starts at the controller's model, inside its bounds. */
        if ((st = ctgen_robot_theta(robot, robot->theta_start)) != CTGEN_OK) {
            return st;
        }
        (void)project_theta(robot, robot->theta_start);
    }
    copy_gains(&robot->gains, gains);
    ctrl->name = entry->name;
    ctrl->nq = CTGEN_ROBOT_NQ;
    ctrl->n_state = entry->n_state;
    ctrl->torque = entry->torque;
    ctrl->state_deriv = entry->state_deriv;
    ctrl->state0 = entry->adaptive ? robot->theta_start : NULL;
    ctrl->project = entry->adaptive ? project_theta : NULL;
    ctrl->uses_acceleration = entry->uses_acceleration;
    ctrl->ctx = robot;
    return CTGEN_OK;
}
