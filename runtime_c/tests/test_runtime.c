/*
 * test_runtime.c -- unit tests of the ctgen runtime alone (no generated
 * robot), against closed forms. Prints one line per failure and, last,
 * "N passed, N failed"; exits non-zero on any failure.
 *
 * Tolerances are written for the default double build; a float build
 * (make REAL=float check) scales the round-off ones (TOL) and skips the
 * checks that only double precision can resolve.
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctgen_runtime.h"

#define R(x) ((ctgen_real)(x))
#define PI 3.14159265358979323846

/* Round-off tolerances are written for double and scale with the
 * precision, FLT_EPSILON / DBL_EPSILON ~ 5e8, in a float build. */
#define IS_FLOAT (sizeof(ctgen_real) == sizeof(float))
#define TOL(x) ((IS_FLOAT ? (double)FLT_EPSILON / DBL_EPSILON : 1.0) * (x))

typedef struct tally {
    int passed;
    int failed;
} tally;

static void check(tally *tl, int ok, const char *what, int line)
{
    if (ok) {
        ++tl->passed;
    } else {
        ++tl->failed;
        printf("FAIL line %d: %s\n", line, what);
    }
}

static void check_close(tally *tl, double got, double want, double tol,
                        const char *what, int line)
{
    const int ok = fabs(got - want) <= tol;
    if (ok) {
        ++tl->passed;
    } else {
        ++tl->failed;
        printf("FAIL line %d: %s: got %.17g, want %.17g (|diff| %.3g > %.3g)\n",
               line, what, got, want, fabs(got - want), tol);
    }
}

#define CHECK(tl, cond) check((tl), (cond) != 0, #cond, __LINE__)
#define CHECK_CLOSE(tl, got, want, tol, what) \
    check_close((tl), (double)(got), (double)(want), (tol), (what), __LINE__)

/* ------------------------------------------------------------------ */
/* Trajectories                                                        */
/* ------------------------------------------------------------------ */

/* dqr and ddqr against central differences of qr and dqr. */
static void check_derivatives(tally *tl, const ctgen_trajectory *traj,
                              double t, double d, double tol)
{
    ctgen_reference r0, rp, rm;
    int i;
    ctgen_trajectory_eval(traj, R(t), &r0);
    ctgen_trajectory_eval(traj, R(t + d), &rp);
    ctgen_trajectory_eval(traj, R(t - d), &rm);
    for (i = 0; i < traj->nq; ++i) {
        CHECK_CLOSE(tl, r0.dqr[i], (rp.qr[i] - rm.qr[i]) / (2 * d), tol,
                    "dqr vs central difference of qr");
        CHECK_CLOSE(tl, r0.ddqr[i], (rp.dqr[i] - rm.dqr[i]) / (2 * d), tol,
                    "ddqr vs central difference of dqr");
    }
}

static void test_sine(tally *tl)
{
    const ctgen_real amp[3] = {R(0.1), R(-0.3), R(1.2)};
    const ctgen_real phase[3] = {R(0), R(PI / 2), R(1)};
    const ctgen_real offset[3] = {R(0), R(0.5), R(-1)};
    const double times[4] = {0, 0.3, 1.7, -0.4};
    ctgen_trajectory traj;
    ctgen_reference ref;
    int i;

    CHECK(tl, ctgen_trajectory_init_sine(&traj, 3, amp, R(2), phase, offset) == CTGEN_OK);
    for (i = 0; i < 4; ++i) {
        /* d = 1e-4: truncation ~ d^2 omega^3 amp / 6 ~ 7e-8, roundoff ~ 1e-12. */
        check_derivatives(tl, &traj, times[i], IS_FLOAT ? 1e-2 : 1e-4, IS_FLOAT ? 0.05 : 1e-6);
    }
    ctgen_trajectory_eval(&traj, R(0), &ref);
    for (i = 0; i < 3; ++i) {
        CHECK_CLOSE(tl, ref.qr[i], offset[i] + amp[i] * sin((double)phase[i]), TOL(1e-15),
                    "sine qr(0) = offset + amp sin(phase)");
    }

    /* The book's Example 3.4-1: qr1 = 0.1 sin(pi t), qr2 = 0.1 cos(pi t). */
    {
        const ctgen_real b_amp[2] = {R(0.1), R(0.1)};
        const ctgen_real b_phase[2] = {R(0), R(PI / 2)};
        const ctgen_real b_off[2] = {R(0), R(0)};
        const double t = 0.25;
        CHECK(tl, ctgen_trajectory_init_sine(&traj, 2, b_amp, R(2), b_phase, b_off) == CTGEN_OK);
        ctgen_trajectory_eval(&traj, R(t), &ref);
        CHECK_CLOSE(tl, ref.qr[0], 0.1 * sin(PI * t), TOL(1e-15), "book qr1");
        CHECK_CLOSE(tl, ref.qr[1], 0.1 * cos(PI * t), TOL(1e-15), "book qr2");
        CHECK_CLOSE(tl, ref.dqr[1], -0.1 * PI * sin(PI * t), TOL(1e-14), "book dqr2");
        CHECK_CLOSE(tl, ref.ddqr[0], -0.1 * PI * PI * sin(PI * t), TOL(1e-14), "book ddqr1");
    }

    CHECK(tl, ctgen_trajectory_init_sine(&traj, 0, amp, R(2), phase, offset) == CTGEN_ERR_NQ);
    CHECK(tl, ctgen_trajectory_init_sine(&traj, CTGEN_MAX_NQ + 1, amp, R(2), phase, offset) == CTGEN_ERR_NQ);
    CHECK(tl, ctgen_trajectory_init_sine(&traj, 3, amp, R(0), phase, offset) == CTGEN_ERR_ARG);
    CHECK(tl, ctgen_trajectory_init_sine(&traj, 3, amp, R(-1), phase, offset) == CTGEN_ERR_ARG);
}

