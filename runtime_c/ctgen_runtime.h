/*
 * ctgen_runtime.h -- public API of the ctgen C runtime.
 *
 * The runtime simulates a robot arm under a torque control law:
 * reference trajectories (trajectory.c), one RK4 step (rk4.c), the
 * closed-loop simulator with its three controller timings
 * (closed_loop.c), status strings (status.c) and a CSV row writer (csv.c).
 * It knows nothing about any particular robot: a generated robot is bound
 * to the callbacks declared here by robot_binding.c.
 *
 * Rules the whole runtime follows, so that it can run on firmware:
 * C99, no dynamic allocation, no global mutable state, every buffer sized
 * by CTGEN_MAX_NQ at compile time.
 *
 * Units: SI throughout. Angles in rad (prismatic joints: m), time in s,
 * velocities in rad/s, accelerations in rad/s^2, torques in N m (N).
 * Vectors are plain arrays of length nq, joint 1 first.
 */
#ifndef CTGEN_RUNTIME_H
#define CTGEN_RUNTIME_H

#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Floating-point type of the runtime; -DCTGEN_REAL=float for single
 * precision. The generated code's casadi_real must be the same type. */
#ifndef CTGEN_REAL
#define CTGEN_REAL double
#endif
typedef CTGEN_REAL ctgen_real;

/* Largest number of joints any buffer is sized for. */
#ifndef CTGEN_MAX_NQ
#define CTGEN_MAX_NQ 16
#endif

/* Largest number of controller states: an integral per joint, or an
 * adaptive law's estimate theta_hat, 13 standard parameters per joint. */
#ifndef CTGEN_MAX_NZ
#define CTGEN_MAX_NZ (13 * CTGEN_MAX_NQ)
#endif

/* Largest integrated state: [q; dq; controller state]. */
#define CTGEN_MAX_NX (2 * CTGEN_MAX_NQ + CTGEN_MAX_NZ)

/* Relative tolerance for "Ts is an integer multiple of h" (see
 * ctgen_simulate); float builds use a few ulps instead when larger. */
#define CTGEN_SAMPLE_RATIO_RTOL 1e-9

/* Upper bound on round(t_end / h), so the step counter fits a 32-bit long. */
#define CTGEN_MAX_STEPS 1000000000L

/* ------------------------------------------------------------------ */
/* Status codes                                                        */
/* ------------------------------------------------------------------ */

/** Result of every runtime call that can fail; 0 is success. Callbacks
 * (plant, torque law, row writer) also return 0 on success and non-zero
 * on failure. */
typedef enum ctgen_status {
    CTGEN_OK = 0,
    CTGEN_ERR_ARG,           /**< invalid argument (NULL, non-finite, out of range) */
    CTGEN_ERR_NQ,            /**< nq < 1, nq > CTGEN_MAX_NQ or sizes disagree */
    CTGEN_ERR_SAMPLE_PERIOD, /**< Ts not a positive integer multiple of h */
    CTGEN_ERR_PLANT,         /**< the plant (forward dynamics) callback failed */
    CTGEN_ERR_CONTROLLER,    /**< the torque law or controller-state callback failed */
    CTGEN_ERR_DIVERGED,      /**< the state became non-finite (NaN or inf) */
    CTGEN_ERR_LOG,           /**< the row callback asked to stop (e.g. I/O error) */
    CTGEN_ERR_UNKNOWN_CONTROLLER /**< no controller of that name is bound */
} ctgen_status;

/**
 * Human-readable description of a status code.
 *
 * Parameters
 * ----------
 * status : ctgen_status
 *     Any value, including ones outside the enum.
 *
 * Returns
 * -------
 * const char*
 *     Static string, never NULL.
 */
const char *ctgen_status_string(ctgen_status status);

/* ------------------------------------------------------------------ */
/* Reference trajectories (trajectory.c)                               */
/* ------------------------------------------------------------------ */

/** Task-space reference of the tip frame (read by the task-space laws
 * only; see task_trajectory.h): position p [m] and rotation R (3x3,
 * column-major) in the base frame, twist v and acceleration a (linear then
 * angular: m/s, rad/s; m/s^2, rad/s^2) in base coordinates. */
typedef struct ctgen_task_reference {
    ctgen_real p[3];
    ctgen_real R[9];
    ctgen_real v[6];
    ctgen_real a[6];
} ctgen_task_reference;

/** Reference at one instant: qr [rad], dqr [rad/s], ddqr [rad/s^2],
 * each of length nq (the rest of the arrays is unused); for a task-space
 * trajectory, qr is the posture held in the null space and `task` the
 * tip's reference. */
typedef struct ctgen_reference {
    ctgen_real qr[CTGEN_MAX_NQ];
    ctgen_real dqr[CTGEN_MAX_NQ];
    ctgen_real ddqr[CTGEN_MAX_NQ];
    ctgen_task_reference task;
} ctgen_reference;

