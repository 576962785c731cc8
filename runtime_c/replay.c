/*
 * replay.c -- a torque sequence played open loop on ONE bound robot: the
 * runtime's RK4 (ctgen_rk4_step_mech, rk4.c) of the generated forward
 * dynamics <r>_fd, one step per sample with the torque held over it.
 *
 * It knows no robot: like call_main.c and bench_main.c it reaches the
 * generated code through robot_binding.h's names (compile with
 * -DCTGEN_ROBOT=<r> -DCTGEN_ROBOT_UC=<R> -DCTGEN_ROBOT_HEADER='"<r>.h"'
 * -I<generated folder>), and it needs rk4.c and the object of <r>_fd only,
 * not robot_binding.c. docs/examples/ur5_min_effort.py builds it as a shared
 * library for ctypes and replays an optimiser's torques with it:
 *
 *   cc -std=c99 -O2 -Wall -Wextra -Werror -pedantic -fPIC -shared \
 *      -I runtime_c -I GEN -DCTGEN_ROBOT=ur5 -DCTGEN_ROBOT_UC=UR5 \
 *      -DCTGEN_ROBOT_HEADER='"ur5.h"' runtime_c/replay.c runtime_c/rk4.c \
 *      ur5_fd.o -o libreplay.so -lm
 *
 * No allocation, no global mutable state: the work lives on the stack.
 */
#include <math.h>
#include <stddef.h>

#include "robot_binding.h"

/* fd's work and the torque held over the current step. */
typedef struct replay_context {
    CTGEN_FN_WORK(fd) work;
    const ctgen_real *tau;
    const ctgen_real *p;
} replay_context;

static int replay_accel(void *ctx, ctgen_real t, const ctgen_real *q,
                        const ctgen_real *dq, ctgen_real *qdd)
{
    replay_context *c = (replay_context *)ctx;
    (void)t;
    c->work.arg[0] = q;
    c->work.arg[1] = dq;
    c->work.arg[2] = c->tau;
#if CTGEN_ROBOT_NP > 0
    c->work.arg[3] = c->p;
#endif
    c->work.res[0] = qdd;
    return CTGEN_FN(fd)(c->work.arg, c->work.res, c->work.iw, c->work.w, 0)
               ? CTGEN_ERR_PLANT : 0;
}

/** Number of joints of the bound robot, <R>_NQ. */
int ctgen_replay_nq(void)
{
    return CTGEN_ROBOT_NQ;
}

/** Number of runtime parameters, <R>_NP (0 unless generated with
 * --symbolic-params). */
int ctgen_replay_np(void)
{
    return CTGEN_ROBOT_NP;
}

/**
 * Play `steps` torques open loop from (q, dq).
 *
 * Parameters
 * ----------
 * steps : long
 *     Number of steps, >= 0.
 * h : ctgen_real
 *     Step [s], finite and > 0; step k runs from k h to (k + 1) h.
 * tau : const ctgen_real*
 *     steps x NQ torques [N m or N], row k held over step k (row-major).
 * p : const ctgen_real*
 *     The NP parameters of fd in the header's order (its <R>_P_NOMINAL are
 *     the spec's values); unused, may be NULL, when NP = 0.
 * q, dq : ctgen_real*
 *     NQ positions [rad or m] and velocities [rad/s or m/s]: the start on
 *     entry, the state after the last good step on return.
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK; CTGEN_ERR_ARG for a bad argument, CTGEN_ERR_PLANT when fd
 *     fails, CTGEN_ERR_DIVERGED when the state is no longer finite.
 */
ctgen_status ctgen_replay(long steps, ctgen_real h, const ctgen_real *tau,
                          const ctgen_real *p, ctgen_real *q, ctgen_real *dq)
{
    replay_context c;
    long k;
    int i;
    ctgen_status st;
    if (steps < 0 || !(h > 0) || !isfinite(h) || q == NULL || dq == NULL ||
        (steps > 0 && tau == NULL) || (CTGEN_ROBOT_NP > 0 && p == NULL)) {
        return CTGEN_ERR_ARG;
    }
    c.p = p;
    for (k = 0; k < steps; ++k) {
        c.tau = tau + k * CTGEN_ROBOT_NQ;
        st = ctgen_rk4_step_mech(replay_accel, &c, CTGEN_ROBOT_NQ,
                                 (ctgen_real)k * h, h, q, dq);
        if (st != CTGEN_OK) {
            return st;
        }
        for (i = 0; i < CTGEN_ROBOT_NQ; ++i) {
            if (!isfinite(q[i]) || !isfinite(dq[i])) {
                return CTGEN_ERR_DIVERGED;
            }
        }
    }
    return CTGEN_OK;
}