static void test_quintic(tally *tl)
{
    const ctgen_real q_start[2] = {R(0), R(1)};
    const ctgen_real q_end[2] = {R(1), R(-1)};
    const double T = 2;
    const double interior[3] = {0.3, 1.1, 1.9};
    ctgen_trajectory traj;
    ctgen_reference ref;
    int i;

    CHECK(tl, ctgen_trajectory_init_quintic(&traj, 2, q_start, q_end, R(T)) == CTGEN_OK);
    for (i = 0; i < 2; ++i) {
        const double delta = (double)(q_end[i] - q_start[i]);
        ctgen_trajectory_eval(&traj, R(0), &ref);
        CHECK_CLOSE(tl, ref.qr[i], q_start[i], 0, "quintic qr(0) = q_start");
        CHECK_CLOSE(tl, ref.dqr[i], 0, 0, "quintic dqr(0) = 0");
        CHECK_CLOSE(tl, ref.ddqr[i], 0, 0, "quintic ddqr(0) = 0");
        ctgen_trajectory_eval(&traj, R(T), &ref);
        CHECK_CLOSE(tl, ref.qr[i], q_end[i], 0, "quintic qr(T) = q_end");
        CHECK_CLOSE(tl, ref.dqr[i], 0, 0, "quintic dqr(T) = 0");
        CHECK_CLOSE(tl, ref.ddqr[i], 0, 0, "quintic ddqr(T) = 0");
        /* Just inside the ends the polynomial itself must vanish too. */
        ctgen_trajectory_eval(&traj, R(T * (1 - 1e-6)), &ref);
        CHECK_CLOSE(tl, ref.dqr[i], 0, TOL(1e-9), "quintic dqr(T-) ~ 0");
        CHECK_CLOSE(tl, ref.ddqr[i], 0, TOL(1e-4), "quintic ddqr(T-) ~ 0");
        /* s(1/2) = 1/2, s'(1/2) = 15/8, s''(1/2) = 0. */
        ctgen_trajectory_eval(&traj, R(T / 2), &ref);
        CHECK_CLOSE(tl, ref.qr[i], q_start[i] + delta / 2, TOL(1e-15), "quintic midpoint");
        CHECK_CLOSE(tl, ref.dqr[i], 1.875 * delta / T, TOL(1e-15), "quintic peak velocity");
        CHECK_CLOSE(tl, ref.ddqr[i], 0, TOL(1e-14), "quintic acceleration at midpoint");
        /* Held outside [0, T]. */
        ctgen_trajectory_eval(&traj, R(-1), &ref);
        CHECK(tl, ref.qr[i] == q_start[i] && ref.dqr[i] == 0 && ref.ddqr[i] == 0);
        ctgen_trajectory_eval(&traj, R(T + 5), &ref);
        CHECK(tl, ref.qr[i] == q_end[i] && ref.dqr[i] == 0 && ref.ddqr[i] == 0);
    }
    for (i = 0; i < 3; ++i) {
        check_derivatives(tl, &traj, interior[i], IS_FLOAT ? 1e-2 : 1e-4, IS_FLOAT ? 0.05 : 1e-6);
    }
    CHECK(tl, ctgen_trajectory_init_quintic(&traj, 2, q_start, q_end, R(0)) == CTGEN_ERR_ARG);
}

/* ------------------------------------------------------------------ */
/* RK4                                                                 */
/* ------------------------------------------------------------------ */

/* Harmonic oscillator qdd = -q: q = cos t, dq = -sin t from (1, 0). */
static int harmonic(void *ctx, ctgen_real t, const ctgen_real *q,
                    const ctgen_real *dq, ctgen_real *qdd)
{
    (void)ctx;
    (void)t;
    (void)dq;
    qdd[0] = -q[0];
    return 0;
}

/* Error after one period 2 pi with n steps. */
static double harmonic_period_error(int n)
{
    const ctgen_real h = R(2 * PI / n);
    ctgen_real q = 1, dq = 0;
    int k;
    for (k = 0; k < n; ++k) {
        ctgen_rk4_step_mech(harmonic, NULL, 1, (ctgen_real)k * h, h, &q, &dq);
    }
    return sqrt((double)((q - 1) * (q - 1) + dq * dq));
}

static int cubic_in_time(void *ctx, ctgen_real t, const ctgen_real *x,
                         ctgen_real *xdot)
{
    (void)ctx;
    (void)x;
    xdot[0] = t * t * t;
    return 0;
}

static int failing_rhs(void *ctx, ctgen_real t, const ctgen_real *x,
                       ctgen_real *xdot)
{
    int *calls = (int *)ctx;
    (void)x;
    xdot[0] = t;
    return ++*calls == 3 ? (int)CTGEN_ERR_PLANT : 0;
}

static void test_rk4(tally *tl)
{
    /* RK4's global error on this problem is ~ T h^4 / 120 (phase error). */
    const int n = 40;
    const double h = 2 * PI / n;
    const double e1 = harmonic_period_error(n);
    const double e2 = harmonic_period_error(2 * n);
    const double e4 = harmonic_period_error(4 * n);
    const double predicted = 2 * PI * pow(h, 4) / 120;
    ctgen_real x;
    int calls = 0;

    printf("rk4 harmonic, one period: err(h=2pi/%d) = %.3e (predicted %.3e), "
           "ratios %.2f, %.2f\n", n, e1, predicted, e1 / e2, e2 / e4);
    CHECK(tl, e1 < 1.5 * predicted && e1 > 0.5 * predicted);
    if (!IS_FLOAT) {
        CHECK(tl, e1 / e2 > 14 && e1 / e2 < 18);
        CHECK(tl, e2 / e4 > 14 && e2 / e4 < 18);
    }

    /* Simpson's rule is exact for cubics, so are the stage times. */
    x = 0;
    CHECK(tl, ctgen_rk4_step(cubic_in_time, NULL, 1, R(0), R(0.5), &x) == CTGEN_OK);
    CHECK(tl, ctgen_rk4_step(cubic_in_time, NULL, 1, R(0.5), R(0.5), &x) == CTGEN_OK);
    CHECK_CLOSE(tl, x, 0.25, TOL(1e-15), "rk4 integral of t^3 over [0, 1]");

    /* A failing stage passes its code through and leaves x untouched. */
    x = R(7);
    CHECK(tl, ctgen_rk4_step(failing_rhs, &calls, 1, R(0), R(0.1), &x) == CTGEN_ERR_PLANT);
    CHECK(tl, x == R(7));
    CHECK(tl, ctgen_rk4_step(cubic_in_time, NULL, 0, R(0), R(0.1), &x) == CTGEN_ERR_NQ);
    CHECK(tl, ctgen_rk4_step(cubic_in_time, NULL, CTGEN_MAX_NX + 1, R(0), R(0.1), &x) == CTGEN_ERR_NQ);
}

