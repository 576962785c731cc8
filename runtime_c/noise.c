/*
 * noise.c -- seeded Gaussian measurement noise: a SplitMix64 generator,
 * Box-Muller normals, noise per sample as a pure function of (seed, k), a
 * row filter that adds it to the log and a controller wrapper that feeds it
 * back. No global state: every generator lives in its caller's struct.
 */
#include "ctgen_math.h"

#if CTGEN_REAL_IS_FLOAT(CTGEN_REAL)
#define ctgen_log logf
#define ctgen_sqrt sqrtf
/* 24 bits: every integer below 2^24 is a float. */
#define UNIFORM_BITS 24
#else
#define ctgen_log log
#define ctgen_sqrt sqrt
#define UNIFORM_BITS 53
#endif

/* SplitMix64's increment (the golden ratio in 64 bits) and finaliser. */
#define GOLDEN UINT64_C(0x9E3779B97F4A7C15)

static uint64_t mix64(uint64_t z)
{
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

void ctgen_rng_seed(ctgen_rng *rng, uint64_t seed)
{
    if (rng != NULL) {
        rng->state = seed;
    }
}

uint64_t ctgen_rng_next(ctgen_rng *rng)
{
    rng->state += GOLDEN;
    return mix64(rng->state);
}

ctgen_real ctgen_rng_uniform(ctgen_rng *rng)
{
    /* (k + 1/2) / 2^bits: never 0 (log(0)) and never 1. */
    const uint64_t k = ctgen_rng_next(rng) >> (64 - UNIFORM_BITS);
    const ctgen_real scale = CTGEN_R(1) / (ctgen_real)(UINT64_C(1) << UNIFORM_BITS);
    return ((ctgen_real)k + CTGEN_R(0.5)) * scale;
}

ctgen_real ctgen_rng_gaussian(ctgen_rng *rng)
{
    const ctgen_real u1 = ctgen_rng_uniform(rng);
    const ctgen_real u2 = ctgen_rng_uniform(rng);
    return ctgen_sqrt(CTGEN_R(-2) * ctgen_log(u1)) * ctgen_cos(CTGEN_R(2) * CTGEN_PI * u2);
}

static int valid_stds(const ctgen_real *std, int nq)
{
    int i;
    for (i = 0; std != NULL && i < nq; ++i) {
        if (!ctgen_is_finite(std[i]) || std[i] < 0) {
            return 0;
        }
    }
    return 1;
}

static void copy_std(ctgen_real *out, const ctgen_real *std, int nq)
{
    int i;
    for (i = 0; i < CTGEN_MAX_NQ; ++i) {
        out[i] = (std != NULL && i < nq) ? std[i] : CTGEN_R(0);
    }
}

ctgen_status ctgen_noise_init(ctgen_noise *noise, int nq, uint64_t seed,
                              const ctgen_real *std_q, const ctgen_real *std_dq,
                              const ctgen_real *std_tau)
{
    if (noise == NULL) {
        return CTGEN_ERR_ARG;
    }
    if (nq < 1 || nq > CTGEN_MAX_NQ) {
        return CTGEN_ERR_NQ;
    }
    if (!valid_stds(std_q, nq) || !valid_stds(std_dq, nq) || !valid_stds(std_tau, nq)) {
        return CTGEN_ERR_ARG;
    }
    noise->seed = seed;
    noise->nq = nq;
    copy_std(noise->std_q, std_q, nq);
    copy_std(noise->std_dq, std_dq, nq);
    copy_std(noise->std_tau, std_tau, nq);
    return CTGEN_OK;
}

/* nq normals times std into out (or drawn and dropped when out is NULL, so
 * the next channel's draws do not move). */
static void draw(ctgen_rng *rng, const ctgen_real *std, int nq, ctgen_real *out)
{
    int i;
    for (i = 0; i < nq; ++i) {
        const ctgen_real z = ctgen_rng_gaussian(rng);
        if (out != NULL) {
            out[i] = std[i] * z;
        }
    }
}

void ctgen_noise_at(const ctgen_noise *noise, long k, ctgen_real *n_q,
                    ctgen_real *n_dq, ctgen_real *n_tau)
{
    ctgen_rng rng;
    /* One independent stream per sample: the seed and the index each pass
     * through the finaliser, so neighbouring (seed, k) share no draws. */
    ctgen_rng_seed(&rng, mix64(mix64(noise->seed) ^ (uint64_t)k));
    draw(&rng, noise->std_q, noise->nq, n_q);
    draw(&rng, noise->std_dq, noise->nq, n_dq);
    draw(&rng, noise->std_tau, noise->nq, n_tau);
}

static void add(ctgen_real *out, const ctgen_real *a, const ctgen_real *b, int nq)
{
    int i;
    for (i = 0; i < nq; ++i) {
        out[i] = a[i] + b[i];
    }
}

int ctgen_noisy_log_row(void *ctx, const ctgen_log_row *row)
{
    const ctgen_noisy_log *log = (const ctgen_noisy_log *)ctx;
    ctgen_real n_q[CTGEN_MAX_NQ], n_dq[CTGEN_MAX_NQ], n_tau[CTGEN_MAX_NQ];
    ctgen_real q[CTGEN_MAX_NQ], dq[CTGEN_MAX_NQ], tau[CTGEN_MAX_NQ];
    ctgen_log_row noisy;
    if (log == NULL || row == NULL || log->noise == NULL || log->row_fn == NULL
        || row->nq != log->noise->nq) {
        return -1;
    }
    ctgen_noise_at(log->noise, row->step, n_q, n_dq, n_tau);
    add(q, row->q, n_q, row->nq);
    add(dq, row->dq, n_dq, row->nq);
    add(tau, row->tau, n_tau, row->nq);
    noisy.nq = row->nq;
    noisy.step = row->step;
    noisy.t = row->t;
    noisy.q = q;
    noisy.dq = dq;
    noisy.qr = row->qr;
    noisy.e = row->e;
    noisy.tau = tau;
    noisy.ref = row->ref;
    noisy.n_state = row->n_state;
    noisy.z = row->z;
    return log->row_fn(log->row_ctx, &noisy);
}

/* The sample whose measurement the controller holds at time t (see
 * ctgen_noisy_feedback): the quarter step absorbs rounding of t = k h. */
static long sample_index(const ctgen_noisy_feedback *fb, ctgen_real t)
{
    return (long)ctgen_floor(t / fb->step + CTGEN_R(0.25));
}

/* q + n_q and dq + n_dq at time t. */
static void measured(const ctgen_noisy_feedback *fb, ctgen_real t,
                     const ctgen_real *q, const ctgen_real *dq,
                     ctgen_real *q_m, ctgen_real *dq_m)
{
    ctgen_real n_q[CTGEN_MAX_NQ], n_dq[CTGEN_MAX_NQ];
    const int nq = fb->noise->nq;
    ctgen_noise_at(fb->noise, sample_index(fb, t), n_q, n_dq, NULL);
    add(q_m, q, n_q, nq);
    add(dq_m, dq, n_dq, nq);
}

static int noisy_torque(void *ctx, ctgen_real t, const ctgen_real *q,
                        const ctgen_real *dq, const ctgen_real *z,
                        const ctgen_reference *ref, ctgen_real *tau)
{
    const ctgen_noisy_feedback *fb = (const ctgen_noisy_feedback *)ctx;
    ctgen_real q_m[CTGEN_MAX_NQ], dq_m[CTGEN_MAX_NQ];
    measured(fb, t, q, dq, q_m, dq_m);
    return fb->inner->torque(fb->inner->ctx, t, q_m, dq_m, z, ref, tau);
}

/* The accelerations pass as they come: the noise model corrupts q and dq. */
static int noisy_state_deriv(void *ctx, ctgen_real t, const ctgen_real *q,
                             const ctgen_real *dq, const ctgen_real *ddq,
                             const ctgen_real *z, const ctgen_reference *ref,
                             ctgen_real *zdot)
{
    const ctgen_noisy_feedback *fb = (const ctgen_noisy_feedback *)ctx;
    ctgen_real q_m[CTGEN_MAX_NQ], dq_m[CTGEN_MAX_NQ];
    measured(fb, t, q, dq, q_m, dq_m);
    return fb->inner->state_deriv(fb->inner->ctx, t, q_m, dq_m, ddq, z, ref, zdot);
}

/* The state's set does not depend on the measurement: the inner law's own. */
static int noisy_project(void *ctx, ctgen_real *z)
{
    const ctgen_noisy_feedback *fb = (const ctgen_noisy_feedback *)ctx;
    return fb->inner->project(fb->inner->ctx, z);
}

ctgen_status ctgen_noisy_controller(ctgen_noisy_feedback *fb,
                                    const ctgen_controller *inner,
                                    const ctgen_noise *noise, ctgen_real step,
                                    ctgen_controller *out)
{
    if (fb == NULL || inner == NULL || noise == NULL || out == NULL
        || inner->torque == NULL || inner->nq != noise->nq
        || !ctgen_is_finite(step) || !(step > 0)) {
        return CTGEN_ERR_ARG;
    }
    fb->noise = noise;
    fb->inner = inner;
    fb->step = step;
    out->name = inner->name;
    out->nq = inner->nq;
    out->n_state = inner->n_state;
    out->torque = noisy_torque;
    out->state_deriv = inner->state_deriv != NULL ? noisy_state_deriv : NULL;
    out->state0 = inner->state0;
    out->project = inner->project != NULL ? noisy_project : NULL;
    out->uses_acceleration = inner->uses_acceleration;
    out->ctx = fb;
    return CTGEN_OK;
}
