"""Stage 7, build (targets): compile the generated C and the runtime for a named target
(``ctgen build SPEC --target NAME``), run it where a runner exists, report sizes.

Targets: the host (``cc``, ``gcc``, ``clang``), ``aarch64-linux-gnu`` (statically linked,
run under ``qemu-aarch64``) and ``cortex-m4f`` (``arm-none-eabi-gcc``, a static library of
the generated functions, the controller table and the trajectories, with its
text/data/bss sizes and a check that it calls nothing beyond libm and the compiler's
own runtime). Every build uses the strict flags and ``REAL=double`` or ``float``.
"""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gen import build, pipeline
from gen.errors import BuildError, UsageError
from gen.spec import RobotSpec
from gen.validate import relative_error

#: Warning flags of every target build (DESIGN.md plus -Wconversion, which the generated
#: code and the runtime keep in double and in float).
TARGET_WARNINGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion")
#: The floating-point unit of a Cortex-M4F: single precision in hardware, hard-float ABI;
#: -ffreestanding because there is no hosted C library (it also stops GCC turning copy
#: and zeroing loops into memcpy/memset calls, which the firmware library must not make).
CORTEX_M4F_FLAGS = ("-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-ffreestanding")
#: Two IEEE-754 double builds of the same C (no FMA contraction under -std=c99, the same
#: libm algorithms) may differ in the last bits of a libm result; over a stable 5 s closed
#: loop such differences stay near 1e-16, so 1e-12 relative to each column's size is a
#: bound with four orders of margin that any real miscompilation would exceed.
CROSS_RUN_RTOL = 1e-12
#: Samples of the float-versus-double comparison of every generated function.
PRECISION_SAMPLES = 200
PRECISIONS = ("double", "float")


@dataclass(frozen=True)
class Target:
    """A toolchain and what can be done with its output.

    Attributes
    ----------
    name : str
    cc, ar : str
        Compiler and archiver commands.
    cflags, ldflags : tuple of str
        Target flags added to TARGET_WARNINGS, and link flags.
    runner : tuple of str
        Command prefix that runs a target program on this machine; empty for the host,
        None when programs cannot run here (firmware).
    size_tool : str
        The binutils ``size`` of the toolchain.
    packages : str
        Debian packages that provide the toolchain, for the error message.
    """

    name: str
    cc: str
    ar: str
    cflags: tuple
    ldflags: tuple
    runner: tuple | None
    size_tool: str
    packages: str

    @property
    def hosted(self) -> bool:
        """Programs (ctgen_sim, ctgen_call) can be built: there is a C library with stdio."""
        return self.runner is not None


TARGETS = {
    "host": Target("host", build.compiler(), "ar", (), (), (), "size", "gcc"),
    "host-gcc": Target("host-gcc", "gcc", "ar", (), (), (), "size", "gcc"),
    "host-clang": Target("host-clang", "clang", "ar", (), (), (), "size", "clang"),
    "aarch64-linux-gnu": Target("aarch64-linux-gnu", "aarch64-linux-gnu-gcc", "aarch64-linux-gnu-ar", (),
                                ("-static",), ("qemu-aarch64",), "aarch64-linux-gnu-size",
                                "gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user"),
    "cortex-m4f": Target("cortex-m4f", "arm-none-eabi-gcc", "arm-none-eabi-ar", CORTEX_M4F_FLAGS, (), None,
                         "arm-none-eabi-size", "gcc-arm-none-eabi libnewlib-arm-none-eabi"),
}


def require_tools(target: Target, run: bool) -> None:
    """BuildError naming the Debian packages when a tool of ``target`` is missing."""
    tools = [target.cc, target.ar, "make"] + (list(target.runner or ())[:1] if run else [])
    missing = [t for t in tools if shutil.which(t) is None]
    if missing:
        raise BuildError(f"target {target.name}: {', '.join(missing)} not found "
                         f"(Debian: apt-get install {target.packages})")


@dataclass(frozen=True)
class TargetBuild:
    """What one ``make`` for one target and precision produced."""

    target: Target
    real: str
    folder: Path
    robot: str

    @property
    def firmware_library(self) -> Path:
        return self.folder / f"libctgen_{self.robot}_firmware.a"

    @property
    def simulator(self) -> Path:
        return self.folder / "ctgen_sim"

    @property
    def caller(self) -> Path:
        return self.folder / "ctgen_call"


def make_target(target: Target, real: str, generated_dir: Path, robot: str, folder: Path) -> TargetBuild:
    """Build the firmware library (every target) and ctgen_sim, ctgen_call (hosted ones)."""
    folder = Path(folder).resolve()
    goals = ["firmware"] + (["sim", "call"] if target.hosted else [])
    run_make(target, real, generated_dir, robot, folder, goals)
    return TargetBuild(target, real, folder, robot)


