/* trajectory.c -- reference trajectories qr(t) with analytic dqr, ddqr. */
#include "ctgen_math.h"
#include "task_trajectory.h"

static int nq_in_range(int nq)
{
    return nq >= 1 && nq <= CTGEN_MAX_NQ;
}

static int all_finite(const ctgen_real *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!ctgen_is_finite(v[i])) {
            return 0;
        }
    }
    return 1;
}

/* Zero every field first so unused array tails are deterministic; field by
 * field, since a struct assignment is a memcpy call on many targets and the
 * firmware library calls nothing beyond libm. */
static void clear_trajectory(ctgen_trajectory *traj)
{
    int i;
    traj->samples.n = 0;
    traj->samples.t = NULL;
    traj->samples.qr = NULL;
    traj->samples.dqr = NULL;
    traj->samples.ddqr = NULL;
    traj->sine.period = 0;
    traj->quintic.move_time = 0;
    traj->task = NULL;
    for (i = 0; i < CTGEN_MAX_NQ; ++i) {
        traj->sine.amp[i] = 0;
        traj->sine.phase[i] = 0;
        traj->sine.offset[i] = 0;
        traj->quintic.q_start[i] = 0;
        traj->quintic.q_end[i] = 0;
    }
}

ctgen_status ctgen_trajectory_init_sine(ctgen_trajectory *traj, int nq,
                                        const ctgen_real *amp,
                                        ctgen_real period,
                                        const ctgen_real *phase,
                                        const ctgen_real *offset)
{
    int i;
    if (traj == NULL || amp == NULL || phase == NULL || offset == NULL) {
        return CTGEN_ERR_ARG;
    }
    if (!nq_in_range(nq)) {
        return CTGEN_ERR_NQ;
    }
    if (!all_finite(amp, nq) || !all_finite(phase, nq) || !all_finite(offset, nq)
        || !ctgen_is_finite(period) || !(period > 0)) {
        return CTGEN_ERR_ARG;
    }
    clear_trajectory(traj);
    traj->kind = CTGEN_TRAJ_SINE;
    traj->nq = nq;
    traj->sine.period = period;
    for (i = 0; i < nq; ++i) {
        traj->sine.amp[i] = amp[i];
        traj->sine.phase[i] = phase[i];
        traj->sine.offset[i] = offset[i];
    }
    return CTGEN_OK;
}

ctgen_status ctgen_trajectory_init_quintic(ctgen_trajectory *traj, int nq,
                                           const ctgen_real *q_start,
                                           const ctgen_real *q_end,
                                           ctgen_real move_time)
{
    int i;
    if (traj == NULL || q_start == NULL || q_end == NULL) {
        return CTGEN_ERR_ARG;
    }
    if (!nq_in_range(nq)) {
        return CTGEN_ERR_NQ;
    }
    if (!all_finite(q_start, nq) || !all_finite(q_end, nq)
        || !ctgen_is_finite(move_time) || !(move_time > 0)) {
        return CTGEN_ERR_ARG;
    }
    clear_trajectory(traj);
    traj->kind = CTGEN_TRAJ_QUINTIC;
    traj->nq = nq;
    traj->quintic.move_time = move_time;
    for (i = 0; i < nq; ++i) {
        traj->quintic.q_start[i] = q_start[i];
        traj->quintic.q_end[i] = q_end[i];
    }
    return CTGEN_OK;
}

static void eval_sine(const ctgen_trajectory *traj, ctgen_real t,
                      ctgen_reference *ref)
{
    const ctgen_sine_params *p = &traj->sine;
    const ctgen_real omega = CTGEN_R(2) * CTGEN_PI / p->period; /* rad/s */
    int i;
    for (i = 0; i < traj->nq; ++i) {
        const ctgen_real angle = omega * t + p->phase[i];
        const ctgen_real s = ctgen_sin(angle);
        const ctgen_real c = ctgen_cos(angle);
        ref->qr[i] = p->offset[i] + p->amp[i] * s;
        ref->dqr[i] = p->amp[i] * omega * c;
        ref->ddqr[i] = -p->amp[i] * omega * omega * s;
    }
}