typedef enum ctgen_trajectory_kind {
    CTGEN_TRAJ_SINE = 0,   /**< qr_i = offset_i + amp_i sin(2 pi t / period + phase_i) */
    CTGEN_TRAJ_QUINTIC,    /**< rest-to-rest quintic move q_start -> q_end */
    CTGEN_TRAJ_SAMPLES,    /**< a table of samples (t, qr, dqr, ddqr), interpolated */
    CTGEN_TRAJ_TASK        /**< a Cartesian reference (task_trajectory.h) */
} ctgen_trajectory_kind;

struct ctgen_task_trajectory;

/** Parameters of the sine trajectory. Arrays of length nq. */
typedef struct ctgen_sine_params {
    ctgen_real amp[CTGEN_MAX_NQ];    /**< amplitude [rad] */
    ctgen_real phase[CTGEN_MAX_NQ];  /**< phase [rad] */
    ctgen_real offset[CTGEN_MAX_NQ]; /**< offset [rad] */
    ctgen_real period;               /**< period [s], > 0, shared by all joints */
} ctgen_sine_params;

/** Parameters of the quintic point-to-point move. Arrays of length nq. */
typedef struct ctgen_quintic_params {
    ctgen_real q_start[CTGEN_MAX_NQ]; /**< position for t <= 0 [rad] */
    ctgen_real q_end[CTGEN_MAX_NQ];   /**< position for t >= move_time [rad] */
    ctgen_real move_time;             /**< duration of the move [s], > 0 */
} ctgen_quintic_params;

/** A reference given as samples, in memory the caller owns (on firmware a
 * const table in flash): sample k's joint i is at [k * nq + i]. */
typedef struct ctgen_samples {
    long n;                 /**< number of samples, >= 1 */
    const ctgen_real *t;    /**< n times [s], finite, strictly increasing */
    const ctgen_real *qr;   /**< n x nq positions [rad] */
    const ctgen_real *dqr;  /**< n x nq velocities [rad/s] */
    const ctgen_real *ddqr; /**< n x nq accelerations [rad/s^2] */
} ctgen_samples;

/** A reference trajectory; build it with ctgen_trajectory_init_*. Only
 * the member named by `kind` is meaningful. */
typedef struct ctgen_trajectory {
    ctgen_trajectory_kind kind;
    int nq;
    ctgen_sine_params sine;
    ctgen_quintic_params quintic;
    ctgen_samples samples;
    /** CTGEN_TRAJ_TASK: the Cartesian reference, owned by the caller. */
    const struct ctgen_task_trajectory *task;
} ctgen_trajectory;

/**
 * Wrap a Cartesian reference (ctgen_task_trajectory_init) as a trajectory
 * for ctgen_simulate; `task` must outlive `traj`.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK or CTGEN_ERR_ARG for NULL.
 */
ctgen_status ctgen_trajectory_init_task(ctgen_trajectory *traj,
                                        const struct ctgen_task_trajectory *task);

/**
 * Build a sine trajectory: qr_i(t) = offset_i + amp_i sin(2 pi t / period
 * + phase_i), with analytic dqr and ddqr. Example 3.4-1 of the book is
 * nq = 2, amp = 0.1, period = 2, phase = {0, pi/2}, offset = 0.
 *
 * Parameters
 * ----------
 * traj : ctgen_trajectory*
 *     Output.
 * nq : int
 *     Number of joints, 1..CTGEN_MAX_NQ.
 * amp, phase, offset : const ctgen_real*
 *     Arrays of length nq [rad]; finite.
 * period : ctgen_real
 *     Period [s]; finite and > 0.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK, CTGEN_ERR_NQ or CTGEN_ERR_ARG.
 */
ctgen_status ctgen_trajectory_init_sine(ctgen_trajectory *traj, int nq,
                                        const ctgen_real *amp,
                                        ctgen_real period,
                                        const ctgen_real *phase,
                                        const ctgen_real *offset);

/**
 * Build a rest-to-rest quintic move: qr = q_start + (q_end - q_start) s,
 * s = 10 u^3 - 15 u^4 + 6 u^5, u = t / move_time, so velocity and
 * acceleration are zero at both ends. Held at q_start for t < 0 and at
 * q_end for t > move_time.
 *
 * Parameters
 * ----------
 * traj : ctgen_trajectory*
 *     Output.
 * nq : int
 *     Number of joints, 1..CTGEN_MAX_NQ.
 * q_start, q_end : const ctgen_real*
 *     Arrays of length nq [rad]; finite.
 * move_time : ctgen_real
 *     Duration [s]; finite and > 0.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK, CTGEN_ERR_NQ or CTGEN_ERR_ARG.
 */
ctgen_status ctgen_trajectory_init_quintic(ctgen_trajectory *traj, int nq,
                                           const ctgen_real *q_start,
                                           const ctgen_real *q_end,
                                           ctgen_real move_time);