def run_make(target: Target, real: str, generated_dir: Path, robot: str, folder: Path, goals: list) -> None:
    cflags = " ".join((*TARGET_WARNINGS, *target.cflags))
    build.run_tool(["make", "--no-print-directory", "-C", str(build.runtime_dir()), f"ROBOT={robot}",
                    f"GEN_DIR={Path(generated_dir).resolve()}", f"BUILD_DIR={folder}", f"CC={target.cc}",
                    f"AR={target.ar}", f"CFLAGS={cflags}", f"LDFLAGS={' '.join(target.ldflags)}",
                    f"REAL={real}", *goals])


def run_program(built: TargetBuild, program: Path, arguments: list) -> str:
    """Run a program of ``built`` (under its runner) and return its standard output."""
    command = [*built.target.runner, str(program), *arguments]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise BuildError(f"{' '.join(command)} exited {done.returncode}: {done.stderr.strip()}")
    return done.stdout


# -- what the reports print -------------------------------------------------------------


@dataclass(frozen=True)
class Sizes:
    """Section sizes in bytes: code and constants (text), initialised data, zeroed data."""

    text: int
    data: int
    bss: int


def library_sizes(target: Target, library: Path) -> dict:
    """Sizes per object of a static library and their total (key ``"total"``)."""
    out = build.run_tool([target.size_tool, "-t", str(library)])
    sizes = {}
    for line in out.splitlines()[1:]:
        fields = line.split()
        text, data, bss = (int(v) for v in fields[:3])
        # "text data bss dec hex NAME (ex LIBRARY)", the last row "(TOTALS)"
        name = "total" if fields[5] == "(TOTALS)" else fields[5]
        sizes[name] = Sizes(text, data, bss)
    return sizes


def _defined_symbols(target: Target, archive: str) -> set:
    out = build.run_tool([target.cc.replace("gcc", "nm"), "--defined-only", "-g", archive])
    return {line.split()[-1] for line in out.splitlines() if len(line.split()) == 3}


def external_calls(target: Target, library: Path) -> dict:
    """Undefined symbols of ``library`` by where the toolchain defines them.

    Returns
    -------
    dict with keys ``libm``, ``compiler runtime`` (libgcc: soft-float and helpers) and
    ``other`` (anything else, e.g. libc's memcpy), each a sorted list of names. The
    toolchain's own libm.a and libgcc.a for these flags are asked, not a list of names.
    """
    flags = [*target.cflags]
    nm = target.cc.replace("gcc", "nm")
    out = build.run_tool([nm, "-u", str(library)])
    undefined = {line.split()[-1] for line in out.splitlines() if line.strip().startswith("U ")}
    undefined -= _defined_symbols(target, str(library))
    libm = build.run_tool([target.cc, *flags, "-print-file-name=libm.a"]).strip()
    libgcc = build.run_tool([target.cc, *flags, "-print-libgcc-file-name"]).strip()
    in_libm, in_libgcc = _defined_symbols(target, libm), _defined_symbols(target, libgcc)
    return {
        "libm": sorted(s for s in undefined if s in in_libm),
        "compiler runtime": sorted(s for s in undefined - in_libm if s in in_libgcc),
        "other": sorted(s for s in undefined if s not in in_libm and s not in in_libgcc),
    }


def parse_call_output(text: str) -> dict:
    """ctgen_call's lines into {(function, port): array of shape (samples, size)}."""
    rows: dict = {}
    for line in text.splitlines():
        name, _sample, port, *values = line.split(",")
        rows.setdefault((name, int(port)), []).append([float(v) for v in values])
    return {key: np.array(value) for key, value in rows.items()}


def precision_errors(double_output: str, float_output: str) -> dict:
    """Worst relative error of the float build per function and output port:
    max over samples of max|y_float - y_double| / max(max|y_double|, SCALE_FLOOR)."""
    reference, single = parse_call_output(double_output), parse_call_output(float_output)
    if reference.keys() != single.keys():
        raise BuildError("the float and double builds evaluated different functions")
    return {key: max(relative_error(f, d) for f, d in zip(single[key], reference[key]))
            for key in reference}


def column_relative_difference(csv_a: str, csv_b: str) -> tuple[float, int]:
    """max |a - b| / max|b| per column, worst over columns; and the number of values."""
    from gen.simulate import parse_csv

    a, b = parse_csv(csv_a), parse_csv(csv_b)
    if a.columns != b.columns or a.data.shape != b.data.shape:
        raise BuildError("the two runs logged different tables")
    scale = np.maximum(np.abs(b.data).max(axis=0), np.finfo(float).tiny)
    return float((np.abs(a.data - b.data).max(axis=0) / scale).max()), int(a.data.size)


