"""-O2 against -O3 for the generated C: compile time per function and ns per call.

    python docs/examples/optimisation_levels.py SPEC [--tip LINK]

Compiles every generated function of SPEC one at a time at each level (strict flags, the
build cache's -fPIC, gcc by default or $CC), then builds ``ctgen_bench`` at each level
(the same runtime_c/bench_main.c) and runs the two alternately three times, keeping each
function's best. Prints one row per function: seconds to compile and ns per call at -O2
and at -O3, largest source first. docs/benchmarks.md quotes its figures for the Panda.
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
import time
from pathlib import Path

import ctgen.spec
from ctgen.build import host
from ctgen.build.cache import cached_generation
from ctgen.spec.types import ChainSelection

LEVELS = ("-O2", "-O3")
RUNS = 3
CALLS = "200000"


def compile_seconds(folder: Path, robot: str, quantity: str, level: str, out: Path) -> float:
    start = time.perf_counter()
    host.run_tool([host.compiler(), *host.STRICT_FLAGS, level, "-fPIC", "-c", str(folder / f"{robot}_{quantity}.c"),
                    "-o", str(out / f"{quantity}{level}.o")])
    return time.perf_counter() - start


def best_ns(programs: dict) -> dict:
    best = {level: {} for level in programs}
    for _ in range(RUNS):
        for level, program in programs.items():
            out = subprocess.run([str(program), CALLS], capture_output=True, text=True, check=True).stdout
            for kind, value, _ in (line.split(",") for line in out.splitlines()):
                if kind != "state":
                    best[level][kind] = min(best[level].get(kind, float("inf")), float(value))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("spec")
    parser.add_argument("--tip")
    args = parser.parse_args()
    robot = ctgen.spec.load(args.spec, selection=ChainSelection(tip=args.tip))
    folder, code = cached_generation(robot)
    order = sorted(code.quantities, key=lambda q: -(folder / f"{robot.name}_{q}.c").stat().st_size)
    with tempfile.TemporaryDirectory() as tmp:
        seconds = {(q, level): compile_seconds(folder, robot.name, q, level, Path(tmp)) for q in order for level in LEVELS}
    cflags = {level: " ".join((host.STRICT_FLAGS[0], level, *host.STRICT_FLAGS[1:])) for level in LEVELS}
    programs = {level: host.build_runtime_program(folder, robot.name, "ctgen_bench",
                                                   {"CFLAGS": cflags[level], "BENCH_REGRESSOR": "yes"})
                for level in LEVELS}
    ns = best_ns(programs)
    print(f"{robot.name}: compile seconds (one at a time) and ns per call (best of {RUNS} alternating runs)")
    print(f"{'function':<18} {'C bytes':>9} {'s -O2':>7} {'s -O3':>7} {'ns -O2':>9} {'ns -O3':>9} {'O3/O2':>6}")
    for q in order:
        name = f"{robot.name}_{q}"
        a, b = ns["-O2"].get(name), ns["-O3"].get(name)
        ratio = f"{b / a:>6.2f}" if a and b else f"{'-':>6}"
        timed = f"{a:>9.1f} {b:>9.1f}" if a and b else f"{'-':>9} {'-':>9}"
        print(f"{q:<18} {(folder / f'{name}.c').stat().st_size:>9} {seconds[q, '-O2']:>7.2f} "
              f"{seconds[q, '-O3']:>7.2f} {timed} {ratio}")
    total = {level: sum(seconds[q, level] for q in order) for level in LEVELS}
    print(f"{'all':<18} {'':>9} {total['-O2']:>7.2f} {total['-O3']:>7.2f}")


if __name__ == "__main__":
    main()
