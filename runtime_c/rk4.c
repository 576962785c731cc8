/* rk4.c -- one classical fixed-step fourth-order Runge-Kutta step. */
#include "ctgen_math.h"

/* xs = x + a * k, the state at which the next stage is evaluated. */
static void stage_state(int nx, const ctgen_real *x, ctgen_real a,
                        const ctgen_real *k, ctgen_real *xs)
{
    int i;
    for (i = 0; i < nx; ++i) {
        xs[i] = x[i] + a * k[i];
    }
}

ctgen_status ctgen_rk4_step(ctgen_ode_fn f, void *ctx, int nx, ctgen_real t,
                            ctgen_real h, ctgen_real *x)
{
    ctgen_real k1[CTGEN_MAX_NX], k2[CTGEN_MAX_NX], k3[CTGEN_MAX_NX],
        k4[CTGEN_MAX_NX], xs[CTGEN_MAX_NX];
    const ctgen_real half = CTGEN_R(0.5) * h;
    const ctgen_real t_mid = t + half;
    const ctgen_real sixth = h / CTGEN_R(6);
    int rc, i;

    if (f == NULL || x == NULL) {
        return CTGEN_ERR_ARG;
    }
    if (nx < 1 || nx > CTGEN_MAX_NX) {
        return CTGEN_ERR_NQ;
    }
    /* x is only written after all four stages succeed, so a failing
     * callback leaves the caller with the last good state. */
    if ((rc = f(ctx, t, x, k1)) != 0) {
        return (ctgen_status)rc;
    }
    stage_state(nx, x, half, k1, xs);
    if ((rc = f(ctx, t_mid, xs, k2)) != 0) {
        return (ctgen_status)rc;
    }
    stage_state(nx, x, half, k2, xs);
    if ((rc = f(ctx, t_mid, xs, k3)) != 0) {
        return (ctgen_status)rc;
    }
    stage_state(nx, x, h, k3, xs);
    if ((rc = f(ctx, t + h, xs, k4)) != 0) {
        return (ctgen_status)rc;
    }
    for (i = 0; i < nx; ++i) {
        x[i] += sixth * (k1[i] + CTGEN_R(2) * (k2[i] + k3[i]) + k4[i]);
    }
    return CTGEN_OK;
}

/* Adapter from a second-order accel callback to a first-order ODE on
 * x = [q; dq]. */
typedef struct mech_ode {
    ctgen_accel_fn accel;
    void *ctx;
    int nq;
} mech_ode;

static int mech_rhs(void *ctx, ctgen_real t, const ctgen_real *x,
                    ctgen_real *xdot)
{
    const mech_ode *m = (const mech_ode *)ctx;
    int i;
    for (i = 0; i < m->nq; ++i) {
        xdot[i] = x[m->nq + i];
    }
    return m->accel(m->ctx, t, x, x + m->nq, xdot + m->nq);
}

ctgen_status ctgen_rk4_step_mech(ctgen_accel_fn accel, void *ctx, int nq,
                                 ctgen_real t, ctgen_real h, ctgen_real *q,
                                 ctgen_real *dq)
{
    ctgen_real x[2 * CTGEN_MAX_NQ];
    mech_ode m;
    ctgen_status st;
    int i;

    if (accel == NULL || q == NULL || dq == NULL) {
        return CTGEN_ERR_ARG;
    }
    if (nq < 1 || nq > CTGEN_MAX_NQ) {
        return CTGEN_ERR_NQ;
    }
    m.accel = accel;
    m.ctx = ctx;
    m.nq = nq;
    for (i = 0; i < nq; ++i) {
        x[i] = q[i];
        x[nq + i] = dq[i];
    }
    st = ctgen_rk4_step(mech_rhs, &m, 2 * nq, t, h, x);
    if (st != CTGEN_OK) {
        return st;
    }
    for (i = 0; i < nq; ++i) {
        q[i] = x[i];
        dq[i] = x[nq + i];
    }
    return CTGEN_OK;
}