# -- ctgen build --------------------------------------------------------------------------


def _sizes_lines(built: TargetBuild) -> list[str]:
    sizes = library_sizes(built.target, built.firmware_library)
    lines = [f"{built.firmware_library.name} ({built.real}): text, data, bss in bytes",
             f"  {'object':<22} {'text':>7} {'data':>6} {'bss':>6}"]
    for name, s in sizes.items():
        lines.append(f"  {name:<22} {s.text:>7} {s.data:>6} {s.bss:>6}")
    if built.target.hosted:
        return lines  # a hosted C library provides memset and friends; nothing to check
    calls = external_calls(built.target, built.firmware_library)
    for kind in ("libm", "compiler runtime", "other"):
        lines.append(f"  calls into {kind}: {' '.join(calls[kind]) or '(none)'}")
    if calls["other"]:
        raise BuildError(f"{built.firmware_library.name} calls {' '.join(calls['other'])}, "
                         "which is neither libm nor the compiler runtime")
    return lines


def _run_lines(built: TargetBuild, reference: TargetBuild, csv_dir: Path) -> list[str]:
    """Example 3.4-1 on the target and on the host reference build, CSVs compared."""
    arguments = ["--controller", "ct_pd"]
    target_csv, host_csv = csv_dir / f"{built.target.name}.csv", csv_dir / "host.csv"
    run_program(built, built.simulator, [*arguments, "--csv", str(target_csv)])
    if reference is not built:
        run_program(reference, reference.simulator, [*arguments, "--csv", str(host_csv)])
    where = f"under {' '.join(built.target.runner)}" if built.target.runner else "natively"
    lines = [f"ran Example 3.4-1 ({built.real}) {where}: wrote {target_csv}"]
    if reference is built:
        return lines
    worst, count = column_relative_difference(target_csv.read_text(), host_csv.read_text())
    verdict = "ok" if worst <= CROSS_RUN_RTOL else "FAILED"
    return lines + [f"{built.target.name} vs host CSV: worst relative difference {worst:.3e} over {count} "
                    f"values (tolerance {CROSS_RUN_RTOL:g}) {verdict}"]


def precision_report(double_build: TargetBuild, float_build: TargetBuild, samples: int) -> list[str]:
    errors = precision_errors(run_program(double_build, double_build.caller, [str(samples)]),
                              run_program(float_build, float_build.caller, [str(samples)]))
    lines = [f"float vs double, {samples} seeded random inputs, worst relative error:"]
    lines += [f"  {name + ('' if port == 0 else f' (output {port})'):<28} {err:.3e}"
              for (name, port), err in errors.items()]
    return lines


def build_command(args) -> int:
    """``ctgen build SPEC --target NAME [--real double|float|both] [-o DIR] [--run]``."""
    from gen import spec as spec_stage

    target = TARGETS[args.target]
    if args.run_on_target and not target.hosted:
        raise UsageError(f"--run: target {target.name} has no runner here (it is firmware); "
                         "use --target host or aarch64-linux-gnu")
    spec = spec_stage.load(args.spec, args.name)
    require_tools(target, args.run_on_target)
    out = Path(args.output) if args.output else Path("build") / spec.name / target.name
    reals = PRECISIONS if args.real == "both" else (args.real,)
    lines = build_target(spec, args.spec, target, reals, out, args.run_on_target)
    print("\n".join(lines))
    return 1 if any(line.endswith("FAILED") for line in lines) else 0


def build_target(spec: RobotSpec, reference: str, target: Target, reals: tuple, out: Path, run: bool) -> list[str]:
    """Generate ``spec`` into ``out/<robot>``, build every precision in ``reals`` into
    ``out/<real>``; sizes for every build; with ``run``, the target against the host;
    for float on a hosted target, the float-versus-double error of every function."""
    sources = pipeline.generated_sources(spec, reference)
    generated = out / spec.name
    sources.write(generated)
    lines = [f"wrote {generated} ({', '.join(sorted(sources.files))})"]
    for real in reals:
        built = make_target(target, real, generated, spec.name, out / real)
        lines.append(f"built {target.name} ({real}) with {target.cc}: " + ", ".join(
            str(p) for p in (built.firmware_library, built.simulator, built.caller) if p.exists()))
        lines += _sizes_lines(built)
        if run:
            host = built if target.name == "host" else make_target(
                TARGETS["host"], real, generated, spec.name, out / f"host-reference-{real}")
            lines += _run_lines(built, host, out / real)
        if real == "float" and target.hosted:
            double = make_target(target, "double", generated, spec.name, out / "double")
            lines += precision_report(double, built, PRECISION_SAMPLES)
    return lines
