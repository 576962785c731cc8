/* task_trajectory.c -- Cartesian references of the tip frame (line, circle,
 * pose-to-pose with slerp), rotation matrices and vectors, the CSV's task
 * columns. See task_trajectory.h. */
#include "task_trajectory.h"

#include "ctgen_math.h"

/* Below this sin(angle) the rotation vector takes the series angle/sin =
 * 1 + angle^2/6 (as ctgen.codegen.kinematics.SMALL_ANGLE_SINE). */
#define SMALL_ANGLE_SINE CTGEN_R(1e-4)

static ctgen_real dot3(const ctgen_real *a, const ctgen_real *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(const ctgen_real *a, const ctgen_real *b, ctgen_real *out)
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

static int finite_n(const ctgen_real *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!ctgen_is_finite(v[i])) {
            return 0;
        }
    }
    return 1;
}

/* out = A B, 3x3 column-major. */
static void multiply3(const ctgen_real *A, const ctgen_real *B, ctgen_real *out)
{
    int r, c, k;
    for (c = 0; c < 3; ++c) {
        for (r = 0; r < 3; ++r) {
            ctgen_real sum = 0;
            for (k = 0; k < 3; ++k) {
                sum += A[3 * k + r] * B[3 * c + k];
            }
            out[3 * c + r] = sum;
        }
    }
}

void ctgen_rotation_times_transpose(const ctgen_real *A, const ctgen_real *B, ctgen_real *out)
{
    int r, c, k;
    for (c = 0; c < 3; ++c) {
        for (r = 0; r < 3; ++r) {
            ctgen_real sum = 0;
            for (k = 0; k < 3; ++k) {
                sum += A[3 * k + r] * B[3 * k + c];
            }
            out[3 * c + r] = sum;
        }
    }
}

void ctgen_rotation_exp(const ctgen_real *v, ctgen_real *out)
{
    const ctgen_real angle = ctgen_sqrt(dot3(v, v));
    /* sin(a)/a and (1 - cos a)/a^2, by their series near 0 */
    const ctgen_real a = angle < SMALL_ANGLE_SINE ? 1 - angle * angle / 6 : ctgen_sin(angle) / angle;
    const ctgen_real b = angle < SMALL_ANGLE_SINE ? CTGEN_R(0.5) - angle * angle / 24
                                                  : (1 - ctgen_cos(angle)) / (angle * angle);
    int r, c;
    for (c = 0; c < 3; ++c) {
        for (r = 0; r < 3; ++r) {
            out[3 * c + r] = (r == c ? CTGEN_R(1) : CTGEN_R(0)) + b * v[r] * v[c]
                             - (r == c ? b * dot3(v, v) : CTGEN_R(0));
        }
    }
    /* + a skew(v): (r, c) entries of [[0, -z, y], [z, 0, -x], [-y, x, 0]] */
    out[3 * 1 + 0] -= a * v[2];
    out[3 * 2 + 0] += a * v[1];
    out[3 * 0 + 1] += a * v[2];
    out[3 * 2 + 1] -= a * v[0];
    out[3 * 0 + 2] -= a * v[1];
    out[3 * 1 + 2] += a * v[0];
}

