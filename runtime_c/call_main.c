/*
 * call_main.c -- ctgen_call: evaluates EVERY generated function of one bound
 * robot (the <R>_FUNCTIONS X-macro of its header) at seeded pseudo-random
 * inputs and prints the outputs, so that a double and a float build can be
 * compared value by value (ctgen build --real float does) and so that the
 * sanitizers and valgrind see every function run.
 *
 * Inputs are multiples of 2^-19 in [-2, 2], exactly representable in float
 * and double, so both builds start from the same numbers; a step length (an
 * input named "h", of <r>_step and <r>_step_jacobian) is one in [0, 2^-5] s,
 * the range of a control loop's step (a 2 s RK4 step of an arm amplifies
 * rounding by the flow's own sensitivity, not the code's); the runtime
 * parameters p, when the robot has them, are the nominal values. Gains are
 * drawn like everything else: the comparison is of arithmetic, not of laws.
 *
 * usage: ctgen_call [SAMPLES [SEED]]   (defaults 200 and 1)
 * Output, one line per function, sample and output port:
 *   name,sample,port,v0,v1,...     (values as %.17g of the double value)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "robot_binding.h"

#define CALL_DEFAULT_SAMPLES 200L
/* Largest port: the NQ x 13 NQ parameter regressor (larger than the 2NQ x 2NQ closed-loop
   matrix lin_F) or the parameter vector. */
#define CALL_MAX_PORT (13 * CTGEN_ROBOT_NQ * CTGEN_ROBOT_NQ > CTGEN_ROBOT_NP \
                       ? 13 * CTGEN_ROBOT_NQ * CTGEN_ROBOT_NQ : CTGEN_ROBOT_NP)
#define CALL_MAX_PORTS 16

typedef int (*casadi_fn)(const casadi_real **arg, casadi_real **res, casadi_int *iw,
                         casadi_real *w, int mem);

/* What the harness needs of one function, all from CasADi's C API. */
typedef struct function_entry {
    const char *name;
    casadi_fn eval;
    casadi_int (*n_in)(void);
    casadi_int (*n_out)(void);
    const casadi_int *(*sparsity_in)(casadi_int i);
    const casadi_int *(*sparsity_out)(casadi_int i);
    const char *(*name_in)(casadi_int i);
} function_entry;

#define CALL_STR_(x) #x
#define CALL_STR(x) CALL_STR_(x)
#define CALL_ENTRY(f)                                                             \
    {CALL_STR(CTGEN_FN(f)), CTGEN_FN(f), CTGEN_FN_SIZE(f, _n_in),                \
     CTGEN_FN_SIZE(f, _n_out), CTGEN_FN_SIZE(f, _sparsity_in),                   \
     CTGEN_FN_SIZE(f, _sparsity_out), CTGEN_FN_SIZE(f, _name_in)},
static const function_entry functions[] = {CTGEN_UC(_FUNCTIONS)(CALL_ENTRY)};
#define N_FUNCTIONS (sizeof functions / sizeof functions[0])

/* Work of the hungriest function: a union has the size of its largest member. */
#define CALL_W_MEMBER(f) casadi_real f[CTGEN_AT_LEAST_1(CTGEN_FN_SIZE(f, _SZ_W))];
#define CALL_IW_MEMBER(f) casadi_int f[CTGEN_AT_LEAST_1(CTGEN_FN_SIZE(f, _SZ_IW))];
typedef union work_w { CTGEN_UC(_FUNCTIONS)(CALL_W_MEMBER) } work_w;
typedef union work_iw { CTGEN_UC(_FUNCTIONS)(CALL_IW_MEMBER) } work_iw;

typedef struct call_buffers {
    casadi_real in[CALL_MAX_PORTS][CALL_MAX_PORT];
    casadi_real out[CALL_MAX_PORTS][CALL_MAX_PORT];
    const casadi_real *arg[CALL_MAX_PORTS];
    casadi_real *res[CALL_MAX_PORTS];
    work_w w;
    work_iw iw;
} call_buffers;

/* xorshift64: small, portable, the same sequence on every target. */
static unsigned long long next_random(unsigned long long *state)
{
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    return *state;
}