/* Blend s(u) = 10u^3 - 15u^4 + 6u^5 and its u-derivatives; u is clamped to
 * [0, 1] by the caller, so the move is held at both ends. */
static void quintic_blend(ctgen_real u, ctgen_real *s, ctgen_real *ds,
                          ctgen_real *dds)
{
    const ctgen_real u2 = u * u;
    const ctgen_real u3 = u2 * u;
    *s = u3 * (CTGEN_R(10) + u * (CTGEN_R(-15) + CTGEN_R(6) * u));
    *ds = u2 * (CTGEN_R(30) + u * (CTGEN_R(-60) + CTGEN_R(30) * u));
    *dds = u * (CTGEN_R(60) + u * (CTGEN_R(-180) + CTGEN_R(120) * u));
}

static void eval_quintic(const ctgen_trajectory *traj, ctgen_real t,
                         ctgen_reference *ref)
{
    const ctgen_quintic_params *p = &traj->quintic;
    const ctgen_real T = p->move_time;
    ctgen_real s = 0, ds = 0, dds = 0;
    int i;
    if (t >= T) {
        s = 1;
    } else if (t > 0) {
        quintic_blend(t / T, &s, &ds, &dds);
    }
    for (i = 0; i < traj->nq; ++i) {
        const ctgen_real delta = p->q_end[i] - p->q_start[i];
        ref->qr[i] = p->q_start[i] + delta * s;
        ref->dqr[i] = delta * ds / T;
        ref->ddqr[i] = delta * dds / (T * T);
    }
}

/* Every time finite and strictly increasing, every value finite. */
static int samples_valid(const ctgen_samples *s, int nq)
{
    long k;
    if (s->n < 1 || s->t == NULL || s->qr == NULL || s->dqr == NULL || s->ddqr == NULL) {
        return 0;
    }
    for (k = 0; k < s->n; ++k) {
        const long row = k * nq;
        if (!ctgen_is_finite(s->t[k]) || (k > 0 && !(s->t[k] > s->t[k - 1]))
            || !all_finite(s->qr + row, nq) || !all_finite(s->dqr + row, nq)
            || !all_finite(s->ddqr + row, nq)) {
            return 0;
        }
    }
    return 1;
}

ctgen_status ctgen_trajectory_init_samples(ctgen_trajectory *traj, int nq,
                                           const ctgen_samples *samples)
{
    if (traj == NULL || samples == NULL) {
        return CTGEN_ERR_ARG;
    }
    if (!nq_in_range(nq)) {
        return CTGEN_ERR_NQ;
    }
    if (!samples_valid(samples, nq)) {
        return CTGEN_ERR_ARG;
    }
    clear_trajectory(traj);
    traj->kind = CTGEN_TRAJ_SAMPLES;
    traj->nq = nq;
    /* Field by field: a struct assignment may be a memcpy call (firmware). */
    traj->samples.n = samples->n;
    traj->samples.t = samples->t;
    traj->samples.qr = samples->qr;
    traj->samples.dqr = samples->dqr;
    traj->samples.ddqr = samples->ddqr;
    return CTGEN_OK;
}

/* Hold sample k: its position, at rest. */
static void hold_sample(const ctgen_trajectory *traj, long k, ctgen_reference *ref)
{
    int i;
    for (i = 0; i < traj->nq; ++i) {
        ref->qr[i] = traj->samples.qr[k * traj->nq + i];
        ref->dqr[i] = 0;
        ref->ddqr[i] = 0;
    }
}

/* The k with t_k <= t < t_k+1 (0 <= k < n - 1), for t_0 <= t < t_n-1:
 * bisection, O(log n). */