/* ------------------------------------------------------------------ */
/* Closed loop: test plants and laws                                   */
/* ------------------------------------------------------------------ */

#define MAX_RECORDED 4096

/* Double integrator qdd = tau that records every torque it is given. */
typedef struct recording_plant {
    int n;
    ctgen_real tau[MAX_RECORDED];
} recording_plant;

static int double_integrator(void *ctx, const ctgen_real *q,
                             const ctgen_real *dq, const ctgen_real *tau,
                             ctgen_real *qdd)
{
    recording_plant *rp = (recording_plant *)ctx;
    (void)q;
    (void)dq;
    if (rp != NULL && rp->n < MAX_RECORDED) {
        rp->tau[rp->n++] = tau[0];
    }
    qdd[0] = tau[0];
    return 0;
}

/* tau = t: depends on time only, so any hold is visible. */
static int torque_is_time(void *ctx, ctgen_real t, const ctgen_real *q,
                          const ctgen_real *dq, const ctgen_real *z,
                          const ctgen_reference *ref, ctgen_real *tau)
{
    (void)ctx; (void)q; (void)dq; (void)z; (void)ref;
    tau[0] = t;
    return 0;
}

/* tau = qr: shows which reference the law was given. */
static int torque_is_reference(void *ctx, ctgen_real t, const ctgen_real *q,
                               const ctgen_real *dq, const ctgen_real *z,
                               const ctgen_reference *ref, ctgen_real *tau)
{
    (void)ctx; (void)t; (void)q; (void)dq; (void)z;
    tau[0] = ref->qr[0];
    return 0;
}

/* tau = z with zdot = 1, a stand-in for a law with an integral state. */
static int torque_is_state(void *ctx, ctgen_real t, const ctgen_real *q,
                           const ctgen_real *dq, const ctgen_real *z,
                           const ctgen_reference *ref, ctgen_real *tau)
{
    (void)ctx; (void)t; (void)q; (void)dq; (void)ref;
    tau[0] = z[0];
    return 0;
}

static int state_rate_one(void *ctx, ctgen_real t, const ctgen_real *q,
                          const ctgen_real *dq, const ctgen_real *ddq, const ctgen_real *z,
                          const ctgen_reference *ref, ctgen_real *zdot)
{
    (void)ctx; (void)t; (void)q; (void)dq; (void)ddq; (void)z; (void)ref;
    zdot[0] = 1;
    return 0;
}

/* z' = the measured acceleration: z - z0 integrates what the loop reports. */
static int state_rate_acceleration(void *ctx, ctgen_real t, const ctgen_real *q,
                                   const ctgen_real *dq, const ctgen_real *ddq, const ctgen_real *z,
                                   const ctgen_reference *ref, ctgen_real *zdot)
{
    (void)ctx; (void)t; (void)q; (void)dq; (void)z; (void)ref;
    zdot[0] = ddq[0];
    return 0;
}

static int failing_torque(void *ctx, ctgen_real t, const ctgen_real *q,
                          const ctgen_real *dq, const ctgen_real *z,
                          const ctgen_reference *ref, ctgen_real *tau)
{
    (void)ctx; (void)q; (void)dq; (void)z; (void)ref;
    tau[0] = 0;
    return t > R(0.0045) ? 1 : 0;
}

/* qdd = NaN once q passes 0.5: a model leaving its valid range. */
static int blows_up(void *ctx, const ctgen_real *q, const ctgen_real *dq,
                    const ctgen_real *tau, ctgen_real *qdd)
{
    (void)ctx; (void)dq; (void)tau;
    qdd[0] = q[0] > R(0.5) ? R(NAN) : R(0);
    return 0;
}

static int failing_plant(void *ctx, const ctgen_real *q, const ctgen_real *dq,
                         const ctgen_real *tau, ctgen_real *qdd)
{
    (void)ctx; (void)q; (void)dq; (void)tau;
    qdd[0] = 0;
    return 1;
}

/* Row sink keeping t and tau of every row. */
typedef struct row_log {
    int n;
    int stop_after;  /* return non-zero at this row; 0: never */
    long step[MAX_RECORDED];
    ctgen_real t[MAX_RECORDED];
    ctgen_real tau[MAX_RECORDED];
    ctgen_real e[MAX_RECORDED];
} row_log;

static int keep_row(void *ctx, const ctgen_log_row *row)
{
    row_log *log = (row_log *)ctx;
    if (log->n < MAX_RECORDED) {
        log->step[log->n] = row->step;
        log->t[log->n] = row->t;
        log->tau[log->n] = row->tau[0];
        log->e[log->n] = row->e[0];
    }
    ++log->n;
    return log->stop_after > 0 && log->n >= log->stop_after;
}

static ctgen_plant make_plant(ctgen_fd_fn fd, void *ctx)
{
    ctgen_plant p;
    p.nq = 1;
    p.fd = fd;
    p.step = NULL;
    p.ctx = ctx;
    return p;
}

/* A plant that steps itself: q'' = tau held over the step, integrated
 * exactly (q += h dq + h^2 tau / 2, dq += h tau); records each step's tau. */
typedef struct stepping_plant {
    int n;
    ctgen_real tau[MAX_RECORDED];
} stepping_plant;

static int exact_step(void *ctx, ctgen_real t, ctgen_real h, const ctgen_real *tau,
                      ctgen_real *q, ctgen_real *dq)
{
    stepping_plant *sp = (stepping_plant *)ctx;
    (void)t;
    if (sp->n < MAX_RECORDED) {
        sp->tau[sp->n] = tau[0];
    }
    ++sp->n;
    q[0] += h * dq[0] + h * h * tau[0] / 2;
    dq[0] += h * tau[0];
    return q[0] > R(1e6) ? 1 : 0;
}

static ctgen_controller make_law(ctgen_torque_fn torque)
{
    ctgen_controller c;
    memset(&c, 0, sizeof c);
    c.name = "test";
    c.nq = 1;
    c.torque = torque;
    return c;
}