/**
 * Build a trajectory that follows samples (t_k, qr_k, dqr_k, ddqr_k).
 * Between t_k and t_k+1 each joint follows the quintic polynomial that
 * matches qr, dqr and ddqr at both samples (quintic Hermite interpolation):
 * qr, dqr and ddqr are the polynomial and its derivatives, so the reference
 * is consistent (dqr is the derivative of qr), twice continuously
 * differentiable, equal to the samples at the sample times, and exact for
 * polynomials up to degree five; the error is O(dt^6). Before t_0 and after
 * t_n-1 the reference is held at the first or last sample's qr, with dqr =
 * ddqr = 0. The arrays are not copied: they must outlive the trajectory.
 *
 * Parameters
 * ----------
 * traj : ctgen_trajectory*
 *     Output.
 * nq : int
 *     Number of joints, 1..CTGEN_MAX_NQ.
 * samples : const ctgen_samples*
 *     The table: n >= 1, every value finite, t strictly increasing.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK, CTGEN_ERR_NQ or CTGEN_ERR_ARG.
 */
ctgen_status ctgen_trajectory_init_samples(ctgen_trajectory *traj, int nq,
                                           const ctgen_samples *samples);

/**
 * Evaluate a trajectory and its analytic derivatives at time t.
 *
 * Parameters
 * ----------
 * traj : const ctgen_trajectory*
 *     Built by ctgen_trajectory_init_*.
 * t : ctgen_real
 *     Time [s]; any finite value.
 * ref : ctgen_reference*
 *     Output: qr, dqr, ddqr, first traj->nq entries written.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK, or CTGEN_ERR_ARG for an unknown kind.
 */
ctgen_status ctgen_trajectory_eval(const ctgen_trajectory *traj, ctgen_real t,
                                   ctgen_reference *ref);

/* ------------------------------------------------------------------ */
/* Integrator (rk4.c)                                                  */
/* ------------------------------------------------------------------ */

/**
 * First-order right-hand side xdot = f(t, x).
 *
 * Parameters
 * ----------
 * ctx : void*
 *     Caller's context.
 * t : ctgen_real
 *     Time [s].
 * x : const ctgen_real*
 *     State, length nx.
 * xdot : ctgen_real*
 *     Output, length nx.
 *
 * Returns
 * -------
 * int
 *     0 on success; a non-zero ctgen_status is passed through by the
 *     integrator unchanged.
 */
typedef int (*ctgen_ode_fn)(void *ctx, ctgen_real t, const ctgen_real *x,
                            ctgen_real *xdot);

/**
 * Joint accelerations of a second-order system, qdd = a(t, q, dq).
 * Arrays of length nq; return value as for ctgen_ode_fn.
 */
typedef int (*ctgen_accel_fn)(void *ctx, ctgen_real t, const ctgen_real *q,
                              const ctgen_real *dq, ctgen_real *qdd);

/**
 * One classical fixed-step fourth-order Runge-Kutta step of xdot = f(t, x),
 * stages at t, t + h/2, t + h/2, t + h.
 *
 * Parameters
 * ----------
 * f : ctgen_ode_fn
 *     Right-hand side.
 * ctx : void*
 *     Passed to f.
 * nx : int
 *     State size, 1..CTGEN_MAX_NX.
 * t : ctgen_real
 *     Time at the start of the step [s].
 * h : ctgen_real
 *     Step [s].
 * x : ctgen_real*
 *     State, length nx; x(t) on entry, x(t + h) on success. Unchanged
 *     when f fails.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK, CTGEN_ERR_NQ for a bad nx, or f's non-zero return value.
 */
ctgen_status ctgen_rk4_step(ctgen_ode_fn f, void *ctx, int nx, ctgen_real t,
                            ctgen_real h, ctgen_real *x);

/**
 * One RK4 step of a mechanical system, x = [q; dq], xdot = [dq; qdd].
 *
 * Parameters
 * ----------
 * accel : ctgen_accel_fn
 *     Gives qdd (e.g. the plant's forward dynamics under some torque).
 * ctx : void*
 *     Passed to accel.
 * nq : int
 *     Number of joints, 1..CTGEN_MAX_NQ.
 * t, h : ctgen_real
 *     Start time and step [s].
 * q, dq : ctgen_real*
 *     Positions [rad] and velocities [rad/s], length nq, advanced in place.
 *
 * Returns
 * -------
 * ctgen_status
 *     As ctgen_rk4_step.
 */
ctgen_status ctgen_rk4_step_mech(ctgen_accel_fn accel, void *ctx, int nq,
                                 ctgen_real t, ctgen_real h, ctgen_real *q,
                                 ctgen_real *dq);

/* ------------------------------------------------------------------ */
/* Plant and controller callbacks (closed_loop.c uses them)            */
/* ------------------------------------------------------------------ */

