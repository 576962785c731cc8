/*
 * pinocchio_casadi_bench.c -- the C that CasADi emits for Pinocchio<casadi::SX>'s functions
 * (pinocchio_casadi.cpp, emitted by gen/ctgen/bench/pinocchio_casadi.py as pinocchio_casadi.c),
 * timed beside ctgen's own C of the same arm, in this one program, at the state ctgen_bench
 * prints: each pair in alternating repetitions (bench_timing.h), so that a slow spell of a
 * shared machine falls on both sides of a ratio.
 *
 * Build: cc $(BENCH_CFLAGS) -DNQ=n -DCTGEN_PAIR_ROBOT=<r> '-DCTGEN_PAIR_HEADER="<r>.h"'
 *        -I<runtime_c> -I<emitted> -I<generated> pinocchio_casadi_bench.c pinocchio_casadi.c
 *        <generated>/<r>_{ct_pd,id,M,fd,N,id_derivatives,fd_derivatives}.c -lm
 * Input (stdin): ctgen_bench's state lines, "state,NAME,v1 v2 ..." for q, dq, qdd, dqr, ddqr, kp, kv.
 * Output: per function "NAME,ns_per_call,calls" (pinocchio_casadi_<q> and <r>_<q>), then
 * "value,NAME,v1 v2 ..." (its outputs, each column-major, one after the other, %.17g), so
 * ctgen can check both sides compute the same thing; every output of both sides is computed
 * (the derivatives have three: the two partials and M or M^-1); last the same for
 * "trig_floor", sin and cos of q_2..q_n alone (the libm floor of an M(q)).
 */
#define _POSIX_C_SOURCE 199309L
#define CTGEN_BENCH_PAIRED

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "pinocchio_casadi.h"
#include "bench_timing.h"

#ifndef NQ
#error "compile with -DNQ=<number of joints>"
#endif
#if !defined(CTGEN_PAIR_ROBOT) || !defined(CTGEN_PAIR_HEADER)
#error "compile with -DCTGEN_PAIR_ROBOT=<r> and -DCTGEN_PAIR_HEADER=\"<r>.h\" (ctgen's side)"
#endif
#include CTGEN_PAIR_HEADER

#define PAIR_CAT_(a, b) a##b
#define PAIR_CAT(a, b) PAIR_CAT_(a, b)
#define CTGEN(f) PAIR_CAT(PAIR_CAT(CTGEN_PAIR_ROBOT, _), f)
#define PAIR_STR_(x) #x
#define PAIR_STR(x) PAIR_STR_(x)

#define N_STATE 7
#define LINE_MAX_CHARS (64 + 32 * NQ)
/* Outputs of one function, all of them together: at most three NQ x NQ matrices. */
#define N_OUT_MAX 3
#define OUT_MAX (N_OUT_MAX * NQ * NQ)

typedef int (*work_fn)(casadi_int *, casadi_int *, casadi_int *, casadi_int *);

typedef struct pc_side {
    const char *name;
    casadi_fn fn;
    work_fn work;
} pc_side;

typedef struct pc_case {
    pc_side pinocchio, ctgen; /* ctgen.fn is NULL for a case timed alone */
    const casadi_int *(*sparsity_out)(casadi_int);
    casadi_int (*n_out)(void); /* both sides have the same outputs, in the same order */
    int n_args;                /* the first n_args of q, dq, qdd, dqr, ddqr, kp, kv */
} pc_case;

