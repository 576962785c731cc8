/*
 * ctgen_math.h -- private helpers for writing the runtime once for both
 * double and float builds (not part of the public API).
 */
#ifndef CTGEN_MATH_H
#define CTGEN_MATH_H

#include <float.h>
/* Type-generic sin/cos/fabs/floor, so a float build calls sinf etc. and
 * never converts through double. */
#include <tgmath.h>

#include "ctgen_runtime.h"

/* A literal in the runtime's precision; avoids -Wconversion warnings when
 * ctgen_real is float. */
#define CTGEN_R(x) ((ctgen_real)(x))

#define CTGEN_PI CTGEN_R(3.14159265358979323846264338327950288)

/* Machine epsilon of ctgen_real. */
#define CTGEN_EPSILON \
    (sizeof(ctgen_real) == sizeof(float) ? CTGEN_R(FLT_EPSILON) : CTGEN_R(DBL_EPSILON))

/* isfinite is a type-generic C99 macro; wrapped to read as a predicate. */
#define ctgen_is_finite(x) (isfinite(x) != 0)

#endif /* CTGEN_MATH_H */