/* qr = sin(2 pi t) for one joint. */
static ctgen_trajectory unit_sine(void)
{
    const ctgen_real amp = 1, phase = 0, offset = 0;
    ctgen_trajectory traj;
    ctgen_trajectory_init_sine(&traj, 1, &amp, R(1), &phase, &offset);
    return traj;
}

static ctgen_sim_config make_config(ctgen_timing timing, double t_end, double h)
{
    ctgen_sim_config cfg;
    ctgen_sim_config_default(&cfg);
    cfg.timing = timing;
    cfg.t_end = R(t_end);
    cfg.step = R(h);
    return cfg;
}

/* Sampled timing: the torque is latched at t_k = k Ts and held. */
static void test_sampled_hold(tally *tl)
{
    static recording_plant rp;   /* large; static keeps it off the stack */
    static row_log log;
    const double h = 0.001, ts = 0.01;
    const int n = 100, r = 10;
    ctgen_sim_config cfg = make_config(CTGEN_TIMING_SAMPLED, 0.1, h);
    ctgen_plant plant = make_plant(double_integrator, &rp);
    ctgen_controller law = make_law(torque_is_time);
    ctgen_trajectory traj = unit_sine();
    ctgen_sim_result res;
    double q = 0, dq = 0, worst_stage = 0, worst_row = 0;
    int k, j;

    rp.n = 0;
    memset(&log, 0, sizeof log);
    cfg.sample_period = R(ts);
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, keep_row, &log, &res) == CTGEN_OK);
    CHECK(tl, rp.n == 4 * n);
    CHECK(tl, log.n == n + 1);
    for (k = 0; k < n && 4 * k + 3 < rp.n; ++k) {
        const double held = (double)(k / r) * (double)(R(h) * R(r));
        for (j = 0; j < 4; ++j) {
            const double d = fabs((double)rp.tau[4 * k + j] - held);
            worst_stage = d > worst_stage ? d : worst_stage;
        }
    }
    for (k = 0; k <= n && k < log.n; ++k) {
        const double d = fabs((double)log.tau[k] - (double)(k / r) * (double)(R(h) * R(r)));
        worst_row = d > worst_row ? d : worst_row;
    }
    CHECK_CLOSE(tl, worst_stage, 0, TOL(1e-15), "stage torque held between samples");
    CHECK_CLOSE(tl, worst_row, 0, TOL(1e-15), "logged torque is the held torque");

    /* Piecewise-constant acceleration: RK4 is exact, so is this sum. */
    for (k = 0; k < n / r; ++k) {
        const double a = k * ts;
        q += dq * ts + 0.5 * a * ts * ts;
        dq += a * ts;
    }
    CHECK_CLOSE(tl, res.q[0], q, TOL(1e-14), "sampled: q(t_end) of held torques");
    CHECK_CLOSE(tl, res.dq[0], dq, TOL(1e-14), "sampled: dq(t_end) of held torques");
    CHECK(tl, res.steps_done == n && res.steps_total == n);
}

/* Book timing holds the reference over each step; continuous does not. */
static void test_book_and_continuous(tally *tl)
{
    static recording_plant rp;
    static row_log log;
    /* t_end = 0.75 s: over a whole period the hold's effect on q cancels. */
    const double h = 0.001, w = 2 * PI, t_end = 0.75;
    const int n = 750;
    ctgen_sim_config cfg = make_config(CTGEN_TIMING_BOOK, t_end, h);
    ctgen_plant plant = make_plant(double_integrator, &rp);
    ctgen_controller law = make_law(torque_is_reference);
    ctgen_trajectory traj = unit_sine();
    ctgen_sim_result res;
    double q = 0, dq = 0, worst_stage = 0, worst_row = 0, exact_q, exact_dq;
    int k, j;

    rp.n = 0;
    memset(&log, 0, sizeof log);
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, keep_row, &log, &res) == CTGEN_OK);
    for (k = 0; k < n && 4 * k + 3 < rp.n; ++k) {
        const double qr_k = sin(w * (double)((ctgen_real)k * R(h)));
        for (j = 0; j < 4; ++j) {
            const double d = fabs((double)rp.tau[4 * k + j] - qr_k);
            worst_stage = d > worst_stage ? d : worst_stage;
        }
        q += dq * h + 0.5 * qr_k * h * h;
        dq += qr_k * h;
    }
    for (k = 0; k <= n && k < log.n; ++k) {
        const double d = fabs((double)log.tau[k] - sin(w * (double)log.t[k]));
        worst_row = d > worst_row ? d : worst_row;
    }
    CHECK_CLOSE(tl, worst_stage, 0, TOL(1e-12), "book: every stage sees qr(t_k)");
    CHECK_CLOSE(tl, worst_row, 0, TOL(1e-12), "book: logged tau uses qr(t)");
    CHECK_CLOSE(tl, res.q[0], q, TOL(1e-12), "book: q(t_end) of held references");

    /* Continuous: q'' = sin(w t) from rest, q = t/w - sin(w t)/w^2. */
    exact_q = t_end / w - sin(w * t_end) / (w * w);
    exact_dq = (1 - cos(w * t_end)) / w;
    cfg.timing = CTGEN_TIMING_CONTINUOUS;
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_OK);
    CHECK_CLOSE(tl, res.q[0], exact_q, TOL(1e-12), "continuous: q(t_end) closed form");
    CHECK_CLOSE(tl, res.dq[0], exact_dq, TOL(1e-12), "continuous: dq(t_end) closed form");
    /* The hold lags the input by h/2 on average: q is off by about
     * (h/2)(1 - cos(w t_end))/w = 8e-5, far above RK4's error. */
    CHECK_CLOSE(tl, exact_q - q, 0.5 * h * (1 - cos(w * t_end)) / w, 2e-6,
                "book: first-order lag of the held reference");
}

