/*
 * closed_loop.c -- closed-loop simulation of a plant under a controller,
 * integrated with fixed-step RK4, in one of three controller timings.
 *
 * The integrated state is x = [q; dq; z], z the controller's own state (an
 * integral term, say; empty for computed-torque PD). A plant given as
 * forward dynamics is integrated here by RK4 with z; a plant that steps
 * itself (ctgen_plant.step: MuJoCo's one-stage integrators) takes the
 * torque the controller commands at the step's start, and z advances by
 * forward Euler over the step (or at samples, in sampled timing).
 */
#include "ctgen_defaults.h"
#include "ctgen_math.h"

/* Everything the right-hand side needs during one step. Lives on the
 * stack of ctgen_simulate: no global state. */
typedef struct closed_loop {
    const ctgen_plant *plant;
    const ctgen_controller *ctrl;
    const ctgen_trajectory *traj;
    const ctgen_sim_config *cfg;        /* saturation and disturbance */
    ctgen_timing timing;
    int nq;
    int nz;
    ctgen_reference step_ref;           /* reference at step start (book: held over it) */
    ctgen_real held_tau[CTGEN_MAX_NQ];  /* sampled: zero-order-hold torque */
    /* The measured accelerations where the torque is held: the mean over
     * the last step, (dq(t) - dq(t - h)) / h, zero before the first. */
    ctgen_real ddq_held[CTGEN_MAX_NQ];
} closed_loop;

void ctgen_sim_config_default(ctgen_sim_config *cfg)
{
    static const ctgen_sim_config zero;
    if (cfg == NULL) {
        return;
    }
    *cfg = zero;
    cfg->timing = CTGEN_TIMING_BOOK;
    cfg->t_end = CTGEN_R(CTGEN_DEFAULT_T_END);
    cfg->step = CTGEN_R(CTGEN_DEFAULT_STEP);
    cfg->sample_period = 0;
    cfg->log_every = 1;
}

static int positive_finite(ctgen_real v)
{
    return ctgen_is_finite(v) && v > 0;
}

/* round(num / den) when it is a count in [1, CTGEN_MAX_STEPS], else 0. */
static long rounded_ratio(ctgen_real num, ctgen_real den)
{
    const ctgen_real ratio = num / den;
    long n;
    /* Written so that a NaN ratio also fails. */
    if (!(ratio <= (ctgen_real)CTGEN_MAX_STEPS)) {
        return 0;
    }
    n = (long)ctgen_floor(ratio + CTGEN_R(0.5));
    return n >= 1 ? n : 0;
}

/* Ts / h as an integer, or 0 when Ts is not a multiple of h. The relative
 * tolerance absorbs decimal rounding (0.01 / 0.001 is not exactly 10). */
static long sample_ratio(ctgen_real ts, ctgen_real h)
{
    const ctgen_real ulps = CTGEN_R(16) * CTGEN_EPSILON;
    const ctgen_real rtol = CTGEN_R(CTGEN_SAMPLE_RATIO_RTOL) > ulps
                                ? CTGEN_R(CTGEN_SAMPLE_RATIO_RTOL) : ulps;
    long r;
    if (!positive_finite(ts)) {
        return 0;
    }
    r = rounded_ratio(ts, h);
    if (r < 1 || ctgen_fabs(ts - (ctgen_real)r * h) > rtol * ts) {
        return 0;
    }
    return r;
}

static ctgen_real effective_sample_period(const ctgen_sim_config *cfg)
{
    return cfg->sample_period == 0 ? cfg->step : cfg->sample_period;
}

/* Limits positive when saturating; disturbance settings finite. */
static int limits_and_disturbance_valid(const ctgen_sim_config *cfg)
{
    int i;
    if (!ctgen_is_finite(cfg->dist_period) || cfg->dist_period < 0) {
        return 0;
    }
    for (i = 0; i < CTGEN_MAX_NQ; ++i) {
        if ((cfg->saturate && !positive_finite(cfg->tau_max[i]))
            || !ctgen_is_finite(cfg->dist_const[i])
            || !ctgen_is_finite(cfg->dist_amp[i])) {
            return 0;
        }
    }
    return 1;
}

