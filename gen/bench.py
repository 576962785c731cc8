"""Benchmark stage: ns per call of every generated function, timed in a C loop (``ctgen bench``).

The timing loop is C (``runtime_c/bench_main.c``, -O3); Python only builds it, runs it and
formats the figures. For the textbook's planar arm the same run also times the book's
hand-written computed-torque law, so the two are compared side by side, as a ratio.
"""

from __future__ import annotations

import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

from gen import build, pipeline
from gen.errors import BuildError
from gen.spec import RobotSpec

#: -O3 as a user's release build would; no -march=native so figures compare across machines.
BENCH_CFLAGS = "-std=c99 -O3 -Wall -Wextra -Werror -pedantic"


@dataclass(frozen=True)
class BenchReport:
    robot: str
    calls: int
    ns_per_call: dict  # C function name -> ns
    instructions: dict  # C function name -> SX instruction count
    book_ns: float | None
    book_difference: float | None

    def table(self) -> str:
        rows = [f"{self.robot}: best of 5 runs of {self.calls} calls each, -O3",
                f"{'function':<24} {'ns/call':>10} {'SX instructions':>16}"]
        for name, ns in self.ns_per_call.items():
            rows.append(f"{name:<24} {ns:>10.1f} {self.instructions.get(name, 0):>16d}")
        if self.book_ns is not None:
            ct = self.ns_per_call[f"{self.robot}_ct_pd"]
            rows += [f"{'book_ct_planar2 (hand)':<24} {self.book_ns:>10.1f} {'-':>16}",
                     f"generated ct_pd time / hand-written book law time = {ct / self.book_ns:.2f} "
                     f"(same state; torques differ by {self.book_difference:.1e} N m)"]
        return "\n".join(rows)


def instruction_counts(header: str) -> dict:
    """SX instruction counts, as documented in the generated header."""
    return {name: int(count) for name, count in
            re.findall(r"^/\* (\w+): .*?; (\d+) SX instructions", header, re.MULTILINE | re.DOTALL)}


def is_book_planar2(spec: RobotSpec) -> bool:
    """True for the built-in textbook arm, the one the hand-written law is written for."""
    from gen import spec as spec_stage

    return spec.source.endswith("(built-in)") and spec.digest == spec_stage.load("planar2").digest


def run(spec: RobotSpec, calls: int = 200000, generated_dir: Path | None = None) -> BenchReport:
    """Build ``ctgen_bench`` for ``spec`` and time every function."""
    if generated_dir is None:
        generated_dir = pipeline.cached_generated_dir(spec, spec.source)
    book = is_book_planar2(spec)
    variables = {"CFLAGS": BENCH_CFLAGS, "BENCH_BOOK": "yes" if book else "no"}
    program = build.build_runtime_program(generated_dir, spec.name, "ctgen_bench", variables)
    done = subprocess.run([str(program), str(calls)], capture_output=True, text=True)
    if done.returncode != 0:
        raise BuildError(f"ctgen_bench exited {done.returncode}: {done.stderr.strip()}")
    figures = {}
    for line in done.stdout.strip().splitlines():
        name, value, _ = line.split(",")
        figures[name] = float(value)
    book_ns = figures.pop("book_ct_planar2", None)
    difference = figures.pop("book_vs_generated_max_abs_diff", None)
    header = (Path(generated_dir) / f"{spec.name}.h").read_text()
    return BenchReport(spec.name, calls, figures, instruction_counts(header), book_ns, difference)