static void test_controller_state(tally *tl)
{
    ctgen_sim_config cfg = make_config(CTGEN_TIMING_CONTINUOUS, 0.5, 0.001);
    ctgen_plant plant = make_plant(double_integrator, NULL);
    ctgen_controller law = make_law(torque_is_state);
    ctgen_trajectory traj = unit_sine();
    ctgen_sim_result res;
    static row_log log;

    law.n_state = 1;
    law.state_deriv = state_rate_one;
    memset(&log, 0, sizeof log);
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, keep_row, &log, &res) == CTGEN_OK);
    CHECK_CLOSE(tl, res.z[0], 0.5, TOL(1e-13), "continuous: z = t");
    /* q'' = z = t: q = t^3 / 6, exact under RK4. */
    CHECK_CLOSE(tl, res.q[0], 0.125 / 6, TOL(1e-14), "continuous: q = t^3/6");
    CHECK(tl, log.n == 501);
    CHECK_CLOSE(tl, log.tau[500], 0.5, TOL(1e-13), "logged tau = z(t_end)");

    /* Sampled: z += Ts * 1 per sample; tau = z(t_k) held. */
    cfg.timing = CTGEN_TIMING_SAMPLED;
    cfg.sample_period = R(0.1);
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_OK);
    CHECK_CLOSE(tl, res.z[0], 0.5, TOL(1e-13), "sampled: z advanced once per sample");

    law.state_deriv = NULL;
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_ERR_ARG);
}

/* A state set [lo, hi] = [-1, 0.3] kept by clamping, as an adaptive law's
 * bounds on theta_hat are (robot_binding.c). */
static int clamp_state(void *ctx, ctgen_real *z)
{
    (void)ctx;
    z[0] = z[0] > R(0.3) ? R(0.3) : z[0] < R(-1) ? R(-1) : z[0];
    return 0;
}

/* z starts at state0 (projected) and every update is projected: z' = 1
 * from z0 = 0.1 reaches the bound 0.3 at t = 0.2 and stays there, in the
 * loop's RK4, in sampled timing and in the firmware step. */
static void test_controller_state_start_and_projection(tally *tl)
{
    ctgen_sim_config cfg = make_config(CTGEN_TIMING_CONTINUOUS, 0.5, 0.001);
    ctgen_plant plant = make_plant(double_integrator, NULL);
    ctgen_controller law = make_law(torque_is_state);
    ctgen_trajectory traj = unit_sine();
    ctgen_reference ref;
    ctgen_sim_result res;
    static const ctgen_real start = R(0.1), outside = R(5);
    ctgen_real z = 0, tau = 0, q = 0, dq = 0;
    int k;

    law.n_state = 1;
    law.state_deriv = state_rate_one;
    law.state0 = &start;
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_OK);
    CHECK_CLOSE(tl, res.z[0], 0.6, TOL(1e-13), "state0: z = 0.1 + t without a set");
    law.project = clamp_state;
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_OK);
    CHECK(tl, res.z[0] == R(0.3));
    /* q'' = z: 0.1 + t up to t = 0.2, then 0.3: q(0.5) = 0.1 t^2/2 + t^3/6 to 0.2, then on at
     * 0.3; plus what RK4's stages add past the bound, which this z' = 1 does not stop at (the
     * binding's rate projection does): z 0.3 + h/2 on average over 0.3 s, (h/2) 0.3^2 / 2. */
    CHECK_CLOSE(tl, res.q[0], 0.002 + 0.008 / 6 + 0.3 * 0.3 * 0.3 / 2 + 0.04 * 0.3 + 0.0005 * 0.09 / 2,
                TOL(2e-7), "projected: q from z held at the bound");
    cfg.timing = CTGEN_TIMING_SAMPLED;
    cfg.sample_period = R(0.1);
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_OK);
    CHECK(tl, res.z[0] == R(0.3));

    law.state0 = &outside;
    CHECK(tl, ctgen_controller_initial_state(&law, &z) == CTGEN_OK && z == R(0.3));
    CHECK(tl, ctgen_trajectory_eval(&traj, 0, &ref) == CTGEN_OK);
    for (k = 0; k < 3; ++k) {
        CHECK(tl, ctgen_controller_step(&law, 0, R(0.5), &q, &dq, NULL, &ref, NULL, &z, &tau) == CTGEN_OK);
    }
    CHECK(tl, z == R(0.3) && tau == R(0.3));
    law.state0 = NULL;
    CHECK(tl, ctgen_controller_initial_state(&law, &z) == CTGEN_OK && z == 0);
    CHECK(tl, ctgen_controller_initial_state(NULL, &z) == CTGEN_ERR_ARG);
}

/* A plant that steps itself gets the torque of the step's start, held; the
 * controller state advances by forward Euler (sampled: at samples). */
static void test_self_stepping_plant(tally *tl)
{
    static stepping_plant sp;
    ctgen_sim_config cfg = make_config(CTGEN_TIMING_CONTINUOUS, 0.5, 0.001);
    ctgen_plant plant = make_plant(NULL, &sp);
    ctgen_controller law = make_law(torque_is_state);
    ctgen_trajectory traj = unit_sine();
    ctgen_sim_result res;
    double q = 0, dq = 0, worst = 0;
    int k;

    plant.step = exact_step;
    law.n_state = 1;
    law.state_deriv = state_rate_one;
    memset(&sp, 0, sizeof sp);
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_OK);
    CHECK(tl, sp.n == 500);
    /* z_k = k h (Euler of z' = 1), tau_k = z_k held over step k */
    for (k = 0; k < 500; ++k) {
        const double d = fabs((double)sp.tau[k] - (double)((ctgen_real)k * R(0.001)));
        worst = d > worst ? d : worst;
        q += 0.001 * dq + 0.001 * 0.001 * (double)sp.tau[k] / 2;
        dq += 0.001 * (double)sp.tau[k];
    }
    CHECK_CLOSE(tl, worst, 0.0, TOL(1e-13), "self-stepping: tau_k = z(t_k) held");
    CHECK_CLOSE(tl, res.z[0], 0.5, TOL(1e-12), "self-stepping: z by forward Euler");
    CHECK_CLOSE(tl, res.q[0], q, TOL(1e-13), "self-stepping: q from the held torques");

    cfg.timing = CTGEN_TIMING_SAMPLED;
    cfg.sample_period = R(0.1);
    memset(&sp, 0, sizeof sp);
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_OK);
    CHECK_CLOSE(tl, sp.tau[150], 0.1, TOL(1e-13), "self-stepping, sampled: the sample at 0.1 s held");
    CHECK_CLOSE(tl, res.z[0], 0.5, TOL(1e-13), "self-stepping, sampled: z once per sample");

    plant.step = NULL;
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_ERR_ARG);
}