/**
 * Forward dynamics of the plant: qdd solving M(q) qdd + N(q, dq) = tau.
 * Arrays of length nq: q [rad], dq [rad/s], tau [N m], qdd [rad/s^2] out.
 * Returns 0 on success.
 */
typedef int (*ctgen_fd_fn)(void *ctx, const ctgen_real *q,
                           const ctgen_real *dq, const ctgen_real *tau,
                           ctgen_real *qdd);

/**
 * One step of a plant that integrates itself (MuJoCo's Euler and implicit
 * integrators): q, dq advanced in place from t to t + h under the torque
 * tau [N m], held over the step. Arrays of length nq. Returns 0 on success,
 * non-zero when the plant cannot take the step (its state went bad).
 */
typedef int (*ctgen_plant_step_fn)(void *ctx, ctgen_real t, ctgen_real h,
                                   const ctgen_real *tau, ctgen_real *q,
                                   ctgen_real *dq);

/** The simulated arm, one of two kinds. With fd (the generated forward
 * dynamics, or MuJoCo's mj_forward) the loop integrates it by RK4 and the
 * controller is evaluated at every stage, as the timing says. With step
 * instead (fd NULL) the plant integrates itself: the loop evaluates the
 * controller once per step, at its start, and holds the torque over it
 * (a controller state z then advances by forward Euler, or at samples). */
typedef struct ctgen_plant {
    int nq;                    /**< number of joints */
    ctgen_fd_fn fd;            /**< forward dynamics, or NULL */
    ctgen_plant_step_fn step;  /**< a step of its own, used when fd is NULL */
    void *ctx;                 /**< passed to fd or step (e.g. a ctgen_robot) */
} ctgen_plant;

/**
 * A torque law tau = law(t, q, dq, z, reference).
 *
 * Parameters
 * ----------
 * ctx : void*
 *     The controller's context.
 * t : ctgen_real
 *     Time at which the law is evaluated [s].
 * q, dq : const ctgen_real*
 *     Measured state, length nq.
 * z : const ctgen_real*
 *     Controller state, length n_state (not to be read when n_state = 0).
 * ref : const ctgen_reference*
 *     Reference the law tracks (qr, dqr, ddqr).
 * tau : ctgen_real*
 *     Output torques [N m], length nq.
 *
 * Returns
 * -------
 * int
 *     0 on success.
 */
typedef int (*ctgen_torque_fn)(void *ctx, ctgen_real t, const ctgen_real *q,
                               const ctgen_real *dq, const ctgen_real *z,
                               const ctgen_reference *ref, ctgen_real *tau);

/**
 * Derivative of the controller state, zdot = g(t, q, dq, ddq, z, reference)
 * (e.g. zdot = qr - q for an integral term). The arguments of
 * ctgen_torque_fn, and ddq: the measured joint accelerations [rad/s^2],
 * length nq, read only by a controller whose uses_acceleration is set (an
 * adaptive computed torque's update; NULL is allowed for the others). Output
 * zdot of length n_state. Returns 0 on success.
 */
typedef int (*ctgen_ctrl_state_fn)(void *ctx, ctgen_real t,
                                   const ctgen_real *q, const ctgen_real *dq,
                                   const ctgen_real *ddq,
                                   const ctgen_real *z,
                                   const ctgen_reference *ref,
                                   ctgen_real *zdot);

/**
 * Keep the controller state inside its set, in place, after each update
 * (an adaptive law's bounds on theta_hat: a clamp to the box). Returns 0 on
 * success.
 */
typedef int (*ctgen_ctrl_project_fn)(void *ctx, ctgen_real *z);

/** A controller: a torque law, optionally with its own state z (state0 at
 * t = 0, zero when state0 is NULL). In continuous and book timing z is
 * integrated with the plant by RK4 (by forward Euler over each step with a
 * plant that steps itself); in sampled timing it is updated once per sample
 * by forward Euler, z += Ts * zdot, as a digital controller would. After
 * every update project, when set, puts z back inside its set. A controller
 * with uses_acceleration reads the measured accelerations in state_deriv:
 * the loop gives the plant's own at each RK4 stage and, where the torque is
 * held (a plant that steps itself, sampled timing), the mean over the last
 * step, (dq(t) - dq(t - h)) / h, zero before the first. */
typedef struct ctgen_controller {
    const char *name;                /**< e.g. "ct_pd" */
    int nq;                          /**< number of joints */
    int n_state;                     /**< 0..CTGEN_MAX_NZ */
    ctgen_torque_fn torque;          /**< the torque law */
    ctgen_ctrl_state_fn state_deriv; /**< NULL when n_state == 0 */
    const ctgen_real *state0;        /**< z at t = 0, length n_state; NULL: zero */
    ctgen_ctrl_project_fn project;   /**< NULL: z is unconstrained */
    int uses_acceleration;           /**< 1: state_deriv reads ddq */
    void *ctx;                       /**< passed to every callback */
} ctgen_controller;