/* Each function's own stream: the seed mixed with the FNV-1a hash of its name
 * by one splitmix64 step, so that its inputs depend on nothing but its name,
 * its ports and the seed (a function added to the header changes no other's). */
static unsigned long long function_stream(unsigned long long seed, const char *name)
{
    unsigned long long h = 14695981039346656037ULL, z;
    for (; *name != '\0'; ++name) {
        h = (h ^ (unsigned char)*name) * 1099511628211ULL;
    }
    z = seed + h + 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return z != 0 ? z : 1;
}

/* k 2^-19 for k uniform in [-2^20, 2^20]: exact in float (21 significant bits). */
static casadi_real random_input(unsigned long long *state)
{
    const long k = (long)(next_random(state) % 2097153ULL) - 1048576L;
    return (casadi_real)((double)k / 524288.0);
}

/* k 2^-19 for k uniform in [0, 2^14]: a step length in [0, 2^-5] s, exact in float. */
static casadi_real random_step_length(unsigned long long *state)
{
    const long k = (long)(next_random(state) % 16385ULL);
    return (casadi_real)((double)k / 524288.0);
}

/* Dense size of a port from CasADi's compact sparsity [rows, cols, ...]. */
static int port_size(const casadi_int *sparsity)
{
    return (int)(sparsity[0] * sparsity[1]);
}

static int call_one(const function_entry *f, long sample, unsigned long long *state,
                    call_buffers *b)
{
    const int n_in = (int)f->n_in(), n_out = (int)f->n_out();
    int i, j;
    if (n_in > CALL_MAX_PORTS || n_out > CALL_MAX_PORTS) {
        fprintf(stderr, "ctgen_call: %s has too many ports\n", f->name);
        return 1;
    }
    for (i = 0; i < n_in; ++i) {
        const int size = port_size(f->sparsity_in(i));
        const int is_p = CTGEN_ROBOT_NP > 0 && i == n_in - 1;
        const int is_h = strcmp(f->name_in(i), "h") == 0;
        for (j = 0; j < size; ++j) {
            b->in[i][j] = is_p ? ctgen_robot_nominal_params()[j]
                          : is_h ? random_step_length(state) : random_input(state);
        }
        b->arg[i] = b->in[i];
    }
    for (i = 0; i < n_out; ++i) {
        b->res[i] = b->out[i];
    }
    if (f->eval(b->arg, b->res, (casadi_int *)&b->iw, (casadi_real *)&b->w, 0) != 0) {
        fprintf(stderr, "ctgen_call: %s failed\n", f->name);
        return 1;
    }
    for (i = 0; i < n_out; ++i) {
        const int size = port_size(f->sparsity_out(i));
        printf("%s,%ld,%d", f->name, sample, i);
        for (j = 0; j < size; ++j) {
            printf(",%.17g", (double)b->out[i][j]);
        }
        putchar('\n');
    }
    return 0;
}

int main(int argc, char **argv)
{
    static call_buffers buffers;
    static unsigned long long streams[N_FUNCTIONS];
    long samples = CALL_DEFAULT_SAMPLES, s;
    unsigned long long state = 1;
    size_t k;
    char *end;
    if (argc > 1) {
        samples = strtol(argv[1], &end, 10);
        if (*end != '\0' || samples < 1) {
            fprintf(stderr, "ctgen_call: SAMPLES must be a positive integer, got '%s'\n", argv[1]);
            return 2;
        }
    }
    if (argc > 2) {
        state = strtoull(argv[2], &end, 10);
        if (*end != '\0' || state == 0) {
            fprintf(stderr, "ctgen_call: SEED must be a positive integer, got '%s'\n", argv[2]);
            return 2;
        }
    }
    for (k = 0; k < N_FUNCTIONS; ++k) {
        streams[k] = function_stream(state, functions[k].name);
    }
    for (s = 0; s < samples; ++s) {
        for (k = 0; k < N_FUNCTIONS; ++k) {
            if (call_one(&functions[k], s, &streams[k], &buffers) != 0) {
                return 1;
            }
        }
    }
    return fflush(stdout) != 0;
}
