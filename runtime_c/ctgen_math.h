/*
 * ctgen_math.h -- private helpers for writing the runtime once for both
 * double and float builds (not part of the public API).
 */
#ifndef CTGEN_MATH_H
#define CTGEN_MATH_H

#include <float.h>
#include <math.h>

#include "ctgen_runtime.h"

/* sin/cos/fabs/floor in ctgen_real's precision, so a float build calls sinf
 * etc. and never converts through double. Chosen by the preprocessor from
 * the spelling of CTGEN_REAL (float or double): <tgmath.h> would do it too,
 * but newlib's does not compile under -std=c99 -pedantic (Cortex-M builds). */
#define CTGEN_REAL_IS_FLOAT_float 1
#define CTGEN_REAL_IS_FLOAT_(t) CTGEN_REAL_IS_FLOAT_##t
#define CTGEN_REAL_IS_FLOAT(t) CTGEN_REAL_IS_FLOAT_(t)
#if CTGEN_REAL_IS_FLOAT(CTGEN_REAL)
#define ctgen_sin sinf
#define ctgen_cos cosf
#define ctgen_fabs fabsf
#define ctgen_floor floorf
#define ctgen_sqrt sqrtf
#define ctgen_atan2 atan2f
#else
#define ctgen_sin sin
#define ctgen_cos cos
#define ctgen_fabs fabs
#define ctgen_floor floor
#define ctgen_sqrt sqrt
#define ctgen_atan2 atan2
#endif

/* A literal in the runtime's precision; avoids -Wconversion warnings when
 * ctgen_real is float. */
#define CTGEN_R(x) ((ctgen_real)(x))

#define CTGEN_PI CTGEN_R(3.14159265358979323846264338327950288)

/* +infinity in ctgen_real (C99's INFINITY is a float constant): the
 * bound of an unbounded entry. */
#define CTGEN_INFINITY ((ctgen_real)INFINITY)

/* Machine epsilon of ctgen_real. */
#define CTGEN_EPSILON \
    (sizeof(ctgen_real) == sizeof(float) ? CTGEN_R(FLT_EPSILON) : CTGEN_R(DBL_EPSILON))

/* isfinite is a type-generic C99 macro; wrapped to read as a predicate. */
#define ctgen_is_finite(x) (isfinite(x) != 0)

#endif /* CTGEN_MATH_H */
