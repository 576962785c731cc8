/*
 * bench_main.c -- ctgen_bench: nanoseconds per call of each generated function of one
 * robot, timed in a C loop (ctgen bench drives it and formats the table).
 *
 * Every function is called repeatedly at a fixed, nonzero state (bench_timing.h: best of
 * CTGEN_BENCH_REPEATS repetitions of about CTGEN_BENCH_TARGET_NS each, so a 100 us
 * Jacobian does not take minutes).
 * Built with -DCTGEN_BENCH_BOOK_PLANAR2 it also times the textbook's hand-written law
 * (book_ct_planar2.c) at the same state and checks it computes the same torque.
 *
 * Output: first the bench state, "state,NAME,v1 v2 ..." for q, dq, qdd (the third input of
 * fd/id, of their derivatives and tau of the step, also qr of ct_pd), dqr, ddqr, kp, kv, so that other tools
 * can be timed at the same point; then per function "name,ns_per_call,calls" and
 * "value,name,v1 v2 ..." (its first output at the state, column-major); then for the book law
 * "book_ct_planar2,ns,calls", "ct_pd_beside_book,ns,calls" (ct_pd timed again in alternating
 * repetitions with the book law) and "book_vs_generated_max_abs_diff,value,0".
 */
#define _POSIX_C_SOURCE 199309L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "robot_binding.h"
#include "bench_timing.h"

#ifdef CTGEN_BENCH_BOOK_PLANAR2
#include "book_ct_planar2.h"
#endif

#define BENCH_STR_(x) #x
#define BENCH_STR(x) BENCH_STR_(x)
#define CTGEN_STR_FN(f) BENCH_STR(CTGEN_FN(f))
#define NQ CTGEN_ROBOT_NQ
#define NP CTGEN_AT_LEAST_1(CTGEN_ROBOT_NP)

/* Work large enough for every benchmarked function. */
#define MAX2(a, b) ((a) > (b) ? (a) : (b))
#define SZ(f, what) CTGEN_FN_SIZE(f, what)
#define MAX_DYNAMICS(what) \
    MAX2(MAX2(MAX2(MAX2(SZ(M, what), SZ(N, what)), MAX2(SZ(G, what), SZ(C, what))), \
              MAX2(MAX2(SZ(fd, what), SZ(id, what)), MAX2(MAX2(SZ(dN_dq, what), SZ(dN_ddq, what)), SZ(ct_pd, what)))), \
         MAX2(MAX2(SZ(id_derivatives, what), SZ(fd_derivatives, what)), MAX2(SZ(step, what), SZ(step_jacobian, what))))
/* CTGEN_BENCH_REGRESSOR (make BENCH_REGRESSOR=yes, a chain's code): the parameter regressors
   too (Y and the Slotine-Li Yr), whose output (NQ x 13 NQ) is the largest. */
#ifdef CTGEN_BENCH_REGRESSOR
#define MAX_REGRESSORS(what) \
    MAX2(MAX2(MAX2(SZ(regressor, what), SZ(regressor_base, what)), MAX2(SZ(regressor_sl, what), SZ(regressor_sl_base, what))), \
         SZ(slotine_li, what))
#define MAX_OF(what) MAX2(MAX_DYNAMICS(what), MAX_REGRESSORS(what))
#define BENCH_OUT (13 * NQ * NQ)
#else
#define MAX_OF(what) MAX_DYNAMICS(what)
/* step_jacobian's d x+/dx, 2 NQ x 2 NQ */
#define BENCH_OUT (4 * NQ * NQ)
#endif

#if CTGEN_ROBOT_HAS_KINEMATICS
#define MAX_KINEMATICS(what) \
    MAX2(MAX2(MAX2(SZ(fk, what), SZ(J, what)), MAX2(SZ(Jdot_dq, what), SZ(Lambda, what))), \
         MAX2(SZ(fk_J, what), MAX2(SZ(ct_task, what), SZ(osc, what))))
#else
#define MAX_KINEMATICS(what) 0
#endif
#define MAX_ALL(what) MAX2(MAX_OF(what), MAX_KINEMATICS(what))

/* The inputs of a task-space law without p (ctgen.codegen.laws.TASK_PORTS); bind_task_args
   fills that many (and p) whether or not the robot has kinematics. */
#define TASK_ARGS 12

typedef struct bench_work {
    const casadi_real *arg[MAX2(TASK_ARGS + 1, MAX_ALL(_SZ_ARG))];
    casadi_real *res[MAX2(3, MAX_ALL(_SZ_RES))];
    casadi_int iw[CTGEN_AT_LEAST_1(MAX_ALL(_SZ_IW))];
    casadi_real w[CTGEN_AT_LEAST_1(MAX_ALL(_SZ_W))];
} bench_work;

