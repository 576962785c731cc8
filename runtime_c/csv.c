/* csv.c -- CSV row writer for ctgen_simulate: header and round-trip rows. */
#include "ctgen_runtime.h"

/* Column groups in the order the design fixes: t, q, dq, qr, e, tau. */
static const char *const column_groups[] = {"q", "dq", "qr", "e", "tau"};
#define N_GROUPS (sizeof column_groups / sizeof column_groups[0])

ctgen_status ctgen_csv_begin(ctgen_csv_writer *writer, FILE *out, int nq)
{
    size_t g;
    int i;
    if (writer == NULL || out == NULL) {
        return CTGEN_ERR_ARG;
    }
    if (nq < 1 || nq > CTGEN_MAX_NQ) {
        return CTGEN_ERR_NQ;
    }
    writer->out = out;
    writer->nq = nq;
    if (fputs("t", out) == EOF) {
        return CTGEN_ERR_LOG;
    }
    for (g = 0; g < N_GROUPS; ++g) {
        for (i = 1; i <= nq; ++i) {
            if (fprintf(out, ",%s%d", column_groups[g], i) < 0) {
                return CTGEN_ERR_LOG;
            }
        }
    }
    return fputc('\n', out) == EOF ? CTGEN_ERR_LOG : CTGEN_OK;
}

/* "%.17g" reads back to the same double; fixed-point would lose small
 * errors such as 1e-9 rad entirely. */
static int write_values(FILE *out, const ctgen_real *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (fprintf(out, ",%.17g", (double)v[i]) < 0) {
            return -1;
        }
    }
    return 0;
}

int ctgen_csv_write_row(void *ctx, const ctgen_log_row *row)
{
    const ctgen_csv_writer *writer = (const ctgen_csv_writer *)ctx;
    FILE *out;
    if (writer == NULL || row == NULL || row->nq != writer->nq) {
        return -1;
    }
    out = writer->out;
    if (fprintf(out, "%.17g", (double)row->t) < 0
        || write_values(out, row->q, row->nq) != 0
        || write_values(out, row->dq, row->nq) != 0
        || write_values(out, row->qr, row->nq) != 0
        || write_values(out, row->e, row->nq) != 0
        || write_values(out, row->tau, row->nq) != 0
        || fputc('\n', out) == EOF) {
        return -1;
    }
    return 0;
}