void ctgen_rotation_vector(const ctgen_real *R, ctgen_real *out)
{
    /* v = vee(R - R^T) / 2 = sin(angle) axis; c = cos(angle) */
    ctgen_real v[3];
    ctgen_real s, c, angle;
    int i;
    v[0] = CTGEN_R(0.5) * (R[3 * 1 + 2] - R[3 * 2 + 1]);
    v[1] = CTGEN_R(0.5) * (R[3 * 2 + 0] - R[3 * 0 + 2]);
    v[2] = CTGEN_R(0.5) * (R[3 * 0 + 1] - R[3 * 1 + 0]);
    s = ctgen_sqrt(dot3(v, v));
    c = CTGEN_R(0.5) * (R[0] + R[4] + R[8] - 1);
    angle = ctgen_atan2(s, c);
    if (c < 0) {
        /* (R + R^T)/2 - c I = (1 - c) axis axis^T: its largest diagonal
         * entry's column gives the axis, signed along v */
        ctgen_real diag[3], axis[3], scale;
        int k = 0;
        for (i = 0; i < 3; ++i) {
            diag[i] = R[4 * i] - c;
        }
        if (!(diag[0] >= diag[1] && diag[0] >= diag[2])) {
            k = diag[1] >= diag[2] ? 1 : 2;
        }
        scale = ctgen_sqrt((diag[k] > CTGEN_R(1e-30) ? diag[k] : CTGEN_R(1e-30)) * (1 - c));
        for (i = 0; i < 3; ++i) {
            axis[i] = (i == k ? diag[k] : CTGEN_R(0.5) * (R[3 * k + i] + R[3 * i + k])) / scale;
        }
        if (dot3(axis, v) < 0) {
            angle = -angle;
        }
        for (i = 0; i < 3; ++i) {
            out[i] = angle * axis[i];
        }
        return;
    }
    {
        const ctgen_real factor = s < SMALL_ANGLE_SINE ? 1 + angle * angle / 6 : angle / s;
        for (i = 0; i < 3; ++i) {
            out[i] = factor * v[i];
        }
    }
}

/* The quintic time law s(t) and its derivatives, held at 0 and 1. */
static void quintic(ctgen_real t, ctgen_real duration, ctgen_real *s, ctgen_real *ds, ctgen_real *dds)
{
    const ctgen_real u = t / duration;
    if (u <= 0 || u >= 1) {
        *s = u <= 0 ? CTGEN_R(0) : CTGEN_R(1);
        *ds = 0;
        *dds = 0;
        return;
    }
    *s = u * u * u * (10 + u * (-15 + 6 * u));
    *ds = u * u * (30 + u * (-60 + 30 * u)) / duration;
    *dds = u * (60 + u * (-180 + 120 * u)) / (duration * duration);
}

ctgen_status ctgen_task_trajectory_init(ctgen_task_trajectory *traj, const ctgen_task_settings *settings,
                                        int nq, const ctgen_real *q_rest, const ctgen_real *p0,
                                        const ctgen_real *R0)
{
    int i;
    if (traj == NULL || settings == NULL || q_rest == NULL || p0 == NULL || R0 == NULL) {
        return CTGEN_ERR_ARG;
    }
    if (nq < 1 || nq > CTGEN_MAX_NQ) {
        return CTGEN_ERR_NQ;
    }
    if (!finite_n(q_rest, nq) || !finite_n(p0, 3) || !finite_n(R0, 9) || !finite_n(settings->delta, 3)
        || !finite_n(settings->rotation, 3) || !finite_n(settings->normal, 3)) {
        return CTGEN_ERR_ARG;
    }
    traj->kind = settings->kind;
    traj->nq = nq;
    for (i = 0; i < CTGEN_MAX_NQ; ++i) {
        traj->q_rest[i] = i < nq ? q_rest[i] : CTGEN_R(0);
    }
    for (i = 0; i < 9; ++i) {
        traj->R0[i] = R0[i];
    }
    for (i = 0; i < 3; ++i) {
        traj->p0[i] = p0[i];
        traj->delta[i] = settings->delta[i];
        traj->rotation[i] = settings->rotation[i];
        traj->u[i] = 0;
        traj->w[i] = 0;
    }
    traj->move_time = settings->move_time;
    traj->radius = settings->radius;
    traj->period = settings->period;
    switch (settings->kind) {
    case CTGEN_TASK_LINE:
    case CTGEN_TASK_POSE:
        if (!(settings->move_time > 0) || !ctgen_is_finite(settings->move_time)
            || !(dot3(settings->rotation, settings->rotation) < CTGEN_PI * CTGEN_PI)) {
            return CTGEN_ERR_ARG;
        }
        return CTGEN_OK;
    case CTGEN_TASK_CIRCLE: {
        /* u: the base axis least aligned with the normal, made normal to it */
        ctgen_real n[3], e[3] = {0, 0, 0}, length;
        int k = 0;
        length = ctgen_sqrt(dot3(settings->normal, settings->normal));
        if (!(settings->radius > 0) || !(settings->period > 0) || !ctgen_is_finite(settings->radius)
            || !ctgen_is_finite(settings->period) || !(length > 0)) {
            return CTGEN_ERR_ARG;
        }
        for (i = 0; i < 3; ++i) {
            n[i] = settings->normal[i] / length;
            if (ctgen_fabs(n[i]) < ctgen_fabs(n[k])) {
                k = i;
            }
        }
        e[k] = 1;
        cross3(e, n, traj->w);  /* w = e x n, then u = w x n, so that u x w = n */
        length = ctgen_sqrt(dot3(traj->w, traj->w));
        for (i = 0; i < 3; ++i) {
            traj->w[i] /= length;
        }
        cross3(traj->w, n, traj->u);
        return CTGEN_OK;
    }
    }
    return CTGEN_ERR_ARG;
}

