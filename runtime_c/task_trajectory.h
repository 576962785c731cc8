/*
 * task_trajectory.h -- Cartesian references of the tip frame for the
 * task-space laws (<r>_ct_task, <r>_osc): a straight line with a quintic
 * time law, a circle, and a pose-to-pose move whose orientation follows the
 * slerp; rotation matrices and rotation vectors; the task columns of the
 * CSV (x, xr, ex).
 *
 * Conventions: positions in m, in the base frame; rotations as 3x3
 * matrices, column-major (R[3*c + r]), whose columns are the frame's axes in
 * base coordinates; twists and accelerations as 6-vectors, linear (m/s,
 * m/s^2) then angular (rad/s, rad/s^2), in base coordinates (the generated
 * J's LOCAL_WORLD_ALIGNED). A rotation vector is axis times angle (rad),
 * angle in [0, pi]. C99, no allocation, no global mutable state.
 */
#ifndef CTGEN_TASK_TRAJECTORY_H
#define CTGEN_TASK_TRAJECTORY_H

#include "ctgen_runtime.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum ctgen_task_kind {
    /** p = p0 + s(t) delta, s the quintic 10u^3 - 15u^4 + 6u^5 of
     * u = t / move_time, held before and after; orientation held at R0. */
    CTGEN_TASK_LINE = 0,
    /** p = c + radius (cos phi u + sin phi w), phi = 2 pi t / period,
     * in the plane normal to `normal` through p0 (c = p0 - radius u, so it
     * starts at p0 with velocity 2 pi radius / period along w); orientation
     * held at R0. */
    CTGEN_TASK_CIRCLE,
    /** Position as CTGEN_TASK_LINE, orientation R = exp(s rotation) R0: the
     * slerp from R0 to R1 = exp(rotation) R0 (rotation a rotation vector in
     * base coordinates, |rotation| < pi), angular velocity s' rotation. */
    CTGEN_TASK_POSE
} ctgen_task_kind;

/** A Cartesian reference of the tip frame; build with
 * ctgen_task_trajectory_init. The joint part of every reference it gives is
 * the posture q_rest held in the null space (qr = q_rest, dqr = ddqr = 0). */
typedef struct ctgen_task_trajectory {
    ctgen_task_kind kind;
    int nq;
    ctgen_real q_rest[CTGEN_MAX_NQ]; /**< posture [rad] */
    ctgen_real p0[3];                /**< start position [m] */
    ctgen_real R0[9];                /**< start rotation */
    ctgen_real delta[3];             /**< line, pose: p1 - p0 [m] */
    ctgen_real rotation[3];          /**< pose: rotation vector of R1 R0^T [rad] */
    ctgen_real move_time;            /**< line, pose: duration [s], > 0 */
    ctgen_real radius;               /**< circle [m], > 0 */
    ctgen_real period;               /**< circle: one turn [s], > 0 */
    ctgen_real u[3], w[3];           /**< circle: in-plane unit axes, u x w = normal */
} ctgen_task_trajectory;

/** The settings of ctgen_task_trajectory_init. */
typedef struct ctgen_task_settings {
    ctgen_task_kind kind;
    ctgen_real delta[3];    /**< line, pose [m] */
    ctgen_real rotation[3]; /**< pose [rad], |rotation| < pi */
    ctgen_real move_time;   /**< line, pose [s], > 0 */
    ctgen_real radius;      /**< circle [m], > 0 */
    ctgen_real period;      /**< circle [s], > 0 */
    ctgen_real normal[3];   /**< circle: the plane's normal, non-zero */
} ctgen_task_settings;

/**
 * Build a Cartesian reference starting at the pose (p0, R0).
 *
 * Parameters
 * ----------
 * traj : ctgen_task_trajectory*
 *     Output.
 * settings : const ctgen_task_settings*
 *     Kind and its parameters; all finite.
 * nq : int
 *     Number of joints, 1..CTGEN_MAX_NQ.
 * q_rest : const ctgen_real*
 *     Posture, length nq [rad].
 * p0, R0 : const ctgen_real*
 *     Start pose, normally fk(q_rest): 3 and 9 (column-major) values.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK, CTGEN_ERR_NQ, or CTGEN_ERR_ARG (a non-finite value, a
 *     non-positive time, radius or period, a zero normal, |rotation| >= pi).
 */
ctgen_status ctgen_task_trajectory_init(ctgen_task_trajectory *traj,
                                        const ctgen_task_settings *settings,
                                        int nq, const ctgen_real *q_rest,
                                        const ctgen_real *p0,
                                        const ctgen_real *R0);

/**
 * The reference at time t: ref->task (p, R, v, a) and the posture as the
 * joint part (qr = q_rest, dqr = ddqr = 0).
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK, or CTGEN_ERR_ARG for an unknown kind.
 */
ctgen_status ctgen_task_trajectory_eval(const ctgen_task_trajectory *traj,
                                        ctgen_real t, ctgen_reference *ref);

/** out = exp(skew(v)) (Rodrigues), column-major; v a rotation vector [rad]. */
void ctgen_rotation_exp(const ctgen_real *v, ctgen_real *out);

/**
 * The rotation vector of a rotation matrix R (column-major), angle in
 * [0, pi]: from the skew part away from pi, from the symmetric part when
 * the angle exceeds pi/2 (accurate at pi, where the skew part vanishes).
 * The same formulas as the generated laws' error (ctgen.codegen.kinematics).
 */
void ctgen_rotation_vector(const ctgen_real *R, ctgen_real *out);

/** out = A B^T for 3x3 column-major matrices. */
void ctgen_rotation_times_transpose(const ctgen_real *A, const ctgen_real *B,
                                    ctgen_real *out);

/** Forward kinematics of the tip frame, p (3) and R (9, column-major) at q;
 * returns 0 on success (e.g. ctgen_robot_fk). */
typedef int (*ctgen_fk_fn)(void *ctx, const ctgen_real *q, ctgen_real *p,
                           ctgen_real *R);

/** Context of ctgen_task_columns: the tip's forward kinematics. */
typedef struct ctgen_task_logger {
    ctgen_fk_fn fk;
    void *ctx;
} ctgen_task_logger;

/**
 * The CSV's task columns of a logged row (a ctgen_task_columns_fn; ctx is a
 * ctgen_task_logger*): x = [p; rotation vector of R] at row->q, xr = [pr;
 * rotation vector of Rr] of row->ref->task, ex = [pr - p; rotation vector
 * of Rr R^T], the error the task laws act on. out: 18 values, x, xr, ex.
 * Returns 0 on success.
 */
int ctgen_task_columns(void *ctx, const ctgen_log_row *row, ctgen_real *out);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* CTGEN_TASK_TRAJECTORY_H */
