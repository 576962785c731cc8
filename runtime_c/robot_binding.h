/*
 * robot_binding.h -- binds ONE generated robot to the runtime's callbacks.
 *
 * Compile every file that includes this header with
 *   -DCTGEN_ROBOT=planar2 -DCTGEN_ROBOT_UC=PLANAR2 -DCTGEN_ROBOT_HEADER='"planar2.h"'
 * (the Makefile does). The generated header gives <R>_NQ, <R>_NP,
 * <R>_P_NOMINAL (when <R>_NP > 0), the functions <r>_fd, <r>_ct_pd, ...,
 * CasADi's <r>_<f>_SZ_ARG/_SZ_RES/_SZ_IW/_SZ_W work sizes, and the list of
 * control laws <R>_CONTROLLERS(X), from which the binding is built.
 *
 * The work vectors CasADi needs live in a ctgen_robot that the caller
 * allocates (static or on the stack), so there is no global mutable state
 * and two ctgen_robot objects can be used independently (e.g. one per
 * thread).
 */
#ifndef CTGEN_ROBOT_BINDING_H
#define CTGEN_ROBOT_BINDING_H

#include "ctgen_runtime.h"

#if !defined(CTGEN_ROBOT) || !defined(CTGEN_ROBOT_UC) || !defined(CTGEN_ROBOT_HEADER)
#error "define CTGEN_ROBOT, CTGEN_ROBOT_UC and CTGEN_ROBOT_HEADER (see robot_binding.h)"
#endif

#include CTGEN_ROBOT_HEADER

#define CTGEN_CAT_(a, b) a##b
#define CTGEN_CAT(a, b) CTGEN_CAT_(a, b)
/* CTGEN_FN(fd) -> planar2_fd; CTGEN_UC(_NQ) -> PLANAR2_NQ. */
#define CTGEN_FN(f) CTGEN_CAT(CTGEN_CAT(CTGEN_ROBOT, _), f)
#define CTGEN_UC(suffix) CTGEN_CAT(CTGEN_ROBOT_UC, suffix)
#define CTGEN_FN_SIZE(f, what) CTGEN_CAT(CTGEN_FN(f), what)

#define CTGEN_ROBOT_NQ CTGEN_UC(_NQ)
#define CTGEN_ROBOT_NP CTGEN_UC(_NP)
/* CTGEN_ROBOT_CONTROLLERS(X) -> PLANAR2_CONTROLLERS(X): X(name, takes ddqr,
 * has the integral state z) for every generated control law. */
#define CTGEN_ROBOT_CONTROLLERS(X) CTGEN_UC(_CONTROLLERS)(X)
/* X(name) for every task-space law (empty without a chain), and whether the
 * tip's kinematics <r>_fk, <r>_J, <r>_Jdot_dq, <r>_Lambda exist. */
#define CTGEN_ROBOT_TASK_CONTROLLERS(X) CTGEN_UC(_TASK_CONTROLLERS)(X)
#define CTGEN_ROBOT_HAS_KINEMATICS CTGEN_UC(_HAS_KINEMATICS)
/* Which families of laws the binding includes besides the fixed-model ones:
 * the adaptive laws (with <r>_theta and <r>_M, which they need) and the robust
 * laws, 1 by default. -DCTGEN_BIND_ADAPTIVE=0 -DCTGEN_BIND_ROBUST=0 (make
 * LAWS=fixed) binds neither, and a program links none of their code. */
#ifndef CTGEN_BIND_ADAPTIVE
#define CTGEN_BIND_ADAPTIVE 1
#endif
#ifndef CTGEN_BIND_ROBUST
#define CTGEN_BIND_ROBUST 1
#endif
/* X(name) for every adaptive law (empty without bodies), and the length of
 * their estimate theta_hat, 13 per joint (0 without bodies). */
#if CTGEN_BIND_ADAPTIVE
#define CTGEN_ROBOT_ADAPTIVE_CONTROLLERS(X) CTGEN_UC(_ADAPTIVE_CONTROLLERS)(X)
#define CTGEN_ROBOT_NTHETA CTGEN_UC(_NTHETA)
#else
#define CTGEN_ROBOT_ADAPTIVE_CONTROLLERS(X)
#define CTGEN_ROBOT_NTHETA 0
#endif
/* X(name) for every robust law: the inputs of a computed-torque law, then
 * rho and eps. */
#if CTGEN_BIND_ROBUST
#define CTGEN_ROBOT_ROBUST_CONTROLLERS(X) CTGEN_UC(_ROBUST_CONTROLLERS)(X)
#else
#define CTGEN_ROBOT_ROBUST_CONTROLLERS(X)
#endif

/* C forbids zero-length arrays; CasADi reports 0 for unused work. */
#define CTGEN_AT_LEAST_1(n) ((n) > 0 ? (n) : 1)