ctgen_status ctgen_task_trajectory_eval(const ctgen_task_trajectory *traj, ctgen_real t, ctgen_reference *ref)
{
    ctgen_task_reference *x;
    ctgen_real s, ds, dds;
    int i;
    if (traj == NULL || ref == NULL) {
        return CTGEN_ERR_ARG;
    }
    x = &ref->task;
    for (i = 0; i < CTGEN_MAX_NQ; ++i) {
        ref->qr[i] = traj->q_rest[i];
        ref->dqr[i] = 0;
        ref->ddqr[i] = 0;
    }
    for (i = 0; i < 9; ++i) {
        x->R[i] = traj->R0[i];
    }
    for (i = 0; i < 6; ++i) {
        x->v[i] = 0;
        x->a[i] = 0;
    }
    switch (traj->kind) {
    case CTGEN_TASK_LINE:
    case CTGEN_TASK_POSE:
        quintic(t, traj->move_time, &s, &ds, &dds);
        for (i = 0; i < 3; ++i) {
            x->p[i] = traj->p0[i] + s * traj->delta[i];
            x->v[i] = ds * traj->delta[i];
            x->a[i] = dds * traj->delta[i];
        }
        if (traj->kind == CTGEN_TASK_POSE) {
            /* slerp R = exp(s r) R0: angular velocity s' r, acceleration s'' r
             * (r fixed, so no centripetal term) */
            ctgen_real partial[3], turn[9];
            for (i = 0; i < 3; ++i) {
                partial[i] = s * traj->rotation[i];
                x->v[3 + i] = ds * traj->rotation[i];
                x->a[3 + i] = dds * traj->rotation[i];
            }
            ctgen_rotation_exp(partial, turn);
            multiply3(turn, traj->R0, x->R);
        }
        return CTGEN_OK;
    case CTGEN_TASK_CIRCLE: {
        const ctgen_real omega = 2 * CTGEN_PI / traj->period;
        const ctgen_real phi = omega * t;
        const ctgen_real c = ctgen_cos(phi), sn = ctgen_sin(phi), r = traj->radius;
        for (i = 0; i < 3; ++i) {
            const ctgen_real centre = traj->p0[i] - r * traj->u[i];
            x->p[i] = centre + r * (c * traj->u[i] + sn * traj->w[i]);
            x->v[i] = r * omega * (-sn * traj->u[i] + c * traj->w[i]);
            x->a[i] = -r * omega * omega * (c * traj->u[i] + sn * traj->w[i]);
        }
        return CTGEN_OK;
    }
    }
    return CTGEN_ERR_ARG;
}

int ctgen_task_columns(void *ctx, const ctgen_log_row *row, ctgen_real *out)
{
    const ctgen_task_logger *logger = (const ctgen_task_logger *)ctx;
    ctgen_real p[3], R[9], error[9];
    int i;
    if (logger == NULL || row == NULL || row->ref == NULL || out == NULL
        || logger->fk(logger->ctx, row->q, p, R) != 0) {
        return -1;
    }
    ctgen_rotation_times_transpose(row->ref->task.R, R, error);
    for (i = 0; i < 3; ++i) {
        out[i] = p[i];
        out[6 + i] = row->ref->task.p[i];
        out[12 + i] = row->ref->task.p[i] - p[i];
    }
    ctgen_rotation_vector(R, out + 3);
    ctgen_rotation_vector(row->ref->task.R, out + 9);
    ctgen_rotation_vector(error, out + 15);
    return 0;
}