ctgen_status ctgen_sim_check_config(const ctgen_sim_config *cfg,
                                    long *n_steps, long *steps_per_sample)
{
    long n, r = 1;
    if (cfg == NULL || !limits_and_disturbance_valid(cfg)) {
        return CTGEN_ERR_ARG;
    }
    if (!positive_finite(cfg->t_end) || !positive_finite(cfg->step)) {
        return CTGEN_ERR_ARG;
    }
    /* round(), not floor(): 0.3 / 0.1 is 2.9999999999999996. */
    n = rounded_ratio(cfg->t_end, cfg->step);
    if (n < 1 || cfg->log_every < 1) {
        return CTGEN_ERR_ARG;
    }
    switch (cfg->timing) {
    case CTGEN_TIMING_CONTINUOUS:
    case CTGEN_TIMING_BOOK:
        break;
    case CTGEN_TIMING_SAMPLED:
        r = sample_ratio(effective_sample_period(cfg), cfg->step);
        if (r < 1) {
            return CTGEN_ERR_SAMPLE_PERIOD;
        }
        break;
    default:
        return CTGEN_ERR_ARG;
    }
    if (n_steps != NULL) {
        *n_steps = n;
    }
    if (steps_per_sample != NULL) {
        *steps_per_sample = r;
    }
    return CTGEN_OK;
}

/* The reference the torque law sees at stage time t: book timing holds the
 * one from the step start, continuous timing evaluates it at t. */
static ctgen_status stage_reference(const closed_loop *cl, ctgen_real t,
                                    ctgen_reference *buf,
                                    const ctgen_reference **ref)
{
    if (cl->timing == CTGEN_TIMING_BOOK) {
        *ref = &cl->step_ref;
        return CTGEN_OK;
    }
    *ref = buf;
    return ctgen_trajectory_eval(cl->traj, t, buf);
}

/* The torque the actuators deliver: the law's command, saturated when the
 * configuration says so. */
static ctgen_status eval_torque(const closed_loop *cl, ctgen_real t,
                                const ctgen_real *x, const ctgen_reference *ref,
                                ctgen_real *tau)
{
    const int nq = cl->nq;
    if (cl->ctrl->torque(cl->ctrl->ctx, t, x, x + nq, x + 2 * nq, ref, tau) != 0) {
        return CTGEN_ERR_CONTROLLER;
    }
    if (cl->cfg->saturate) {
        ctgen_saturate(tau, cl->cfg->tau_max, nq);
    }
    return CTGEN_OK;
}

/* The torque applied at t: the held sample in sampled timing, else the law
 * at (t, x) with ref, evaluated into buf. */
static ctgen_status applied_torque(const closed_loop *cl, ctgen_real t,
                                   const ctgen_real *x, const ctgen_reference *ref,
                                   ctgen_real *buf, const ctgen_real **tau)
{
    if (cl->timing == CTGEN_TIMING_SAMPLED) {
        *tau = cl->held_tau;
        return CTGEN_OK;
    }
    *tau = buf;
    return eval_torque(cl, t, x, ref, buf);
}

/* tau - tau_d(t): what is left of the actuator torque after the
 * disturbance, M qdd + N = tau - tau_d. Exact (tau itself) without one. */
static void disturbed_torque(const closed_loop *cl, ctgen_real t,
                             const ctgen_real *tau, ctgen_real *out)
{
    const ctgen_sim_config *cfg = cl->cfg;
    const ctgen_real s = cfg->dist_period > 0
        ? ctgen_sin(CTGEN_R(2) * CTGEN_PI * t / cfg->dist_period) : CTGEN_R(0);
    int i;
    for (i = 0; i < cl->nq; ++i) {
        out[i] = tau[i] - (cfg->dist_const[i] + cfg->dist_amp[i] * s);
    }
}

/* zdot at (t, x), ddq the accelerations the controller measures. */
static ctgen_status eval_ctrl_state_deriv(const closed_loop *cl, ctgen_real t,
                                          const ctgen_real *x, const ctgen_real *ddq,
                                          const ctgen_reference *ref,
                                          ctgen_real *zdot)
{
    const int nq = cl->nq;
    if (cl->ctrl->state_deriv(cl->ctrl->ctx, t, x, x + nq, ddq, x + 2 * nq, ref,
                              zdot) != 0) {
        return CTGEN_ERR_CONTROLLER;
    }
    return CTGEN_OK;
}