/* Compile-time checks (a negative array size stops the build). The
 * generated code must use the runtime's real type: a float build passes
 * -DCTGEN_REAL=float -Dcasadi_real=float to every file, the generated .c
 * included (make REAL=float does). casadi_real is deliberately not
 * defined here, so forgetting the second flag fails this check instead of
 * mixing float and double across files. */
typedef char ctgen_check_nq_fits[(CTGEN_ROBOT_NQ >= 1 && CTGEN_ROBOT_NQ <= CTGEN_MAX_NQ) ? 1 : -1];
typedef char ctgen_check_real_size[sizeof(casadi_real) == sizeof(ctgen_real) ? 1 : -1];
typedef char ctgen_check_ntheta_fits[CTGEN_ROBOT_NTHETA <= CTGEN_MAX_NZ ? 1 : -1];

/* The work of one CasADi function: argument and result pointer arrays,
 * integer and real work, each at least one element long. */
#define CTGEN_FN_WORK(f)                                                  \
    struct {                                                              \
        const casadi_real *arg[CTGEN_AT_LEAST_1(CTGEN_FN_SIZE(f, _SZ_ARG))]; \
        casadi_real *res[CTGEN_AT_LEAST_1(CTGEN_FN_SIZE(f, _SZ_RES))];    \
        casadi_int iw[CTGEN_AT_LEAST_1(CTGEN_FN_SIZE(f, _SZ_IW))];        \
        casadi_real w[CTGEN_AT_LEAST_1(CTGEN_FN_SIZE(f, _SZ_W))];         \
    }

/** The settings of the adaptive laws (<R>_ADAPTIVE_CONTROLLERS): slotine_li's
 * s = e' + Lambda e, tau = Yr theta_hat + Kd s, dtheta_hat/dt = Gamma Yr^T s
 * (an adaptive computed torque takes kp, kv from ctgen_gains instead of
 * lambda, kd), with theta_hat kept inside [lower, upper] by projection (the
 * rate of an entry at a bound that points outward is zero, and after every
 * update each entry is clamped to its bounds). */
typedef struct ctgen_adaptation {
    ctgen_real lambda[CTGEN_MAX_NQ];  /**< diagonal of Lambda [1/s], > 0 */
    ctgen_real kd[CTGEN_MAX_NQ];      /**< diagonal of Kd [N m s/rad], > 0 */
    /** Diagonal of Gamma, per entry of theta_hat, >= 0 (0: the entry is
     * held at its start, the model's value). */
    ctgen_real gamma[CTGEN_AT_LEAST_1(CTGEN_ROBOT_NTHETA)];
    /** Bounds of theta_hat, lower <= upper; +-infinity for none. */
    ctgen_real lower[CTGEN_AT_LEAST_1(CTGEN_ROBOT_NTHETA)];
    ctgen_real upper[CTGEN_AT_LEAST_1(CTGEN_ROBOT_NTHETA)];
} ctgen_adaptation;

/** One bound robot: CasADi work vectors plus the parameters and gains the
 * callbacks pass. Initialise with ctgen_robot_init before use. */
#define CTGEN_LAW_WORK(f, with_ddqr, with_integral) CTGEN_FN_WORK(f) f##_work;
#define CTGEN_TASK_LAW_WORK(f) CTGEN_FN_WORK(f) f##_work;
#define CTGEN_ADAPTIVE_LAW_WORK(f, computed_torque) CTGEN_FN_WORK(f) f##_work;
typedef struct ctgen_robot {
    CTGEN_FN_WORK(fd) fd_work;
    /** One work area per control law of <R>_CONTROLLERS. */
    CTGEN_ROBOT_CONTROLLERS(CTGEN_LAW_WORK)
    /** ... of <R>_TASK_CONTROLLERS, and of <R>_ADAPTIVE_CONTROLLERS. */
    CTGEN_ROBOT_TASK_CONTROLLERS(CTGEN_TASK_LAW_WORK)
    CTGEN_ROBOT_ADAPTIVE_CONTROLLERS(CTGEN_ADAPTIVE_LAW_WORK)
    CTGEN_ROBOT_ROBUST_CONTROLLERS(CTGEN_TASK_LAW_WORK)
#if CTGEN_ROBOT_HAS_KINEMATICS
    CTGEN_FN_WORK(fk) fk_work;
#endif
#if CTGEN_ROBOT_NTHETA > 0
    CTGEN_FN_WORK(theta) theta_work;
#endif
    /** The adaptive laws' settings (ctgen_robot_set_adaptation; zero gains,
     * no bounds after init). */
    ctgen_adaptation adaptation;
    /** Where theta_hat starts: the controller's model, <r>_theta(ctrl_p),
     * clamped to the bounds; set when an adaptive controller is built. */
    ctgen_real theta_start[CTGEN_AT_LEAST_1(CTGEN_ROBOT_NTHETA)];
    /** The robust laws' bound on the model error's acceleration [rad/s^2]
     * and their boundary layer [rad/s] (ctgen_robot_set_robust; 0 and 1
     * after init: the law is then ct_pd). */
    ctgen_real rho;
    ctgen_real eps;
    /** Parameters of the simulated arm (passed to fd), length NP. */
    ctgen_real plant_p[CTGEN_AT_LEAST_1(CTGEN_ROBOT_NP)];
    /** Parameters the controller believes (passed to ct_pd), length NP;
     * differing from plant_p models a parameter mismatch. */
    ctgen_real ctrl_p[CTGEN_AT_LEAST_1(CTGEN_ROBOT_NP)];
    /** Gains of the controller built by ctgen_robot_controller. */
    ctgen_gains gains;
    /** Task-space laws: posture PD in the null space (length NQ; 1/s^2, 1/s)
     * and lambda of the damped least-squares inverse; zero after init, set
     * by ctgen_robot_set_task_gains. */
    ctgen_real kp_null[CTGEN_MAX_NQ];
    ctgen_real kv_null[CTGEN_MAX_NQ];
    ctgen_real damping;
} ctgen_robot;

