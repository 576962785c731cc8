/* csv.c -- CSV row writer for ctgen_simulate: header and round-trip rows. */
#include <string.h>

#include "ctgen_runtime.h"

/* Column groups in the order the design fixes: t, q, dq, qr, e, tau. */
static const char *const column_groups[] = {"q", "dq", "qr", "e", "tau"};
#define N_GROUPS (sizeof column_groups / sizeof column_groups[0])

/* Then, for task-space runs: pose x, reference xr, error ex (k = 1..6,
 * position then rotation vector). */
static const char *const task_groups[] = {"x", "xr", "ex"};
#define N_TASK_GROUPS (sizeof task_groups / sizeof task_groups[0])
#define N_TASK_COLUMNS 18

static int write_header_group(FILE *out, const char *group, int n)
{
    int i;
    for (i = 1; i <= n; ++i) {
        if (fprintf(out, ",%s%d", group, i) < 0) {
            return -1;
        }
    }
    return 0;
}

static int extra_valid(const ctgen_csv_columns *extra)
{
    int i;
    if (extra->count < 1 || extra->count > CTGEN_CSV_MAX_COLUMNS || extra->names == NULL
        || extra->values == NULL) {
        return 0;
    }
    for (i = 0; i < extra->count; ++i) {
        if (extra->names[i] == NULL || extra->names[i][0] == '\0' || strpbrk(extra->names[i], ",\"\r\n") != NULL) {
            return 0;
        }
    }
    return 1;
}

ctgen_status ctgen_csv_begin_columns(ctgen_csv_writer *writer, FILE *out, int nq,
                                     ctgen_task_columns_fn task, void *task_ctx,
                                     const ctgen_csv_columns *extra)
{
    size_t g;
    int i;
    if (writer == NULL || out == NULL || (extra != NULL && !extra_valid(extra))) {
        return CTGEN_ERR_ARG;
    }
    if (nq < 1 || nq > CTGEN_MAX_NQ) {
        return CTGEN_ERR_NQ;
    }
    writer->out = out;
    writer->nq = nq;
    writer->task = task;
    writer->task_ctx = task_ctx;
    writer->extra = extra;
    if (fputs("t", out) == EOF) {
        return CTGEN_ERR_LOG;
    }
    for (g = 0; g < N_GROUPS; ++g) {
        if (write_header_group(out, column_groups[g], nq) != 0) {
            return CTGEN_ERR_LOG;
        }
    }
    for (g = 0; task != NULL && g < N_TASK_GROUPS; ++g) {
        if (write_header_group(out, task_groups[g], 6) != 0) {
            return CTGEN_ERR_LOG;
        }
    }
    for (i = 0; extra != NULL && i < extra->count; ++i) {
        if (fprintf(out, ",%s", extra->names[i]) < 0) {
            return CTGEN_ERR_LOG;
        }
    }
    return fputc('\n', out) == EOF ? CTGEN_ERR_LOG : CTGEN_OK;
}

ctgen_status ctgen_csv_begin(ctgen_csv_writer *writer, FILE *out, int nq)
{
    return ctgen_csv_begin_columns(writer, out, nq, NULL, NULL, NULL);
}

ctgen_status ctgen_csv_begin_task(ctgen_csv_writer *writer, FILE *out, int nq,
                                  ctgen_task_columns_fn task, void *task_ctx)
{
    return task == NULL ? CTGEN_ERR_ARG : ctgen_csv_begin_columns(writer, out, nq, task, task_ctx, NULL);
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
        || write_values(out, row->tau, row->nq) != 0) {
        return -1;
    }
    if (writer->task != NULL) {
        ctgen_real task[N_TASK_COLUMNS];
        if (writer->task(writer->task_ctx, row, task) != 0
            || write_values(out, task, N_TASK_COLUMNS) != 0) {
            return -1;
        }
    }
    if (writer->extra != NULL) {
        ctgen_real extra[CTGEN_CSV_MAX_COLUMNS];
        if (writer->extra->values(writer->extra->ctx, row, extra) != 0
            || write_values(out, extra, writer->extra->count) != 0) {
            return -1;
        }
    }
    return fputc('\n', out) == EOF ? -1 : 0;
}
