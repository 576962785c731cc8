"""What the sines and cosines of a generated function cost, at ``ctgen bench``'s state.

    python docs/examples/trig_cost.py [N]

Compiles one small C file with bench's flags (gcc by default or $CC) and times, best of
30 rounds of 200000 calls each, at the angles ctgen_bench uses (q_i = 0.3 i - 0.7,
i = 1..N, N = 6 by default):

- ``cos`` of each angle, and ``sin`` and ``cos`` of each angle (which gcc makes one
  sincos call): their ratio is ctgen.dynamics.lower.SINCOS_COST, by which Lagrange's
  sin and cos of angle sums are expanded or kept;
- sin and cos of angles 2..N alone: the time below which no M(q) of an arm whose first
  axis is vertical can go, whatever its arithmetic (ctgen's and Pinocchio's alike), since
  M depends on every other angle. ``ctgen bench SPEC --pinocchio-casadi`` times the same
  floor inside its own timing program, beside Pinocchio's M (docs/benchmarks.md).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

from ctgen.bench.timing import BENCH_CFLAGS
from ctgen.build import host

SOURCE = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <time.h>
#define N @N@
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec * 1e9 + t.tv_nsec; }
/* each in its own function, not inlined, the angles read from memory as a generated function reads them */
__attribute__((noinline)) double cosines(const double *q) { double s = 0; int k; for (k = 0; k < N; ++k) s += cos(q[k]); return s; }
__attribute__((noinline)) double sines_and_cosines(const double *q) { double s = 0; int k; for (k = 0; k < N; ++k) s += sin(q[k]) * cos(q[k]); return s; }
__attribute__((noinline)) double all_but_first(const double *q) { double s = 0; int k; for (k = 1; k < N; ++k) s += sin(q[k]) * cos(q[k]); return s; }
typedef double (*timed)(const double *);
static double best_ns(timed f, const double *q) {
    volatile double sink = 0; double best = 1e300; int r; long i;
    for (r = 0; r < 30; ++r) {
        double start = now(), elapsed;
        for (i = 0; i < 200000; ++i) sink += f(q);
        elapsed = (now() - start) / 200000.0;
        best = elapsed < best ? elapsed : best;
    }
    (void)sink;
    return best;
}
int main(void) {
    double q[N]; int i;
    for (i = 0; i < N; ++i) q[i] = 0.3 * (i + 1) - 0.7;
    double c = best_ns(cosines, q), sc = best_ns(sines_and_cosines, q), floor = best_ns(all_but_first, q);
    printf("%d angles q_i = 0.3 i - 0.7: cos of each %.1f ns, sin and cos of each %.1f ns, ratio %.2f\n", N, c, sc, sc / c);
    printf("sin and cos of angles 2..%d (the floor of an M(q) with a vertical first axis): %.1f ns\n", N, floor);
    return 0;
}
"""


def main() -> int:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 6
    with tempfile.TemporaryDirectory() as tmp:
        source, program = Path(tmp) / "trig_cost.c", Path(tmp) / "trig_cost"
        source.write_text(SOURCE.replace("@N@", str(n)))
        host.run_tool([host.compiler(), *BENCH_CFLAGS.split(), str(source), "-o", str(program), "-lm"])
        subprocess.run([str(program)], check=True, env=dict(os.environ))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