/* xdot = [dq; fd(q, dq, tau); zdot] at one RK4 stage. */
static int closed_loop_rhs(void *ctx, ctgen_real t, const ctgen_real *x,
                           ctgen_real *xdot)
{
    const closed_loop *cl = (const closed_loop *)ctx;
    const int nq = cl->nq;
    ctgen_real tau_buf[CTGEN_MAX_NQ], tau_plant[CTGEN_MAX_NQ];
    const ctgen_real *tau = NULL;
    ctgen_reference ref_buf;
    const ctgen_reference *ref = NULL;
    ctgen_status st;
    int i;

    if (cl->timing != CTGEN_TIMING_SAMPLED
        && (st = stage_reference(cl, t, &ref_buf, &ref)) != CTGEN_OK) {
        return (int)st;
    }
    if ((st = applied_torque(cl, t, x, ref, tau_buf, &tau)) != CTGEN_OK) {
        return (int)st;
    }
    for (i = 0; i < nq; ++i) {
        xdot[i] = x[nq + i];
    }
    disturbed_torque(cl, t, tau, tau_plant);
    if (cl->plant->fd(cl->plant->ctx, x, x + nq, tau_plant, xdot + nq) != 0) {
        return (int)CTGEN_ERR_PLANT;
    }
    if (cl->nz == 0) {
        return (int)CTGEN_OK;
    }
    if (cl->timing == CTGEN_TIMING_SAMPLED) {
        /* The digital controller updates z at samples only. */
        for (i = 0; i < cl->nz; ++i) {
            xdot[2 * nq + i] = 0;
        }
        return (int)CTGEN_OK;
    }
    /* The stage's own acceleration, exact: the law's torque does not read it. */
    return (int)eval_ctrl_state_deriv(cl, t, x, xdot + nq, ref, xdot + 2 * nq);
}

/* A sample instant of the digital controller: read state and reference,
 * latch the torque, then advance z by forward Euler over Ts and project it
 * (the firmware step, ctgen_controller_step). */
static ctgen_status take_sample(closed_loop *cl, ctgen_real t, ctgen_real ts,
                                int advance_z, ctgen_real *x,
                                const ctgen_reference *ref)
{
    const int nq = cl->nq;
    return ctgen_controller_step(cl->ctrl, t, advance_z ? ts : CTGEN_R(0), x,
                                 x + nq, cl->ddq_held, ref,
                                 cl->cfg->saturate ? cl->cfg->tau_max : NULL,
                                 x + 2 * nq, cl->held_tau);
}

/* Hand one row to the caller; tau is the torque applied from t on. */
static ctgen_status log_row(const closed_loop *cl, long k, ctgen_real t,
                            const ctgen_real *x, const ctgen_reference *ref,
                            ctgen_row_fn row_fn, void *row_ctx)
{
    ctgen_real e[CTGEN_MAX_NQ], tau_buf[CTGEN_MAX_NQ];
    const ctgen_real *tau = NULL;
    ctgen_log_row row;
    ctgen_status st;
    int i;
    if ((st = applied_torque(cl, t, x, ref, tau_buf, &tau)) != CTGEN_OK) {
        return st;
    }
    for (i = 0; i < cl->nq; ++i) {
        e[i] = ref->qr[i] - x[i];
    }
    row.nq = cl->nq;
    row.step = k;
    row.t = t;
    row.q = x;
    row.dq = x + cl->nq;
    row.qr = ref->qr;
    row.e = e;
    row.tau = tau;
    row.ref = ref;
    row.n_state = cl->nz;
    row.z = cl->nz > 0 ? x + 2 * cl->nq : NULL;
    return row_fn(row_ctx, &row) != 0 ? CTGEN_ERR_LOG : CTGEN_OK;
}

static int state_finite(const ctgen_real *x, int nx)
{
    int i;
    for (i = 0; i < nx; ++i) {
        if (!ctgen_is_finite(x[i])) {
            return 0;
        }
    }
    return 1;
}