#define PAIR(q, n_args)                                                                                 \
    {{"pinocchio_casadi_" #q, pinocchio_casadi_##q, pinocchio_casadi_##q##_work},                       \
     {PAIR_STR(CTGEN(q)), CTGEN(q), CTGEN(q##_work)}, pinocchio_casadi_##q##_sparsity_out,              \
     pinocchio_casadi_##q##_n_out, n_args}

/* sin and cos of q_2..q_n alone, in CasADi's convention so that it is timed like the rest:
   the libm calls of an M(q) that depends on every angle but the first (M never depends on
   q_1), below which no such M can go whatever its arithmetic. */
static const casadi_int trig_floor_pattern[3] = {2 * (NQ - 1), 1, 1};

static int trig_floor(const casadi_real **arg, casadi_real **res, casadi_int *iw, casadi_real *w, int mem)
{
    int i;
    (void)iw;
    (void)w;
    (void)mem;
    for (i = 1; i < NQ; ++i) {
        /* the angle read once, so that gcc makes one sincos call of the pair */
        const casadi_real angle = arg[0][i], sine = sin(angle), cosine = cos(angle);
        res[0][2 * (i - 1)] = sine;
        res[0][2 * (i - 1) + 1] = cosine;
    }
    return 0;
}

static int trig_floor_work(casadi_int *sz_arg, casadi_int *sz_res, casadi_int *sz_iw, casadi_int *sz_w)
{
    *sz_arg = 1;
    *sz_res = 1;
    *sz_iw = 0;
    *sz_w = 0;
    return 0;
}

static const casadi_int *trig_floor_sparsity_out(casadi_int i)
{
    (void)i;
    return trig_floor_pattern;
}

static casadi_int trig_floor_n_out(void)
{
    return 1;
}

static const pc_case cases[] = {
    PAIR(ct_pd, 7), PAIR(id, 3), PAIR(M, 1), PAIR(fd, 3), PAIR(N, 2),
    PAIR(id_derivatives, 3), PAIR(fd_derivatives, 3),
    {{"trig_floor", trig_floor, trig_floor_work}, {NULL, NULL, NULL}, trig_floor_sparsity_out, trig_floor_n_out, 1},
};

static const char *const state_names[N_STATE] = {"q", "dq", "qdd", "dqr", "ddqr", "kp", "kv"};

/* Reads the N_STATE state lines; 0 on success. */
static int read_state(casadi_real state[N_STATE][NQ])
{
    static char line[LINE_MAX_CHARS];
    int seen = 0;
    while (fgets(line, sizeof line, stdin) != NULL) {
        char *name, *values, *token;
        int k, i = 0;
        if (strncmp(line, "state,", 6) != 0) continue;
        name = line + 6;
        values = strchr(name, ',');
        if (values == NULL) return 1;
        *values++ = '\0';
        for (k = 0; k < N_STATE && strcmp(name, state_names[k]) != 0; ++k) {
        }
        if (k == N_STATE) return 1;
        for (token = strtok(values, " \n"); token != NULL && i < NQ; token = strtok(NULL, " \n")) {
            state[k][i++] = (casadi_real)strtod(token, NULL);
        }
        if (i != NQ) return 1;
        seen |= 1 << k;
    }
    return seen == (1 << N_STATE) - 1 ? 0 : 1;
}

int main(int argc, char **argv)
{
    static casadi_real state[N_STATE][NQ], out[OUT_MAX], out_ctgen[OUT_MAX];
    long calls = 200000;
    size_t c;
    if (argc > 1) {
        char *end;
        calls = strtol(argv[1], &end, 10);
        if (*end != '\0' || calls < 1) {
            fprintf(stderr, "pinocchio_casadi_bench: calls must be a positive integer, got '%s'\n", argv[1]);
            return 2;
        }
    }
    if (read_state(state) != 0) {
        fprintf(stderr, "pinocchio_casadi_bench: expected the %d state lines of ctgen_bench on stdin\n", N_STATE);
        return 2;
    }
    for (c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        const pc_case *pc = &cases[c];
        const pc_side *sides[2];
        casadi_int sz_arg = 1, sz_res = 1, sz_iw = 1, sz_w = 1, size = 0, k, n_out = pc->n_out();
        casadi_int offset[N_OUT_MAX];
        const casadi_real **arg;
        casadi_real **res, **res_ctgen, *w;
        casadi_int *iw;
        long used = calls;
        double ns[2];
        int i, s, n_sides = pc->ctgen.fn != NULL ? 2 : 1;
        sides[0] = &pc->pinocchio;
        sides[1] = &pc->ctgen;
        for (s = 0; s < n_sides; ++s) { /* work for whichever side needs more */
            casadi_int a, r, iwn, wn;
            sides[s]->work(&a, &r, &iwn, &wn);
            sz_arg = a > sz_arg ? a : sz_arg;
            sz_res = r > sz_res ? r : sz_res;
            sz_iw = iwn > sz_iw ? iwn : sz_iw;
            sz_w = wn > sz_w ? wn : sz_w;
        }
        for (k = 0; k < n_out && k < N_OUT_MAX; ++k) { /* the outputs one after the other */
            const casadi_int *pattern = pc->sparsity_out(k);
            offset[k] = size;
            size += pattern[0] * pattern[1];
        }
        arg = malloc(sizeof *arg * (size_t)sz_arg);
        res = malloc(sizeof *res * (size_t)sz_res);
        res_ctgen = malloc(sizeof *res_ctgen * (size_t)sz_res);
        iw = malloc(sizeof *iw * (size_t)sz_iw);
        w = malloc(sizeof *w * (size_t)sz_w);
        if (arg == NULL || res == NULL || res_ctgen == NULL || iw == NULL || w == NULL || size > OUT_MAX ||
            n_out > N_OUT_MAX || n_out > sz_res) {
            fprintf(stderr, "pinocchio_casadi_bench: %s: no memory for its work, or outputs beyond %d NQ x NQ\n",
                    pc->pinocchio.name, N_OUT_MAX);
            return 1;
        }
        for (i = 0; i < pc->n_args; ++i) arg[i] = state[i];
        for (k = 0; k < sz_res; ++k) { /* every output computed, as a caller wanting all of them has it */
            res[k] = k < n_out ? out + offset[k] : NULL;
            res_ctgen[k] = k < n_out ? out_ctgen + offset[k] : NULL;
        }
        if (n_sides == 2) {
            best_pair_ns_per_call(pc->pinocchio.fn, pc->ctgen.fn, arg, res, res_ctgen, iw, w, &used, &ns[0], &ns[1]);
        } else {
            ns[0] = best_ns_per_call(pc->pinocchio.fn, arg, res, iw, w, &used);
        }
        for (s = 0; s < n_sides; ++s) {
            const casadi_real *values = s == 0 ? out : out_ctgen;
            printf("%s,%.3f,%ld\nvalue,%s,", sides[s]->name, ns[s], used, sides[s]->name);
            for (k = 0; k < size; ++k) printf(k ? " %.17g" : "%.17g", (double)values[k]);
            printf("\n");
        }
        free(arg);
        free(res);
        free(res_ctgen);
        free(iw);
        free(w);
    }
    return 0;
}