/* A controller that reads the measured accelerations: at every RK4 stage the
 * plant's own (tau = t on q'' = tau: z' = t, z = t^2 / 2 exactly), where the
 * torque is held the mean over the last step (tau_k = k h held: the mean is
 * (k - 1) h, so z_N = h^2 (N - 1)(N - 2) / 2), and the firmware step refuses
 * to advance such a law without them. */
static void test_measured_acceleration(tally *tl)
{
    static stepping_plant sp;
    ctgen_sim_config cfg = make_config(CTGEN_TIMING_CONTINUOUS, 0.5, 0.001);
    ctgen_plant plant = make_plant(double_integrator, NULL);
    ctgen_controller law = make_law(torque_is_time);
    ctgen_trajectory traj = unit_sine();
    ctgen_reference ref;
    ctgen_sim_result res;
    ctgen_real z = 0, tau = 0, q = 0, dq = 0, ddq = R(2);

    law.n_state = 1;
    law.state_deriv = state_rate_acceleration;
    law.uses_acceleration = 1;
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_OK);
    CHECK_CLOSE(tl, res.z[0], 0.125, TOL(1e-13), "continuous: the stage's acceleration");
    CHECK_CLOSE(tl, res.z[0], res.dq[0], TOL(1e-13), "continuous: z = dq - dq0");

    plant = make_plant(NULL, &sp);
    plant.step = exact_step;
    memset(&sp, 0, sizeof sp);
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_OK);
    CHECK_CLOSE(tl, res.z[0], 0.001 * 0.001 * 499.0 * 498.0 / 2, TOL(1e-12),
                "self-stepping: the mean acceleration over the last step, one step late");

    CHECK(tl, ctgen_trajectory_eval(&traj, 0, &ref) == CTGEN_OK);
    CHECK(tl, ctgen_controller_step(&law, 0, R(0.5), &q, &dq, NULL, &ref, NULL, &z, &tau) == CTGEN_ERR_ARG);
    CHECK(tl, ctgen_controller_step(&law, 0, 0, &q, &dq, NULL, &ref, NULL, &z, &tau) == CTGEN_OK);
    CHECK(tl, ctgen_controller_step(&law, 0, R(0.5), &q, &dq, &ddq, &ref, NULL, &z, &tau) == CTGEN_OK);
    CHECK(tl, z == R(1));
}

static void test_config_checks(tally *tl)
{
    ctgen_sim_config cfg = make_config(CTGEN_TIMING_SAMPLED, 1.0, 0.001);
    long n = 0, r = 0;

    cfg.sample_period = R(0.01);
    CHECK(tl, ctgen_sim_check_config(&cfg, &n, &r) == CTGEN_OK && n == 1000 && r == 10);
    cfg.sample_period = R(0.003);  /* 0.003 / 0.001 = 2.9999999999999996 */
    CHECK(tl, ctgen_sim_check_config(&cfg, &n, &r) == CTGEN_OK && r == 3);
    cfg.sample_period = 0;         /* means Ts = h */
    CHECK(tl, ctgen_sim_check_config(&cfg, &n, &r) == CTGEN_OK && r == 1);
    cfg.sample_period = R(0.0015);
    CHECK(tl, ctgen_sim_check_config(&cfg, &n, &r) == CTGEN_ERR_SAMPLE_PERIOD);
    cfg.sample_period = R(0.0005);
    CHECK(tl, ctgen_sim_check_config(&cfg, &n, &r) == CTGEN_ERR_SAMPLE_PERIOD);
    cfg.sample_period = R(-0.01);
    CHECK(tl, ctgen_sim_check_config(&cfg, &n, &r) == CTGEN_ERR_SAMPLE_PERIOD);
    if (!IS_FLOAT) {
        cfg.sample_period = R(0.01 * (1 + 1e-8));  /* outside 1e-9 relative */
        CHECK(tl, ctgen_sim_check_config(&cfg, &n, &r) == CTGEN_ERR_SAMPLE_PERIOD);
        cfg.sample_period = R(0.01 * (1 + 1e-11)); /* inside */
        CHECK(tl, ctgen_sim_check_config(&cfg, &n, &r) == CTGEN_OK && r == 10);
    }

    /* round(), not floor(): 0.3 / 0.1 = 2.9999999999999996. */
    cfg = make_config(CTGEN_TIMING_BOOK, 0.3, 0.1);
    CHECK(tl, ctgen_sim_check_config(&cfg, &n, NULL) == CTGEN_OK && n == 3);
    cfg = make_config(CTGEN_TIMING_BOOK, 1.0, 0.3);
    CHECK(tl, ctgen_sim_check_config(&cfg, &n, NULL) == CTGEN_OK && n == 3);
    cfg = make_config(CTGEN_TIMING_BOOK, 0.0, 0.1);
    CHECK(tl, ctgen_sim_check_config(&cfg, &n, NULL) == CTGEN_ERR_ARG);
    cfg = make_config(CTGEN_TIMING_BOOK, 1.0, -0.1);
    CHECK(tl, ctgen_sim_check_config(&cfg, &n, NULL) == CTGEN_ERR_ARG);
    cfg = make_config(CTGEN_TIMING_BOOK, 0.01, 0.1);   /* under half a step */
    CHECK(tl, ctgen_sim_check_config(&cfg, &n, NULL) == CTGEN_ERR_ARG);
    cfg = make_config(CTGEN_TIMING_BOOK, 1e9, 1e-3);   /* too many steps */
    CHECK(tl, ctgen_sim_check_config(&cfg, &n, NULL) == CTGEN_ERR_ARG);
    cfg = make_config(CTGEN_TIMING_BOOK, NAN, 1e-3);
    CHECK(tl, ctgen_sim_check_config(&cfg, &n, NULL) == CTGEN_ERR_ARG);
    cfg = make_config(CTGEN_TIMING_BOOK, 1.0, 0.1);
    cfg.log_every = 0;
    CHECK(tl, ctgen_sim_check_config(&cfg, &n, NULL) == CTGEN_ERR_ARG);
    cfg = make_config((ctgen_timing)42, 1.0, 0.1);
    CHECK(tl, ctgen_sim_check_config(&cfg, &n, NULL) == CTGEN_ERR_ARG);
}