/**
 * The controller's state at t = 0 (state0, or zero), for a caller that
 * integrates it itself (firmware around ctgen_controller_step).
 *
 * Parameters
 * ----------
 * ctrl : const ctgen_controller*
 * z : ctgen_real*
 *     Output, length ctrl->n_state; may be NULL when n_state == 0.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK or CTGEN_ERR_ARG.
 */
ctgen_status ctgen_controller_initial_state(const ctgen_controller *ctrl, ctgen_real *z);

/** Diagonal gains, length nq. Computed-torque laws (ct_*): kp [1/s^2],
 * kv [1/s], ki [1/s^3]; torque-level laws (pd_gravity, pd_joint,
 * pid_joint): kp [N m/rad], kv [N m s/rad], ki [N m/(rad s)]. ki is read
 * only by the laws with an integral term. The task-space laws (ct_task,
 * osc) read the six task gains (x, y, z, rx, ry, rz; 1/s^2, 1/s) from the
 * first entries of kp and kv, and their null-space gains from
 * ctgen_robot_set_task_gains (robot_binding.h). */
typedef struct ctgen_gains {
    ctgen_real kp[CTGEN_MAX_NQ];
    ctgen_real kv[CTGEN_MAX_NQ];
    ctgen_real ki[CTGEN_MAX_NQ];
} ctgen_gains;

/* ------------------------------------------------------------------ */
/* Closed-loop simulation (closed_loop.c)                              */
/* ------------------------------------------------------------------ */

/** When the controller sees the state and the reference. The stages below
 * are those of the loop's RK4 of a plant's fd; a plant that steps itself
 * (ctgen_plant.step) has none, and its torque law is evaluated once per
 * step, at its start, in continuous and book timing alike. */
typedef enum ctgen_timing {
    /** Torque law at every RK4 stage, stage state and reference at the
     * stage time: exact continuous-time control. */
    CTGEN_TIMING_CONTINUOUS = 0,
    /** The book's TRESP scheme: torque law at every RK4 stage with the
     * stage state, but the reference sampled at the start of each step and
     * held over it (SYSINP once per Runge-Kutta period). The reference
     * lags by up to one step. */
    CTGEN_TIMING_BOOK,
    /** Digital controller: at t_k = k Ts it reads state and reference, its
     * torque is held (zero-order hold) while the plant integrates with
     * step h; Ts must be an integer multiple of h. */
    CTGEN_TIMING_SAMPLED
} ctgen_timing;

/** Settings of one simulation run; ctgen_sim_config_default fills them. */
typedef struct ctgen_sim_config {
    ctgen_timing timing;
    ctgen_real t_end;          /**< final time [s], > 0; steps = round(t_end / step) */
    ctgen_real step;           /**< RK4 step h [s], > 0 */
    ctgen_real sample_period;  /**< Ts [s] for sampled timing; 0 means Ts = h */
    long log_every;            /**< log a row every this many steps, >= 1 */
    ctgen_real q0[CTGEN_MAX_NQ];  /**< initial positions [rad], length nq */
    ctgen_real dq0[CTGEN_MAX_NQ]; /**< initial velocities [rad/s], length nq */
    /** Non-zero: every torque the controller commands is clipped to
     * [-tau_max_i, tau_max_i] before it reaches the plant (and the log). */
    int saturate;
    ctgen_real tau_max[CTGEN_MAX_NQ]; /**< torque limits [N m], > 0 when saturate */
    /** Disturbance tau_d(t) = dist_const + dist_amp sin(2 pi t / dist_period)
     * [N m], entering the plant as M qdd + N + tau_d = tau (Lewis eq. 3.4-2);
     * the sine term only when dist_period > 0. All zero by default. */
    ctgen_real dist_const[CTGEN_MAX_NQ];
    ctgen_real dist_amp[CTGEN_MAX_NQ];
    ctgen_real dist_period;
} ctgen_sim_config;

/** One logged row; the pointers are valid only during the row callback. */
typedef struct ctgen_log_row {
    int nq;
    long step;               /**< step index k; t = k h */
    ctgen_real t;            /**< time [s] */
    const ctgen_real *q;     /**< positions [rad], length nq */
    const ctgen_real *dq;    /**< velocities [rad/s], length nq */
    const ctgen_real *qr;    /**< reference at t [rad], length nq */
    const ctgen_real *e;     /**< tracking error qr - q [rad], length nq */
    /** Torque applied at the start of the step from t [N m], length nq:
     * sampled timing, the held torque; continuous and book, the torque law
     * at x(t) with the reference at t. */
    const ctgen_real *tau;
    /** The whole reference at t (its task part for task-space runs). */
    const ctgen_reference *ref;
    /** The controller's state at t, length n_state (NULL when 0). */
    int n_state;
    const ctgen_real *z;
} ctgen_log_row;