/**
 * Name of the bound robot, e.g. "planar2".
 */
const char *ctgen_robot_name(void);

/** Number of joints, <R>_NQ. */
int ctgen_robot_nq(void);

/** Number of runtime parameters, <R>_NP (0 unless generated with
 * --symbolic-params). */
int ctgen_robot_np(void);

/**
 * Nominal parameter values, <R>_P_NOMINAL.
 *
 * Returns
 * -------
 * const ctgen_real*
 *     Static array of length ctgen_robot_np(), or NULL when NP == 0.
 */
const ctgen_real *ctgen_robot_nominal_params(void);

/**
 * Prepare a ctgen_robot: nominal plant and controller parameters, zero
 * gains.
 *
 * Parameters
 * ----------
 * robot : ctgen_robot*
 *     Caller-owned storage.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK, CTGEN_ERR_ARG for NULL, CTGEN_ERR_NQ when NQ exceeds
 *     CTGEN_MAX_NQ.
 */
ctgen_status ctgen_robot_init(ctgen_robot *robot);

/**
 * Set the parameters of the simulated arm (the plant's fd).
 *
 * Parameters
 * ----------
 * robot : ctgen_robot*
 *     Initialised robot.
 * p : const ctgen_real*
 *     Values in the header's parameter order, length np; finite.
 * np : int
 *     Must equal ctgen_robot_np() (so always an error when NP == 0).
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK or CTGEN_ERR_ARG.
 */
ctgen_status ctgen_robot_set_plant_params(ctgen_robot *robot,
                                          const ctgen_real *p, int np);

/**
 * Set the parameters the controller uses (its model of the arm). As
 * ctgen_robot_set_plant_params.
 */
ctgen_status ctgen_robot_set_ctrl_params(ctgen_robot *robot,
                                         const ctgen_real *p, int np);

/**
 * The robot's forward dynamics as a plant for ctgen_simulate.
 *
 * Parameters
 * ----------
 * robot : ctgen_robot*
 *     Initialised robot; must outlive the returned plant.
 *
 * Returns
 * -------
 * ctgen_plant
 *     nq = NQ, fd = <r>_fd with robot->plant_p.
 */
ctgen_plant ctgen_robot_plant(ctgen_robot *robot);

/** Number of controllers this robot has generated laws for. */
int ctgen_robot_controller_count(void);

/** Name of controller i, 0 <= i < ctgen_robot_controller_count(); NULL
 * otherwise. */
const char *ctgen_robot_controller_name(int i);

/**
 * Build a controller by name: any law of the generated header's
 * <R>_CONTROLLERS(X) or <R>_TASK_CONTROLLERS(X), e.g. "ct_pd", tau = M (ddqr + kv e' + kp e) + N with
 * e = qr - q, e' = dqr - dq (the header documents each law; a law with an
 * integral state z has n_state = NQ, an adaptive law n_state = NTHETA, its
 * estimate theta_hat, which starts at robot->theta_start, computed here).
 *
 * Parameters
 * ----------
 * robot : ctgen_robot*
 *     Initialised robot; must outlive the controller.
 * name : const char*
 *     Controller name.
 * gains : const ctgen_gains*
 *     Gains, first NQ entries used; copied into robot->gains (so all
 *     controllers of one ctgen_robot share them).
 * ctrl : ctgen_controller*
 *     Output.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK, CTGEN_ERR_ARG, or CTGEN_ERR_UNKNOWN_CONTROLLER.
 */