/* The task-space inputs: pr, Rr, dxr, ddxr, then qr = q (the posture), task gains,
 * null-space gains and the damping (ctgen.codegen.laws.TASK_PORTS). */
typedef struct bench_task_inputs {
    casadi_real pr[3], Rr[9], dxr[6], ddxr[6], kp[6], kv[6], kp_null[NQ], kv_null[NQ], damping;
} bench_task_inputs;

/* Inputs shared by all functions: q, dq, and a third vector (tau, qdd or qr) ... The
   adaptive law's (a chain's code) besides: its estimate theta_hat and gamma, 13 per joint. */
typedef struct bench_inputs {
    casadi_real q[NQ], dq[NQ], v3[NQ], dqr[NQ], ddqr[NQ], kp[NQ], kv[NQ], p[NP];
    casadi_real theta[13 * NQ], gamma[13 * NQ], h;
} bench_inputs;

/* The inputs of an adaptive law without p: q, dq, qr, dqr, ddqr, theta_hat, lambda, kd,
   gamma (ctgen.codegen.laws.adaptive_law_function). */
#define ADAPTIVE_ARGS 9
/* The inputs of a step of the plant (step, step_jacobian): q, dq, tau (v3) and the step
   length h; a kind of its own, as no other function takes 10 inputs. */
#define STEP_ARGS 10
#define STEP_LENGTH 1e-3

typedef struct bench_case {
    const char *name;
    casadi_fn fn;
    int n_args; /* without p; TASK_ARGS: the inputs of a task-space law, ADAPTIVE_ARGS an adaptive law's */
    const casadi_int *(*sparsity_out)(casadi_int); /* the first output's size, printed after timing */
} bench_case;

#define BENCH_CASE(f, n_args) {CTGEN_STR_FN(f), CTGEN_FN(f), n_args, CTGEN_FN_SIZE(f, _sparsity_out)}


static const bench_case cases[] = {
    BENCH_CASE(M, 1),
    BENCH_CASE(N, 2),
    BENCH_CASE(G, 1),
    BENCH_CASE(C, 2),
    BENCH_CASE(fd, 3),
    BENCH_CASE(id, 3),
    BENCH_CASE(dN_dq, 2),
    BENCH_CASE(dN_ddq, 2),
    BENCH_CASE(ct_pd, 7),
    BENCH_CASE(id_derivatives, 3),
    BENCH_CASE(fd_derivatives, 3),
    BENCH_CASE(step, STEP_ARGS),
    BENCH_CASE(step_jacobian, STEP_ARGS),
#if CTGEN_ROBOT_HAS_KINEMATICS
    BENCH_CASE(fk, 1),
    BENCH_CASE(J, 1),
    BENCH_CASE(fk_J, 1),
    BENCH_CASE(Jdot_dq, 2),
    BENCH_CASE(Lambda, 1),
    BENCH_CASE(ct_task, TASK_ARGS),
    BENCH_CASE(osc, TASK_ARGS),
#endif
#ifdef CTGEN_BENCH_REGRESSOR
    BENCH_CASE(regressor, 3),
    BENCH_CASE(regressor_base, 3),
    BENCH_CASE(regressor_sl, 4),
    BENCH_CASE(regressor_sl_base, 4),
    BENCH_CASE(slotine_li, ADAPTIVE_ARGS),
#endif
};

static void fill_inputs(bench_inputs *in)
{
    int i;
    for (i = 0; i < NQ; ++i) {
        double s = (double)(i + 1);
        in->q[i] = (casadi_real)(0.3 * s - 0.7);
        in->dq[i] = (casadi_real)(0.5 - 0.2 * s);
        in->v3[i] = (casadi_real)(0.1 * s);
        in->dqr[i] = (casadi_real)(0.05 * s);
        in->ddqr[i] = (casadi_real)(-0.2 * s);
        in->kp[i] = (casadi_real)100.0;
        in->kv[i] = (casadi_real)20.0;
    }
    for (i = 0; i < CTGEN_ROBOT_NP; ++i) {
        in->p[i] = ctgen_robot_nominal_params()[i];
    }
    for (i = 0; i < 13 * NQ; ++i) {
        in->theta[i] = (casadi_real)(0.5 + 0.01 * (double)i);
        in->gamma[i] = (casadi_real)1.0;
    }
    in->h = (casadi_real)STEP_LENGTH;
}