/**
 * Receives each logged row (at t = 0 and after every log_every steps).
 * Returns 0 to continue; non-zero stops the simulation with CTGEN_ERR_LOG.
 */
typedef int (*ctgen_row_fn)(void *ctx, const ctgen_log_row *row);

/** What a run reached; on failure, the last good state. */
typedef struct ctgen_sim_result {
    long steps_done;              /**< completed RK4 steps */
    long steps_total;             /**< round(t_end / h) */
    ctgen_real t;                 /**< time of q, dq [s] */
    ctgen_real q[CTGEN_MAX_NQ];   /**< final positions [rad] */
    ctgen_real dq[CTGEN_MAX_NQ];  /**< final velocities [rad/s] */
    ctgen_real z[CTGEN_MAX_NZ];   /**< final controller state */
} ctgen_sim_result;

/**
 * Defaults matching Example 3.4-1: book timing, t_end = 5 s, h = 1 ms,
 * Ts = h, log every step, zero initial state.
 *
 * Parameters
 * ----------
 * cfg : ctgen_sim_config*
 *     Output.
 */
void ctgen_sim_config_default(ctgen_sim_config *cfg);

/**
 * Number of RK4 steps and sample ratio a configuration implies, checked.
 *
 * Parameters
 * ----------
 * cfg : const ctgen_sim_config*
 *     Settings to check (t_end, step, sample_period, log_every).
 * n_steps : long*
 *     Output, round(t_end / h) >= 1; may be NULL.
 * steps_per_sample : long*
 *     Output, Ts / h (1 unless sampled); may be NULL.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK; CTGEN_ERR_ARG for non-finite or non-positive t_end or h,
 *     fewer than 1 or more than CTGEN_MAX_STEPS steps, log_every < 1;
 *     CTGEN_ERR_SAMPLE_PERIOD when sampled and Ts is not a positive
 *     integer multiple of h within relative CTGEN_SAMPLE_RATIO_RTOL;
 *     CTGEN_ERR_ARG for a torque limit that is not positive and finite
 *     (when saturate) or a non-finite disturbance setting.
 */
ctgen_status ctgen_sim_check_config(const ctgen_sim_config *cfg,
                                    long *n_steps, long *steps_per_sample);

/**
 * Simulate the closed loop from cfg->q0, cfg->dq0 at t = 0 to
 * t = round(t_end / h) h, with fixed-step RK4 of the plant's fd (or the
 * plant's own step: ctgen_plant) and the controller timing of cfg->timing,
 * handing logged rows to row_fn.
 *
 * Parameters
 * ----------
 * cfg : const ctgen_sim_config*
 *     Settings (see ctgen_sim_check_config).
 * plant : const ctgen_plant*
 *     The simulated arm.
 * ctrl : const ctgen_controller*
 *     The controller; same nq as the plant.
 * traj : const ctgen_trajectory*
 *     Reference; same nq as the plant.
 * row_fn : ctgen_row_fn
 *     Row callback; NULL logs nothing.
 * row_ctx : void*
 *     Passed to row_fn.
 * result : ctgen_sim_result*
 *     Output; may be NULL.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK; any error of ctgen_sim_check_config; CTGEN_ERR_NQ for
 *     mismatched sizes; CTGEN_ERR_ARG for a plant with neither fd nor step
 *     or a non-finite initial state;
 *     CTGEN_ERR_PLANT or CTGEN_ERR_CONTROLLER when a callback fails;
 *     CTGEN_ERR_DIVERGED when the state becomes non-finite after a step
 *     (result then holds the last finite state); CTGEN_ERR_LOG when row_fn
 *     returns non-zero.
 */
ctgen_status ctgen_simulate(const ctgen_sim_config *cfg,
                            const ctgen_plant *plant,
                            const ctgen_controller *ctrl,
                            const ctgen_trajectory *traj,
                            ctgen_row_fn row_fn, void *row_ctx,
                            ctgen_sim_result *result);

/* ------------------------------------------------------------------ */
/* Digital controller step (controller_step.c), for firmware           */
/* ------------------------------------------------------------------ */

/**
 * One sample of a digital controller: tau = law(t, q, dq, z, ref), clipped
 * to [-tau_max, tau_max] when tau_max is given, then z += ts * zdot (forward
 * Euler, zdot evaluated before z moves). Call it every Ts and hold tau
 * until the next call; ctgen_simulate's sampled timing does exactly this.
 *
 * Parameters
 * ----------
 * ctrl : const ctgen_controller*
 *     The law (e.g. from ctgen_robot_controller).
 * t : ctgen_real
 *     Sample time [s].
 * ts : ctgen_real
 *     Sample period [s], >= 0; 0 leaves z unchanged.
 * q, dq : const ctgen_real*
 *     Measured state, length nq.
 * ddq : const ctgen_real*
 *     Measured accelerations [rad/s^2], length nq (differentiated velocity
 *     or an estimator's), read by a controller with uses_acceleration when z
 *     advances; NULL for the others.
 * ref : const ctgen_reference*
 *     Reference at t.
 * tau_max : const ctgen_real*
 *     Torque limits [N m], length nq, > 0; NULL for none.
 * z : ctgen_real*
 *     Controller state, length n_state, advanced in place and projected
 *     (set it with ctgen_controller_initial_state at start); may be NULL
 *     when n_state == 0.
 * tau : ctgen_real*
 *     Output torque [N m], length nq.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK, CTGEN_ERR_ARG, or CTGEN_ERR_CONTROLLER when the law fails.
 */
