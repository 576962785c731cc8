/*
 * bench_timing.h -- the timing loop of ctgen_bench (bench_main.c), shared with the
 * Pinocchio->CasADi timing program (pinocchio_casadi/pinocchio_casadi_bench.c) so both
 * sides of `ctgen bench --pinocchio-casadi` are timed the same way.
 *
 * A function is called repeatedly at fixed inputs; the best of CTGEN_BENCH_REPEATS
 * repetitions is reported, since on a shared machine noise only ever adds time. A
 * repetition is at most `calls` calls and about CTGEN_BENCH_TARGET_NS long. A volatile
 * sink keeps calls from being dropped. Include after <time.h> with _POSIX_C_SOURCE set.
 */
#ifndef CTGEN_BENCH_TIMING_H
#define CTGEN_BENCH_TIMING_H

#define CTGEN_BENCH_REPEATS 5
#define CTGEN_BENCH_TARGET_NS 2e7 /* 20 ms per repetition */

typedef int (*casadi_fn)(const casadi_real **arg, casadi_real **res, casadi_int *iw,
                         casadi_real *w, int mem);

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

/* Calls per repetition: `limit`, or fewer so that one repetition lasts about the target. */
static long calibrated_calls(casadi_fn fn, const casadi_real **arg, casadi_real **res, casadi_int *iw,
                             casadi_real *w, long limit)
{
    double start = now_ns(), per_call;
    long k, calls;
    for (k = 0; k < 10; ++k) {
        fn(arg, res, iw, w, 0);
    }
    per_call = (now_ns() - start) / 10.0;
    calls = per_call > 0 ? (long)(CTGEN_BENCH_TARGET_NS / per_call) : limit;
    return calls < 10 ? 10 : (calls > limit ? limit : calls);
}

/* ns per call of one repetition: `calls` calls of fn, each output read into a volatile sink. */
static double ns_per_call(casadi_fn fn, const casadi_real **arg, casadi_real **res, casadi_int *iw,
                          casadi_real *w, long calls)
{
    volatile casadi_real sink = 0;
    double start = now_ns();
    long k;
    for (k = 0; k < calls; ++k) {
        fn(arg, res, iw, w, 0);
        sink += res[0][0];
    }
    (void)sink;
    return (now_ns() - start) / (double)calls;
}

/* ns per call of fn, best of CTGEN_BENCH_REPEATS; *calls_used: the limit in, the calls made out. */
static double best_ns_per_call(casadi_fn fn, const casadi_real **arg, casadi_real **res, casadi_int *iw,
                               casadi_real *w, long *calls_used)
{
    double best = 1e300;
    int r;
    long calls = calibrated_calls(fn, arg, res, iw, w, *calls_used);
    *calls_used = calls;
    for (r = 0; r < CTGEN_BENCH_REPEATS; ++r) {
        double elapsed = ns_per_call(fn, arg, res, iw, w, calls);
        if (elapsed < best) {
            best = elapsed;
        }
    }
    return best;
}

#ifdef CTGEN_BENCH_PAIRED /* defined by the programs that time pairs */
/* Two functions of the same inputs, timed in alternating repetitions, best of
   2 CTGEN_BENCH_REPEATS each, so that a slow spell of the shared machine falls on both and
   their ratio does not depend on when each was timed. res_a and res_b are their outputs;
   calls_used as for best_ns_per_call, one limit for both. */
static void best_pair_ns_per_call(casadi_fn a, casadi_fn b, const casadi_real **arg, casadi_real **res_a,
                                  casadi_real **res_b, casadi_int *iw, casadi_real *w, long *calls_used,
                                  double *ns_a, double *ns_b)
{
    long limit = *calls_used;
    long calls_a = calibrated_calls(a, arg, res_a, iw, w, limit), calls_b = calibrated_calls(b, arg, res_b, iw, w, limit);
    int r;
    *ns_a = *ns_b = 1e300;
    *calls_used = calls_a < calls_b ? calls_a : calls_b;
    for (r = 0; r < 2 * CTGEN_BENCH_REPEATS; ++r) {
        double elapsed = ns_per_call(a, arg, res_a, iw, w, calls_a);
        *ns_a = elapsed < *ns_a ? elapsed : *ns_a;
        elapsed = ns_per_call(b, arg, res_b, iw, w, calls_b);
        *ns_b = elapsed < *ns_b ? elapsed : *ns_b;
    }
}
#endif

#endif
