/*
 * sample_file.h -- read a reference trajectory's samples from a CSV file
 * (ctgen_sim --trajectory csv --trajectory-file FILE). Host programs only: the table is
 * allocated on the heap, since its size is the file's; the runtime library
 * itself never allocates (ctgen_trajectory_init_samples takes the arrays).
 */
#ifndef CTGEN_SAMPLE_FILE_H
#define CTGEN_SAMPLE_FILE_H

#include "ctgen_runtime.h"

/* Most samples a file may hold (rows after the header). */
#define CTGEN_SAMPLE_FILE_MAX_ROWS 10000000L

/** Samples read from a file; free with ctgen_sample_table_free. */
typedef struct ctgen_sample_table {
    long n;
    long capacity;
    ctgen_real *t;
    ctgen_real *qr;   /* n x nq, row-major */
    ctgen_real *dqr;
    ctgen_real *ddqr;
} ctgen_sample_table;

/**
 * Read FILE ("-": standard input): a header row that is exactly
 * t,qr1..qrN,dqr1..dqrN,ddqr1..ddqrN for N = nq, then rows of 1 + 3 nq
 * finite numbers, t strictly increasing. On failure writes one line naming
 * the file, row and problem into message (size message_size).
 *
 * Returns 0 on success, -1 on failure (nothing left allocated).
 */
int ctgen_sample_table_read(const char *path, int nq, ctgen_sample_table *table,
                            char *message, size_t message_size);

/** The table as ctgen_samples (pointers into it). */
ctgen_samples ctgen_sample_table_view(const ctgen_sample_table *table);

/** Release the table (a zeroed or freed table is fine). */
void ctgen_sample_table_free(ctgen_sample_table *table);

#endif /* CTGEN_SAMPLE_FILE_H */