ctgen_status ctgen_controller_step(const ctgen_controller *ctrl, ctgen_real t,
                                   ctgen_real ts, const ctgen_real *q,
                                   const ctgen_real *dq, const ctgen_real *ddq,
                                   const ctgen_reference *ref,
                                   const ctgen_real *tau_max, ctgen_real *z,
                                   ctgen_real *tau);

/**
 * Clip tau to [-tau_max_i, tau_max_i] in place (torque saturation; used by
 * ctgen_simulate when cfg->saturate, and by ctgen_controller_step).
 *
 * Parameters
 * ----------
 * tau : ctgen_real*
 *     Torques [N m], length nq, modified in place.
 * tau_max : const ctgen_real*
 *     Limits [N m], length nq, > 0.
 * nq : int
 *     Number of joints, 0..CTGEN_MAX_NQ.
 */
void ctgen_saturate(ctgen_real *tau, const ctgen_real *tau_max, int nq);

/* ------------------------------------------------------------------ */
/* Measurement noise (noise.c)                                         */
/* ------------------------------------------------------------------ */

/** A seeded pseudo-random generator (SplitMix64, Steele, Lea and Flood
 * 2014): 64 bits of state, owned by the caller; the same seed gives the
 * same integers on every platform. */
typedef struct ctgen_rng {
    uint64_t state;
} ctgen_rng;

/** Start a generator from a seed (any value). */
void ctgen_rng_seed(ctgen_rng *rng, uint64_t seed);

/** The next 64 pseudo-random bits. */
uint64_t ctgen_rng_next(ctgen_rng *rng);

/** A uniform number in the open interval (0, 1), from the top 53 bits
 * (24 in float builds) of the next draw: (k + 1/2) / 2^53. */
ctgen_real ctgen_rng_uniform(ctgen_rng *rng);

/** A standard normal number by Box-Muller, sqrt(-2 ln u1) cos(2 pi u2),
 * from two uniforms (the sine companion is not kept, so a draw depends only
 * on the state). The integers are the same everywhere; the normal follows
 * the platform's log, sqrt and cos, correct to an ulp or so. */
ctgen_real ctgen_rng_gaussian(ctgen_rng *rng);

/** Gaussian measurement noise on q, dq and tau: standard deviations per
 * joint, and a seed. The noise of sample k (t = k h) is a pure function of
 * (seed, k): the same in the log and in the feedback, whatever else is
 * drawn or how often. */
typedef struct ctgen_noise {
    uint64_t seed;
    int nq;
    ctgen_real std_q[CTGEN_MAX_NQ];   /**< [rad], >= 0 */
    ctgen_real std_dq[CTGEN_MAX_NQ];  /**< [rad/s], >= 0 */
    ctgen_real std_tau[CTGEN_MAX_NQ]; /**< [N m], >= 0 */
} ctgen_noise;

/**
 * Set up noise. Any of the std arrays may be NULL (no noise there).
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK, CTGEN_ERR_NQ, or CTGEN_ERR_ARG for a NULL noise or a std
 *     that is negative or not finite.
 */
ctgen_status ctgen_noise_init(ctgen_noise *noise, int nq, uint64_t seed,
                              const ctgen_real *std_q, const ctgen_real *std_dq,
                              const ctgen_real *std_tau);

/**
 * The noise of sample k: a generator seeded from (seed, k) draws nq normals
 * for q, then nq for dq, then nq for tau (always all three, so that one
 * channel's noise does not depend on whether another is on), each scaled
 * by its standard deviation. Outputs of length nq; any may be NULL.
 */
void ctgen_noise_at(const ctgen_noise *noise, long k, ctgen_real *n_q,
                    ctgen_real *n_dq, ctgen_real *n_tau);

/** A row filter: adds the noise of row->step to the logged q, dq and tau
 * and hands the row on; e stays the true tracking error qr - q. */
typedef struct ctgen_noisy_log {
    const ctgen_noise *noise;
    ctgen_row_fn row_fn;  /**< where the noisy rows go */
    void *row_ctx;
} ctgen_noisy_log;

/** Row callback for ctgen_simulate (ctx is a ctgen_noisy_log*); returns
 * what the wrapped callback returns. */
int ctgen_noisy_log_row(void *ctx, const ctgen_log_row *row);