static ctgen_status check_parts(const ctgen_plant *plant,
                                const ctgen_controller *ctrl,
                                const ctgen_trajectory *traj)
{
    if (plant == NULL || ctrl == NULL || traj == NULL
        || (plant->fd == NULL && plant->step == NULL) || ctrl->torque == NULL) {
        return CTGEN_ERR_ARG;
    }
    if (plant->nq < 1 || plant->nq > CTGEN_MAX_NQ || ctrl->nq != plant->nq
        || traj->nq != plant->nq || ctrl->n_state < 0
        || ctrl->n_state > CTGEN_MAX_NZ) {
        return CTGEN_ERR_NQ;
    }
    if (ctrl->n_state > 0 && ctrl->state_deriv == NULL) {
        return CTGEN_ERR_ARG;
    }
    return CTGEN_OK;
}

static void fill_result(ctgen_sim_result *result, const closed_loop *cl,
                        long steps_done, long steps_total, ctgen_real t,
                        const ctgen_real *x)
{
    int i;
    if (result == NULL) {
        return;
    }
    result->steps_done = steps_done;
    result->steps_total = steps_total;
    result->t = t;
    for (i = 0; i < cl->nq; ++i) {
        result->q[i] = x[i];
        result->dq[i] = x[cl->nq + i];
    }
    for (i = 0; i < cl->nz; ++i) {
        result->z[i] = x[2 * cl->nq + i];
    }
}

static void init_closed_loop(closed_loop *cl, const ctgen_sim_config *cfg,
                             const ctgen_plant *plant,
                             const ctgen_controller *ctrl,
                             const ctgen_trajectory *traj)
{
    static const closed_loop zero;
    *cl = zero;
    cl->plant = plant;
    cl->ctrl = ctrl;
    cl->traj = traj;
    cl->cfg = cfg;
    cl->timing = cfg->timing;
    cl->nq = plant->nq;
    cl->nz = ctrl->n_state;
}

/* x = [q0; dq0; z0], z0 the controller's start (ctgen_controller_initial_state). */
static ctgen_status initial_state(const ctgen_sim_config *cfg, const ctgen_controller *ctrl,
                                  int nq, ctgen_real *x)
{
    int i;
    for (i = 0; i < nq; ++i) {
        x[i] = cfg->q0[i];
        x[nq + i] = cfg->dq0[i];
    }
    return ctgen_controller_initial_state(ctrl, x + 2 * nq);
}

/* z back inside the controller's set after an update (a no-op without one). */
static ctgen_status project_state(const closed_loop *cl, ctgen_real *x)
{
    if (cl->nz == 0 || cl->ctrl->project == NULL) {
        return CTGEN_OK;
    }
    return cl->ctrl->project(cl->ctrl->ctx, x + 2 * cl->nq) != 0 ? CTGEN_ERR_CONTROLLER : CTGEN_OK;
}

/* Work due at t_k before the step from t_k is taken: the reference at t_k,
 * its hold (book), a controller sample (sampled), and the log row. In
 * sampled timing the row shows the torque just latched, and z already
 * advanced over the sample that starts here. */
static ctgen_status begin_step(closed_loop *cl, const ctgen_sim_config *cfg,
                               long k, long n_steps, long steps_per_sample,
                               ctgen_real t, ctgen_real *x,
                               ctgen_row_fn row_fn, void *row_ctx)
{
    ctgen_reference ref;
    ctgen_status st;
    if ((st = ctgen_trajectory_eval(cl->traj, t, &ref)) != CTGEN_OK) {
        return st;
    }
    cl->step_ref = ref;
    if (cl->timing == CTGEN_TIMING_SAMPLED && k % steps_per_sample == 0) {
        const ctgen_real ts = (ctgen_real)steps_per_sample * cfg->step;
        /* No z update at the final instant: no interval follows it, and
         * result.z then reads as z(t_end). */
        if ((st = take_sample(cl, t, ts, k < n_steps, x, &ref)) != CTGEN_OK) {
            return st;
        }
    }
    if (row_fn != NULL && k % cfg->log_every == 0) {
        return log_row(cl, k, t, x, &ref, row_fn, row_ctx);
    }
    return CTGEN_OK;
}