static void test_logging_cadence(tally *tl)
{
    static row_log log;
    ctgen_sim_config cfg = make_config(CTGEN_TIMING_BOOK, 1.0, 0.1);
    ctgen_plant plant = make_plant(double_integrator, NULL);
    ctgen_controller law = make_law(torque_is_time);
    ctgen_trajectory traj = unit_sine();
    ctgen_sim_result res;

    memset(&log, 0, sizeof log);
    cfg.log_every = 3;
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, keep_row, &log, &res) == CTGEN_OK);
    CHECK(tl, log.n == 4);
    CHECK(tl, log.step[0] == 0 && log.step[1] == 3 && log.step[2] == 6 && log.step[3] == 9);
    CHECK(tl, log.t[0] == 0 && log.t[3] == R(9) * R(0.1));
    CHECK(tl, log.e[0] == 0);   /* q0 = 0 = qr(0) */
    CHECK(tl, res.steps_done == 10);
    CHECK_CLOSE(tl, res.t, 1.0, TOL(1e-15), "final time = steps * h");

    /* A row callback asking to stop. */
    memset(&log, 0, sizeof log);
    log.stop_after = 2;
    cfg.log_every = 1;
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, keep_row, &log, &res) == CTGEN_ERR_LOG);
    CHECK(tl, log.n == 2 && res.steps_done == 1);
}

static void test_failures(tally *tl)
{
    ctgen_sim_config cfg = make_config(CTGEN_TIMING_CONTINUOUS, 1.0, 0.01);
    ctgen_plant plant = make_plant(blows_up, NULL);
    ctgen_controller law = make_law(torque_is_time);
    ctgen_trajectory traj = unit_sine();
    ctgen_sim_result res;

    /* dq0 = 1 with qdd = 0 until q > 0.5: the step after t = 0.5 s fails. */
    cfg.dq0[0] = 1;
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_ERR_DIVERGED);
    CHECK(tl, isfinite((double)res.q[0]) && isfinite((double)res.dq[0]));
    CHECK(tl, res.steps_done > 40 && res.steps_done < 60);
    CHECK(tl, res.steps_total == 100);

    cfg.q0[0] = R(INFINITY);
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_ERR_ARG);
    cfg.q0[0] = 0;

    plant = make_plant(failing_plant, NULL);
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_ERR_PLANT);

    plant = make_plant(double_integrator, NULL);
    law = make_law(failing_torque);
    cfg.step = R(0.001);
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_ERR_CONTROLLER);
    CHECK(tl, res.steps_done == 4);

    /* Sizes: too many joints, or parts that disagree. */
    law = make_law(torque_is_time);
    plant.nq = CTGEN_MAX_NQ + 1;
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_ERR_NQ);
    plant.nq = 1;
    law.nq = 2;
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_ERR_NQ);
    law.nq = 1;
    law.n_state = CTGEN_MAX_NZ + 1;
    CHECK(tl, ctgen_simulate(&cfg, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_ERR_NQ);
    law.n_state = 0;
    CHECK(tl, ctgen_simulate(NULL, &plant, &law, &traj, NULL, NULL, &res) == CTGEN_ERR_ARG);
}

/* ------------------------------------------------------------------ */
/* CSV and status strings                                              */
/* ------------------------------------------------------------------ */

static void test_csv(tally *tl)
{
    const ctgen_real q[2] = {R(0.1), R(-2)}, dq[2] = {R(1e-20), 0},
                     qr[2] = {R(1.0) / R(3), R(123456789)}, e[2] = {R(-1e-9), R(0.5)},
                     tau[2] = {R(27.382050630742697), R(8)};
    ctgen_csv_writer w;
    ctgen_log_row row;
    char buf[1024];
    FILE *f = tmpfile();
    size_t len;

    CHECK(tl, f != NULL);
    if (f == NULL) {
        return;
    }
    CHECK(tl, ctgen_csv_begin(&w, f, 2) == CTGEN_OK);
    row.nq = 2;
    row.step = 3;
    row.t = R(0.003);
    row.q = q;
    row.dq = dq;
    row.qr = qr;
    row.e = e;
    row.tau = tau;
    CHECK(tl, ctgen_csv_write_row(&w, &row) == 0);
    row.nq = 3;
    CHECK(tl, ctgen_csv_write_row(&w, &row) != 0);   /* wrong size rejected */
    rewind(f);
    CHECK(tl, fgets(buf, sizeof buf, f) != NULL);
    CHECK(tl, strcmp(buf, "t,q1,q2,dq1,dq2,qr1,qr2,e1,e2,tau1,tau2\n") == 0);
    CHECK(tl, fgets(buf, sizeof buf, f) != NULL);
    len = strlen(buf);
    CHECK(tl, len > 0 && buf[len - 1] == '\n');
    if (!IS_FLOAT) {
        CHECK(tl, strcmp(buf, "0.0030000000000000001,0.10000000000000001,-2,9.9999999999999995e-21,0,0.33333333333333331,"
                              "123456789,-1.0000000000000001e-09,0.5,27.382050630742697,8\n") == 0);
    }
    {
        /* Every field reads back to the value written. */
        const ctgen_real *cols[5] = {q, dq, qr, e, tau};
        char *p = buf, *end;
        int c, i, exact = 1;
        exact &= (ctgen_real)strtod(p, &end) == R(0.003);
        for (c = 0; c < 5; ++c) {
            for (i = 0; i < 2; ++i) {
                p = end + 1;
                exact &= (ctgen_real)strtod(p, &end) == cols[c][i];
            }
        }
        CHECK(tl, exact);
    }
    fclose(f);
    CHECK(tl, ctgen_csv_begin(&w, stdout, 0) == CTGEN_ERR_NQ);
}

