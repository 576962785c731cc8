/*
 * sample_file.c -- the samples of a reference trajectory, read from a CSV
 * file into a heap table (see sample_file.h). ctgen simulate validates the
 * user's file in Python and hands ctgen_sim a normalised copy, but this
 * reader checks everything again: it is a command-line program of its own.
 */
#include <errno.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "ctgen_math.h"
#include "sample_file.h"

/* Longest row: 1 + 3 CTGEN_MAX_NQ numbers of up to 24 characters and commas. */
#define LINE_MAX_CHARS (32 * (1 + 3 * CTGEN_MAX_NQ) + 2)

typedef struct reader {
    const char *path;
    char *message;
    size_t message_size;
} reader;

static int fail(const reader *r, long row, const char *fmt, ...)
{
    va_list ap;
    int used = row > 0 ? snprintf(r->message, r->message_size, "%s: line %ld: ", r->path, row)
                       : snprintf(r->message, r->message_size, "%s: ", r->path);
    if (used >= 0 && (size_t)used < r->message_size) {
        va_start(ap, fmt);
        vsnprintf(r->message + used, r->message_size - (size_t)used, fmt, ap);
        va_end(ap);
    }
    return -1;
}

void ctgen_sample_table_free(ctgen_sample_table *table)
{
    if (table == NULL) {
        return;
    }
    free(table->t);
    free(table->qr);
    free(table->dqr);
    free(table->ddqr);
    table->t = table->qr = table->dqr = table->ddqr = NULL;
    table->n = table->capacity = 0;
}

static int grow(ctgen_sample_table *table, int nq)
{
    const long capacity = table->capacity > 0 ? 2 * table->capacity : 1024;
    const size_t rows = (size_t)capacity, width = (size_t)nq;
    ctgen_real *t = realloc(table->t, rows * sizeof *t);
    ctgen_real *qr, *dqr, *ddqr;
    if (t != NULL) {
        table->t = t;
    }
    qr = realloc(table->qr, rows * width * sizeof *qr);
    if (qr != NULL) {
        table->qr = qr;
    }
    dqr = realloc(table->dqr, rows * width * sizeof *dqr);
    if (dqr != NULL) {
        table->dqr = dqr;
    }
    ddqr = realloc(table->ddqr, rows * width * sizeof *ddqr);
    if (ddqr != NULL) {
        table->ddqr = ddqr;
    }
    if (t == NULL || qr == NULL || dqr == NULL || ddqr == NULL) {
        return -1;
    }
    table->capacity = capacity;
    return 0;
}

/* The header, without its line end, must name the columns in order. */
static int check_header(const reader *r, const char *line, int nq)
{
    static const char *const groups[] = {"qr", "dqr", "ddqr"};
    char expected[LINE_MAX_CHARS];
    size_t used = 1;
    int g, i;
    strcpy(expected, "t");
    for (g = 0; g < 3; ++g) {
        for (i = 1; i <= nq; ++i) {
            used += (size_t)sprintf(expected + used, ",%s%d", groups[g], i);
        }
    }
    if (strcmp(line, expected) != 0) {
        return fail(r, 0, "the header must be '%s' (%d joints)", expected, nq);
    }
    return 0;
}

/* Strip a trailing "\n" or "\r\n"; -1 when the line did not fit. */
static int chomp(char *line, int at_eof)
{
    size_t len = strlen(line);
    if (len > 0 && line[len - 1] == '\n') {
        line[--len] = '\0';
        if (len > 0 && line[len - 1] == '\r') {
            line[--len] = '\0';
        }
        return 0;
    }
    return at_eof ? 0 : -1;
}

/* One row: 1 + 3 nq finite numbers into slot n of the table. */
static int parse_row(const reader *r, long row, char *line, int nq, ctgen_sample_table *table)
{
    const long n = table->n;
    const int count = 1 + 3 * nq;
    char *s = line;
    int j;
    for (j = 0; j < count; ++j) {
        char *end;
        double v;
        errno = 0;
        v = strtod(s, &end);
        if (end == s || !isfinite(v) || !ctgen_is_finite((ctgen_real)v)) {
            return fail(r, row, "column %d is not a finite number", j + 1);
        }
        if (j == 0) {
            table->t[n] = (ctgen_real)v;
        } else {
            const int group = (j - 1) / nq, joint = (j - 1) % nq;
            ctgen_real *dest = group == 0 ? table->qr : group == 1 ? table->dqr : table->ddqr;
            dest[n * nq + joint] = (ctgen_real)v;
        }
        if (j + 1 < count && *end != ',') {
            return fail(r, row, "expected %d comma-separated numbers", count);
        }
        s = end + 1;
        if (j + 1 == count && *end != '\0') {
            return fail(r, row, "more than %d columns", count);
        }
    }
    if (n > 0 && !(table->t[n] > table->t[n - 1])) {
        return fail(r, row, "t = %.17g does not increase (previous row %.17g)", (double)table->t[n],
                    (double)table->t[n - 1]);
    }
    return 0;
}

static int read_rows(const reader *r, FILE *in, int nq, ctgen_sample_table *table)
{
    char line[LINE_MAX_CHARS];
    long row = 1;
    if (fgets(line, sizeof line, in) == NULL) {
        return fail(r, 0, "empty file (expected a header and samples)");
    }
    if (chomp(line, feof(in)) != 0) {
        return fail(r, 1, "longer than %d characters", LINE_MAX_CHARS - 2);
    }
    if (check_header(r, line, nq) != 0) {
        return -1;
    }
    while (fgets(line, sizeof line, in) != NULL) {
        ++row;
        if (chomp(line, feof(in)) != 0) {
            return fail(r, row, "longer than %d characters", LINE_MAX_CHARS - 2);
        }
        if (table->n >= CTGEN_SAMPLE_FILE_MAX_ROWS) {
            return fail(r, row, "more than %ld samples", CTGEN_SAMPLE_FILE_MAX_ROWS);
        }
        if (table->n == table->capacity && grow(table, nq) != 0) {
            return fail(r, row, "out of memory");
        }
        if (parse_row(r, row, line, nq, table) != 0) {
            return -1;
        }
        ++table->n;
    }
    if (ferror(in)) {
        return fail(r, 0, "read error: %s", strerror(errno));
    }
    return table->n > 0 ? 0 : fail(r, 0, "no samples after the header");
}

int ctgen_sample_table_read(const char *path, int nq, ctgen_sample_table *table,
                            char *message, size_t message_size)
{
    reader r;
    FILE *in;
    int rc;
    r.path = path;
    r.message = message;
    r.message_size = message_size;
    table->n = table->capacity = 0;
    table->t = table->qr = table->dqr = table->ddqr = NULL;
    if (nq < 1 || nq > CTGEN_MAX_NQ) {
        return fail(&r, 0, "bad joint count %d", nq);
    }
    in = strcmp(path, "-") == 0 ? stdin : fopen(path, "r");
    if (in == NULL) {
        return fail(&r, 0, "cannot read: %s", strerror(errno));
    }
    rc = read_rows(&r, in, nq, table);
    if (in != stdin) {
        fclose(in);
    }
    if (rc != 0) {
        ctgen_sample_table_free(table);
    }
    return rc;
}

ctgen_samples ctgen_sample_table_view(const ctgen_sample_table *table)
{
    ctgen_samples s;
    s.n = table->n;
    s.t = table->t;
    s.qr = table->qr;
    s.dqr = table->dqr;
    s.ddqr = table->ddqr;
    return s;
}