static long interval_of(const ctgen_samples *s, ctgen_real t)
{
    long lo = 0, hi = s->n - 1;
    while (hi - lo > 1) {
        const long mid = lo + (hi - lo) / 2;
        if (s->t[mid] <= t) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return lo;
}

/* The quintic through (p0, v0, a0) at u = 0 and (p1, v1, a1) at u = 1 of
 * an interval of length T, and its first two derivatives in time, at u. */
static void quintic_hermite(ctgen_real u, ctgen_real T, ctgen_real p0,
                            ctgen_real v0, ctgen_real a0, ctgen_real p1,
                            ctgen_real v1, ctgen_real a1,
                            ctgen_real *p, ctgen_real *v, ctgen_real *a)
{
    const ctgen_real dp = p1 - p0, tv0 = T * v0, tv1 = T * v1;
    const ctgen_real ta0 = T * T * a0, ta1 = T * T * a1;
    const ctgen_real c2 = CTGEN_R(0.5) * ta0;
    const ctgen_real c3 = CTGEN_R(10) * dp - CTGEN_R(6) * tv0 - CTGEN_R(4) * tv1
                          - CTGEN_R(1.5) * ta0 + CTGEN_R(0.5) * ta1;
    const ctgen_real c4 = CTGEN_R(-15) * dp + CTGEN_R(8) * tv0 + CTGEN_R(7) * tv1
                          + CTGEN_R(1.5) * ta0 - ta1;
    const ctgen_real c5 = CTGEN_R(6) * dp - CTGEN_R(3) * tv0 - CTGEN_R(3) * tv1
                          - CTGEN_R(0.5) * ta0 + CTGEN_R(0.5) * ta1;
    *p = p0 + u * (tv0 + u * (c2 + u * (c3 + u * (c4 + u * c5))));
    *v = (tv0 + u * (CTGEN_R(2) * c2 + u * (CTGEN_R(3) * c3 + u * (CTGEN_R(4) * c4
                                                                    + u * CTGEN_R(5) * c5)))) / T;
    *a = (CTGEN_R(2) * c2 + u * (CTGEN_R(6) * c3 + u * (CTGEN_R(12) * c4 + u * CTGEN_R(20) * c5)))
         / (T * T);
}

static void eval_samples(const ctgen_trajectory *traj, ctgen_real t,
                         ctgen_reference *ref)
{
    const ctgen_samples *s = &traj->samples;
    const int nq = traj->nq;
    long k;
    ctgen_real T, u;
    int i;
    if (s->n == 1 || t < s->t[0]) {
        hold_sample(traj, 0, ref);
        return;
    }
    if (t > s->t[s->n - 1]) {
        hold_sample(traj, s->n - 1, ref);
        return;
    }
    k = t >= s->t[s->n - 1] ? s->n - 2 : interval_of(s, t);
    T = s->t[k + 1] - s->t[k];
    u = (t - s->t[k]) / T;
    for (i = 0; i < nq; ++i) {
        const long a = k * nq + i, b = (k + 1) * nq + i;
        quintic_hermite(u, T, s->qr[a], s->dqr[a], s->ddqr[a], s->qr[b], s->dqr[b],
                        s->ddqr[b], &ref->qr[i], &ref->dqr[i], &ref->ddqr[i]);
    }
}

ctgen_status ctgen_trajectory_eval(const ctgen_trajectory *traj, ctgen_real t,
                                   ctgen_reference *ref)
{
    if (traj == NULL || ref == NULL) {
        return CTGEN_ERR_ARG;
    }
    switch (traj->kind) {
    case CTGEN_TRAJ_SINE:
        eval_sine(traj, t, ref);
        return CTGEN_OK;
    case CTGEN_TRAJ_QUINTIC:
        eval_quintic(traj, t, ref);
        return CTGEN_OK;
    case CTGEN_TRAJ_SAMPLES:
        eval_samples(traj, t, ref);
        return CTGEN_OK;
    case CTGEN_TRAJ_TASK:
        return ctgen_task_trajectory_eval(traj->task, t, ref);
    }
    return CTGEN_ERR_ARG;
}

ctgen_status ctgen_trajectory_init_task(ctgen_trajectory *traj,
                                        const struct ctgen_task_trajectory *task)
{
    if (traj == NULL || task == NULL) {
        return CTGEN_ERR_ARG;
    }
    traj->kind = CTGEN_TRAJ_TASK;
    traj->nq = task->nq;
    traj->task = task;
    return CTGEN_OK;
}