static void fill_task_inputs(bench_task_inputs *task)
{
    int i;
    for (i = 0; i < 9; ++i) {
        task->Rr[i] = (casadi_real)(i % 4 == 0 ? 1.0 : 0.0);
    }
    for (i = 0; i < 6; ++i) {
        task->dxr[i] = (casadi_real)(0.01 * (double)i);
        task->ddxr[i] = (casadi_real)(-0.02 * (double)i);
        task->kp[i] = (casadi_real)100.0;
        task->kv[i] = (casadi_real)20.0;
    }
    for (i = 0; i < 3; ++i) {
        task->pr[i] = (casadi_real)(0.3 - 0.1 * (double)i);
    }
    for (i = 0; i < NQ; ++i) {
        task->kp_null[i] = (casadi_real)25.0;
        task->kv_null[i] = (casadi_real)10.0;
    }
    task->damping = (casadi_real)0.01;
}

/* arg[] at ``order`` (n inputs), then p with symbolic parameters. */
static void bind_order(bench_work *work, const casadi_real *const *order, int n, const bench_inputs *in)
{
    int i;
    for (i = 0; i < n; ++i) {
        work->arg[i] = order[i];
    }
    if (CTGEN_ROBOT_NP > 0) {
        work->arg[n] = in->p;
    }
}

/* A task law's arguments: q, dq, pr, Rr, dxr, ddxr, qr (= q), kp, kv, kp_null, kv_null, damping. */
static void bind_task_args(bench_work *work, const bench_inputs *in, const bench_task_inputs *task)
{
    const casadi_real *order[TASK_ARGS];
    order[0] = in->q;
    order[1] = in->dq;
    order[2] = task->pr;
    order[3] = task->Rr;
    order[4] = task->dxr;
    order[5] = task->ddxr;
    order[6] = in->q;
    order[7] = task->kp;
    order[8] = task->kv;
    order[9] = task->kp_null;
    order[10] = task->kv_null;
    order[11] = &task->damping;
    bind_order(work, order, TASK_ARGS, in);
}

/* An adaptive law's arguments: q, dq, qr (v3), dqr, ddqr, theta_hat, lambda (kv's numbers),
   kd (kp's), gamma. */
static void bind_adaptive_args(bench_work *work, const bench_inputs *in)
{
    const casadi_real *order[ADAPTIVE_ARGS];
    order[0] = in->q;
    order[1] = in->dq;
    order[2] = in->v3;
    order[3] = in->dqr;
    order[4] = in->ddqr;
    order[5] = in->theta;
    order[6] = in->kv;
    order[7] = in->kp;
    order[8] = in->gamma;
    bind_order(work, order, ADAPTIVE_ARGS, in);
}

/* A step's arguments: q, dq, tau (v3), h. */
static void bind_step_args(bench_work *work, const bench_inputs *in)
{
    const casadi_real *order[4];
    order[0] = in->q;
    order[1] = in->dq;
    order[2] = in->v3;
    order[3] = &in->h;
    bind_order(work, order, 4, in);
}

/* Point arg[] at the inputs in each function's order: q, dq, v3, dqr, ddqr, kp, kv, [p]. */
static void bind_args(bench_work *work, const bench_inputs *in, int n_args)
{
    const casadi_real *order[7];
    order[0] = in->q;
    order[1] = in->dq;
    order[2] = in->v3;
    order[3] = in->dqr;
    order[4] = in->ddqr;
    order[5] = in->kp;
    order[6] = in->kv;
    bind_order(work, order, n_args, in);
}

static void print_state(const char *name, const casadi_real *v, int n)
{
    int i;
    printf("state,%s,", name);
    for (i = 0; i < n; ++i) {
        printf(i ? " %.17g" : "%.17g", (double)v[i]);
    }
    printf("\n");
}

/* "value,NAME,v1 v2 ..." (the first output, column-major): other tools timed at the same
   state check they compute the same. */
static void print_output(const bench_case *c, const casadi_real *out)
{
    const casadi_int *pattern = c->sparsity_out(0);
    casadi_int k, size = pattern[0] * pattern[1];
    printf("value,%s,", c->name);
    for (k = 0; k < size; ++k) {
        printf(k ? " %.17g" : "%.17g", (double)out[k]);
    }
    printf("\n");
}

static double time_case(const bench_case *c, bench_work *work, casadi_real *out, long *calls_used)
{
    work->res[0] = out;
    return best_ns_per_call(c->fn, work->arg, work->res, work->iw, work->w, calls_used);
}

