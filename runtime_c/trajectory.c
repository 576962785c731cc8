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