static void test_status_strings(tally *tl)
{
    int s, all = 1;
    for (s = 0; s <= (int)CTGEN_ERR_UNKNOWN_CONTROLLER + 1; ++s) {
        const char *msg = ctgen_status_string((ctgen_status)s);
        all &= msg != NULL && msg[0] != '\0';
    }
    CHECK(tl, all);
    CHECK(tl, strcmp(ctgen_status_string(CTGEN_OK), "success") == 0);
}

/* ------------------------------------------------------------------ */
/* Sampled references and noise                                        */
/* ------------------------------------------------------------------ */

/* A quintic per joint, p(t) = sum c_j t^j, and its derivatives. */
static void quintic_at(const double *c, double t, double *p, double *v, double *a)
{
    *p = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
    *v = c[1] + t * (2 * c[2] + t * (3 * c[3] + t * (4 * c[4] + t * 5 * c[5])));
    *a = 2 * c[2] + t * (6 * c[3] + t * (12 * c[4] + t * 20 * c[5]));
}

/* Quintic Hermite interpolation is exact for quintics, consistent (dqr, ddqr
 * the derivatives of qr), and held at the end samples outside them. */
static void test_samples(tally *tl)
{
    static const double coef[2][6] = {{0.1, -0.3, 0.5, 0.2, -0.4, 0.15},
                                      {-0.2, 0.7, -0.1, 0.3, 0.05, -0.08}};
    static const double times[4] = {0.0, 0.3, 0.55, 1.2};
    ctgen_real t[4], qr[8], dqr[8], ddqr[8];
    ctgen_samples s;
    ctgen_trajectory traj;
    ctgen_reference ref;
    double p, v, a;
    int k, i;
    const double tol = sizeof(ctgen_real) == sizeof(float) ? 1e-4 : 1e-12;
    for (k = 0; k < 4; ++k) {
        t[k] = R(times[k]);
        for (i = 0; i < 2; ++i) {
            quintic_at(coef[i], times[k], &p, &v, &a);
            qr[2 * k + i] = R(p);
            dqr[2 * k + i] = R(v);
            ddqr[2 * k + i] = R(a);
        }
    }
    s.n = 4;
    s.t = t;
    s.qr = qr;
    s.dqr = dqr;
    s.ddqr = ddqr;
    CHECK(tl, ctgen_trajectory_init_samples(&traj, 2, &s) == CTGEN_OK);
    for (k = 0; k <= 24; ++k) {
        const double tk = 1.2 * k / 24.0;
        CHECK(tl, ctgen_trajectory_eval(&traj, R(tk), &ref) == CTGEN_OK);
        for (i = 0; i < 2; ++i) {
            quintic_at(coef[i], tk, &p, &v, &a);
            CHECK_CLOSE(tl, ref.qr[i], p, tol, "samples: qr of a quintic");
            CHECK_CLOSE(tl, ref.dqr[i], v, tol, "samples: dqr of a quintic");
            CHECK_CLOSE(tl, ref.ddqr[i], a, 100 * tol, "samples: ddqr of a quintic");
        }
    }
    check_derivatives(tl, &traj, 0.41, 1e-3, sizeof(ctgen_real) == sizeof(float) ? 1e-2 : 1e-5);
    CHECK(tl, ctgen_trajectory_eval(&traj, R(5), &ref) == CTGEN_OK);
    CHECK(tl, ref.qr[1] == qr[7] && ref.dqr[1] == 0 && ref.ddqr[1] == 0);
    CHECK(tl, ctgen_trajectory_eval(&traj, R(-1), &ref) == CTGEN_OK);
    CHECK(tl, ref.qr[0] == qr[0] && ref.dqr[0] == 0);
    t[2] = t[1];  /* not increasing */
    CHECK(tl, ctgen_trajectory_init_samples(&traj, 2, &s) == CTGEN_ERR_ARG);
    t[2] = R(0.55);
    s.n = 0;
    CHECK(tl, ctgen_trajectory_init_samples(&traj, 2, &s) == CTGEN_ERR_ARG);
}

/* SplitMix64 against the reference implementation's published outputs
 * (Vigna, prng.di.unimi.it/splitmix64.c: seed 0 starts e220a8397b1dcdaf,
 * 6e789e6aa1b965f4, 06c45d188009454f); noise per sample reproducible. */
static void test_noise(tally *tl)
{
    ctgen_rng rng;
    ctgen_noise noise;
    ctgen_real std[2] = {R(0.5), R(2)}, a[2], b[2], c[2];
    ctgen_rng_seed(&rng, 0);
    CHECK(tl, ctgen_rng_next(&rng) == UINT64_C(0xe220a8397b1dcdaf));
    CHECK(tl, ctgen_rng_next(&rng) == UINT64_C(0x6e789e6aa1b965f4));
    CHECK(tl, ctgen_rng_next(&rng) == UINT64_C(0x06c45d188009454f));
    CHECK(tl, ctgen_rng_uniform(&rng) > 0 && ctgen_rng_uniform(&rng) < 1);
    CHECK(tl, ctgen_noise_init(&noise, 2, 42, std, NULL, std) == CTGEN_OK);
    ctgen_noise_at(&noise, 7, a, NULL, NULL);
    ctgen_noise_at(&noise, 7, b, c, NULL);
    CHECK(tl, a[0] == b[0] && a[1] == b[1] && c[0] == 0 && c[1] == 0);
    ctgen_noise_at(&noise, 8, c, NULL, NULL);
    CHECK(tl, c[0] != a[0]);
    std[1] = R(-1);
    CHECK(tl, ctgen_noise_init(&noise, 2, 42, std, NULL, NULL) == CTGEN_ERR_ARG);
}

int main(void)
{
    tally tl = {0, 0};
    test_controller_state_start_and_projection(&tl);
    test_samples(&tl);
    test_noise(&tl);
    test_sine(&tl);
    test_quintic(&tl);
    test_rk4(&tl);
    test_sampled_hold(&tl);
    test_book_and_continuous(&tl);
    test_controller_state(&tl);
    test_self_stepping_plant(&tl);
    test_measured_acceleration(&tl);
    test_config_checks(&tl);
    test_logging_cadence(&tl);
    test_failures(&tl);
    test_csv(&tl);
    test_status_strings(&tl);
    printf("%d passed, %d failed\n", tl.passed, tl.failed);
    return tl.failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