/** A controller that sees measured positions and velocities, q + n_q and
 * dq + n_dq, where the noise is sampled on the grid t_k = k step and held
 * between samples (the noise of sample floor(t / step + 1/4), so that RK4's
 * stages in [t_k, t_k+1) read sample k's). */
typedef struct ctgen_noisy_feedback {
    const ctgen_noise *noise;
    const ctgen_controller *inner;
    ctgen_real step;  /**< sample grid [s], > 0: the simulation step */
} ctgen_noisy_feedback;

/**
 * Wrap a controller so that it sees noisy feedback. fb holds the wrapped
 * controller's context and must outlive out; so must inner and noise.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK, or CTGEN_ERR_ARG for NULL arguments, mismatched nq or a step
 *     that is not positive and finite.
 */
ctgen_status ctgen_noisy_controller(ctgen_noisy_feedback *fb,
                                    const ctgen_controller *inner,
                                    const ctgen_noise *noise, ctgen_real step,
                                    ctgen_controller *out);

/* ------------------------------------------------------------------ */
/* CSV output (csv.c)                                                  */
/* ------------------------------------------------------------------ */

/** Extra columns of a row: the task columns x1..x6, xr1..xr6, ex1..ex6
 * into out[18] (ctgen_task_columns, task_trajectory.h). Returns 0 on success. */
typedef int (*ctgen_task_columns_fn)(void *ctx, const ctgen_log_row *row,
                                     ctgen_real *out);

/** Most columns a ctgen_csv_columns may add: an adaptive law's s (nq) and
 * theta_hat (up to CTGEN_MAX_NZ). */
#define CTGEN_CSV_MAX_COLUMNS (CTGEN_MAX_NQ + CTGEN_MAX_NZ)

/** Columns a program adds after the others (an adaptive law's s and
 * theta_hat: sim_main.c): count names for the header, and values(ctx, row,
 * out) filling out[count] for each row (0 on success). */
typedef struct ctgen_csv_columns {
    int count;                 /**< 1..CTGEN_CSV_MAX_COLUMNS */
    const char *const *names;  /**< header names: no comma, quote or line break */
    int (*values)(void *ctx, const ctgen_log_row *row, ctgen_real *out);
    void *ctx;                 /**< passed to values */
} ctgen_csv_columns;

/** State of a CSV writer; the caller owns it. */
typedef struct ctgen_csv_writer {
    FILE *out;   /**< destination stream */
    int nq;      /**< number of joints, for checking rows */
    ctgen_task_columns_fn task; /**< NULL: joint columns only */
    void *task_ctx;             /**< passed to task */
    const ctgen_csv_columns *extra; /**< NULL: none */
} ctgen_csv_writer;

/**
 * Start a CSV table with the joint columns, the task columns when task is
 * not NULL (as ctgen_csv_begin_task), then extra's columns when extra is
 * not NULL; as ctgen_csv_begin otherwise. extra must outlive the writer.
 *
 * Returns
 * -------
 * ctgen_status
 *     As ctgen_csv_begin; CTGEN_ERR_ARG for an extra without names or
 *     values, or with a count outside 1..CTGEN_CSV_MAX_COLUMNS.
 */
ctgen_status ctgen_csv_begin_columns(ctgen_csv_writer *writer, FILE *out, int nq,
                                     ctgen_task_columns_fn task, void *task_ctx,
                                     const ctgen_csv_columns *extra);

/**
 * Start a CSV table with the task columns after the joint ones:
 * t,q..,dq..,qr..,e..,tau..,x1..x6,xr1..xr6,ex1..ex6; every row then calls
 * task(task_ctx, row, out) for them. As ctgen_csv_begin otherwise.
 */
ctgen_status ctgen_csv_begin_task(ctgen_csv_writer *writer, FILE *out, int nq,
                                  ctgen_task_columns_fn task, void *task_ctx);

/**
 * Start a CSV table: writes the header
 * t,q1..qn,dq1..dqn,qr1..qrn,e1..en,tau1..taun.
 *
 * Parameters
 * ----------
 * writer : ctgen_csv_writer*
 *     Output.
 * out : FILE*
 *     Open stream.
 * nq : int
 *     Number of joints, 1..CTGEN_MAX_NQ.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK, CTGEN_ERR_NQ, CTGEN_ERR_ARG, or CTGEN_ERR_LOG on an I/O error.
 */
ctgen_status ctgen_csv_begin(ctgen_csv_writer *writer, FILE *out, int nq);

/**
 * Row callback for ctgen_simulate (ctx is a ctgen_csv_writer*): one line,
 * every number printed with "%.17g" so it reads back exactly.
 *
 * Returns
 * -------
 * int
 *     0 on success, non-zero on an I/O error or a row of the wrong size.
 */
int ctgen_csv_write_row(void *ctx, const ctgen_log_row *row);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* CTGEN_RUNTIME_H */