#ifdef CTGEN_BENCH_BOOK_PLANAR2
/* The hand-written law and the generated ct_pd, timed in alternating repetitions (best of
   2 CTGEN_BENCH_REPEATS each), so that a slow spell of the shared machine falls on both
   and their ratio does not depend on when each was timed. */
static void bench_book(const bench_inputs *in, bench_work *work, casadi_real *generated_tau, long calls)
{
    volatile double sink = 0;
    double x[4], qd[2], qdp[2], qdpp[2], tau[2], best_book = 1e300, best_generated = 1e300, diff;
    int r;
    long k;
    x[0] = in->q[0];
    x[1] = in->q[1];
    x[2] = in->dq[0];
    x[3] = in->dq[1];
    qd[0] = in->v3[0];
    qd[1] = in->v3[1];
    qdp[0] = in->dqr[0];
    qdp[1] = in->dqr[1];
    qdpp[0] = in->ddqr[0];
    qdpp[1] = in->ddqr[1];
    bind_args(work, in, 7);
    work->res[0] = generated_tau;
    for (r = 0; r < 2 * CTGEN_BENCH_REPEATS; ++r) {
        double start = now_ns(), elapsed;
        for (k = 0; k < calls; ++k) {
            book_ct_planar2(x, qd, qdp, qdpp, in->kp[0], in->kv[0], tau);
            sink += tau[0];
        }
        elapsed = (now_ns() - start) / (double)calls;
        best_book = elapsed < best_book ? elapsed : best_book;
        start = now_ns();
        for (k = 0; k < calls; ++k) {
            CTGEN_FN(ct_pd)(work->arg, work->res, work->iw, work->w, 0);
            sink += generated_tau[0];
        }
        elapsed = (now_ns() - start) / (double)calls;
        best_generated = elapsed < best_generated ? elapsed : best_generated;
    }
    (void)sink;
    diff = fabs(tau[0] - (double)generated_tau[0]);
    if (fabs(tau[1] - (double)generated_tau[1]) > diff) {
        diff = fabs(tau[1] - (double)generated_tau[1]);
    }
    printf("book_ct_planar2,%.3f,%ld\n", best_book, calls);
    printf("ct_pd_beside_book,%.3f,%ld\n", best_generated, calls);
    printf("book_vs_generated_max_abs_diff,%.3e,0\n", diff);
}
#endif

int main(int argc, char **argv)
{
    static bench_work work;
    /* room for the largest output: M (NQ x NQ), J (6 x NQ) or Y (NQ x 13 NQ); fk's R and fk_J's R, J */
    /* out2: fk_J's R, the adaptive law's dtheta_hat (13 NQ), the derivatives' second (NQ x NQ)
       or step_jacobian's d x+/dtau (2 NQ x NQ);
       out3: fk_J's J or the derivatives' third (M or its inverse) */
    static casadi_real out[MAX2(BENCH_OUT, 6 * NQ)], out2[MAX2(MAX2(9, 13 * NQ), 2 * NQ * NQ)],
        out3[MAX2(6 * NQ, NQ * NQ)];
    bench_inputs in;
    bench_task_inputs task;
    long calls = 200000;
    size_t i;
    if (argc > 1) {
        char *end;
        calls = strtol(argv[1], &end, 10);
        if (*end != '\0' || calls < 1) {
            fprintf(stderr, "ctgen_bench: calls must be a positive integer, got '%s'\n", argv[1]);
            return 2;
        }
    }
    fill_inputs(&in);
    fill_task_inputs(&task);
    work.res[1] = out2;
    work.res[2] = out3;
    print_state("q", in.q, NQ);
    print_state("dq", in.dq, NQ);
    print_state("qdd", in.v3, NQ);
    print_state("dqr", in.dqr, NQ);
    print_state("ddqr", in.ddqr, NQ);
    print_state("kp", in.kp, NQ);
    print_state("kv", in.kv, NQ);
    for (i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        double ns;
        long used = calls;
        if (cases[i].n_args == TASK_ARGS) {
            bind_task_args(&work, &in, &task);
        } else if (cases[i].n_args == ADAPTIVE_ARGS) {
            bind_adaptive_args(&work, &in);
        } else if (cases[i].n_args == STEP_ARGS) {
            bind_step_args(&work, &in);
        } else {
            bind_args(&work, &in, cases[i].n_args);
        }
        ns = time_case(&cases[i], &work, out, &used);
        printf("%s,%.3f,%ld\n", cases[i].name, ns, used);
        print_output(&cases[i], out);
    }
#ifdef CTGEN_BENCH_BOOK_PLANAR2
    bench_book(&in, &work, out, calls);
#endif
    return 0;
}