ctgen_status ctgen_robot_controller(ctgen_robot *robot, const char *name,
                                    const ctgen_gains *gains,
                                    ctgen_controller *ctrl);

/**
 * Set the null-space posture gains and the damping of the task-space laws.
 *
 * Parameters
 * ----------
 * robot : ctgen_robot*
 *     Initialised robot.
 * kp_null, kv_null : const ctgen_real*
 *     Length NQ, finite [1/s^2], [1/s].
 * damping : ctgen_real
 *     lambda of J# = J^T (J J^T + lambda^2 I)^-1, finite and >= 0.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK or CTGEN_ERR_ARG.
 */
ctgen_status ctgen_robot_set_task_gains(ctgen_robot *robot, const ctgen_real *kp_null,
                                        const ctgen_real *kv_null, ctgen_real damping);

/** Whether controller `name` is a task-space law (<R>_TASK_CONTROLLERS):
 * it tracks the task part of the reference and reads the task gains. */
int ctgen_robot_controller_is_task(const char *name);

/** Whether controller `name` is an adaptive law (<R>_ADAPTIVE_CONTROLLERS):
 * its state is theta_hat, it reads ctgen_robot_set_adaptation's settings. */
int ctgen_robot_controller_is_adaptive(const char *name);

/** Whether controller `name` reads the measured accelerations (an adaptive
 * computed torque, X(name, 1) in <R>_ADAPTIVE_CONTROLLERS): its update needs
 * ddq, given by the loop or to ctgen_controller_step; it takes kp and kv
 * from ctgen_gains, gamma and the bounds from ctgen_robot_set_adaptation. */
int ctgen_robot_controller_uses_acceleration(const char *name);

/** Whether controller `name` is a robust law (<R>_ROBUST_CONTROLLERS): it
 * reads ctgen_robot_set_robust's rho and eps besides kp and kv. */
int ctgen_robot_controller_is_robust(const char *name);

/**
 * The robust laws' settings.
 *
 * Parameters
 * ----------
 * robot : ctgen_robot*
 * rho : ctgen_real
 *     Bound on the model error's acceleration [rad/s^2], finite, >= 0.
 * eps : ctgen_real
 *     Boundary layer of z = B^T P x [rad/s], finite, > 0.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK or CTGEN_ERR_ARG.
 */
ctgen_status ctgen_robot_set_robust(ctgen_robot *robot, ctgen_real rho, ctgen_real eps);

/** Length of an adaptive law's estimate theta_hat, <R>_NTHETA (0 without
 * bodies). */
int ctgen_robot_ntheta(void);

/** Name of entry i of theta_hat (<R>_THETA_NAMES: "m1", "mx1", ..., "Ia<n>",
 * the columns of <r>_regressor); NULL outside 0..ntheta-1. */
const char *ctgen_robot_theta_name(int i);

/**
 * The settings of the adaptive laws, checked and copied into robot.
 *
 * Parameters
 * ----------
 * robot : ctgen_robot*
 *     Initialised robot.
 * adaptation : const ctgen_adaptation*
 *     First NQ entries of lambda and kd, finite and > 0; first NTHETA of
 *     gamma, finite and >= 0, and of lower <= upper (not NaN).
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK or CTGEN_ERR_ARG.
 */
ctgen_status ctgen_robot_set_adaptation(ctgen_robot *robot, const ctgen_adaptation *adaptation);

/**
 * The model's standard parameters, <r>_theta with the controller's
 * parameters: where an adaptive law's estimate starts.
 *
 * Parameters
 * ----------
 * robot : ctgen_robot*
 *     Initialised robot.
 * theta : ctgen_real*
 *     Output, length ctgen_robot_ntheta().
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK; CTGEN_ERR_ARG for NULL or a robot without bodies.
 */
ctgen_status ctgen_robot_theta(ctgen_robot *robot, ctgen_real *theta);

/** Whether the robot has the tip's kinematics (<R>_HAS_KINEMATICS). */
int ctgen_robot_has_kinematics(void);

/**
 * Forward kinematics of the tip frame, <r>_fk, with the controller's
 * parameters (a ctgen_fk_fn of task_trajectory.h; ctx is the ctgen_robot).
 *
 * Parameters
 * ----------
 * ctx : void*
 *     An initialised ctgen_robot.
 * q : const ctgen_real*
 *     Joint positions, length NQ.
 * p, R : ctgen_real*
 *     Output: position (3) [m], rotation (9, column-major) in the base frame.
 *
 * Returns
 * -------
 * int
 *     0 on success; CTGEN_ERR_ARG when the robot has no kinematics.
 */
int ctgen_robot_fk(void *ctx, const ctgen_real *q, ctgen_real *p, ctgen_real *R);

#endif /* CTGEN_ROBOT_BINDING_H */