/* One step of a plant that integrates itself: the torque at the step's
 * start (the law at x(t) with the reference at t, or the held sample), less
 * the disturbance at t, held over the step; z by forward Euler outside
 * sampled timing (take_sample advances it there). */
static ctgen_status self_step(closed_loop *cl, ctgen_real t, ctgen_real h,
                              ctgen_real *x)
{
    const int nq = cl->nq;
    const int euler_z = cl->timing != CTGEN_TIMING_SAMPLED && cl->nz > 0;
    ctgen_real tau_buf[CTGEN_MAX_NQ], tau_plant[CTGEN_MAX_NQ], zdot[CTGEN_MAX_NZ];
    const ctgen_real *tau = NULL;
    ctgen_status st;
    int i;
    if ((st = applied_torque(cl, t, x, &cl->step_ref, tau_buf, &tau)) != CTGEN_OK
        || (euler_z && (st = eval_ctrl_state_deriv(cl, t, x, cl->ddq_held, &cl->step_ref, zdot)) != CTGEN_OK)) {
        return st;
    }
    disturbed_torque(cl, t, tau, tau_plant);
    if (cl->plant->step(cl->plant->ctx, t, h, tau_plant, x, x + nq) != 0) {
        return CTGEN_ERR_PLANT;
    }
    for (i = 0; euler_z && i < cl->nz; ++i) {
        x[2 * nq + i] += h * zdot[i];
    }
    return CTGEN_OK;
}

ctgen_status ctgen_simulate(const ctgen_sim_config *cfg,
                            const ctgen_plant *plant,
                            const ctgen_controller *ctrl,
                            const ctgen_trajectory *traj,
                            ctgen_row_fn row_fn, void *row_ctx,
                            ctgen_sim_result *result)
{
    closed_loop cl;
    ctgen_real x[CTGEN_MAX_NX], x_prev[CTGEN_MAX_NX];
    long n_steps = 0, steps_per_sample = 1, k;
    int nx, i;
    ctgen_status st;

    if ((st = check_parts(plant, ctrl, traj)) != CTGEN_OK) {
        return st;
    }
    if ((st = ctgen_sim_check_config(cfg, &n_steps, &steps_per_sample)) != CTGEN_OK) {
        return st;
    }
    init_closed_loop(&cl, cfg, plant, ctrl, traj);
    nx = 2 * cl.nq + cl.nz;
    if ((st = initial_state(cfg, ctrl, cl.nq, x)) != CTGEN_OK) {
        return st;
    }
    fill_result(result, &cl, 0, n_steps, 0, x);
    if (!state_finite(x, nx)) {
        return CTGEN_ERR_ARG;
    }
    for (k = 0;; ++k) {
        /* t from the step index, not by accumulation, so it does not drift. */
        const ctgen_real t = (ctgen_real)k * cfg->step;
        if ((st = begin_step(&cl, cfg, k, n_steps, steps_per_sample, t, x,
                             row_fn, row_ctx)) != CTGEN_OK) {
            fill_result(result, &cl, k, n_steps, t, x);
            return st;
        }
        if (k == n_steps) {
            break;
        }
        for (i = 0; i < nx; ++i) {
            x_prev[i] = x[i];
        }
        st = plant->fd != NULL ? ctgen_rk4_step(closed_loop_rhs, &cl, nx, t, cfg->step, x)
                               : self_step(&cl, t, cfg->step, x);
        if (st == CTGEN_OK) {
            st = project_state(&cl, x);
        }
        for (i = 0; i < cl.nq; ++i) {
            cl.ddq_held[i] = (x[cl.nq + i] - x_prev[cl.nq + i]) / cfg->step;
        }
        if (st == CTGEN_OK && !state_finite(x, nx)) {
            st = CTGEN_ERR_DIVERGED;
        }
        if (st != CTGEN_OK) {
            fill_result(result, &cl, k, n_steps, t, x_prev);
            return st;
        }
    }
    fill_result(result, &cl, n_steps, n_steps,
                (ctgen_real)n_steps * cfg->step, x);
    return CTGEN_OK;
}
