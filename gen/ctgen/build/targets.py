"""Build, targets: compile the generated C and the runtime for a named target
(``ctgen build SPEC --target NAME``), run it where a runner exists, report sizes.

Targets: the host (``cc``, ``gcc``, ``clang``), ``aarch64-linux-gnu`` (statically linked,
run under ``qemu-aarch64``) and ``cortex-m4f`` (``arm-none-eabi-gcc``: a freestanding static
library of the generated functions, the controller table, the controller step and the
trajectories, with its text/data/bss sizes and a check that it calls nothing beyond libm
and the compiler's own runtime; and the simulator linked with newlib's semihosting
library, run on QEMU's mps2-an386 Cortex-M4 board). Every build uses the strict flags and
``REAL=double`` or ``float``.

``--run`` compares the target's Example 3.4-1 and ctgen_call with a host build of the same
precision. Lambda and osc, through (J_t M^-1 J_t^T + lambda^2 I)^-1, are judged on the
scale of that matrix's condition at each input (reproduced on the host, in double); inputs
above TASK_CONDITION_MAX are set aside as near-singular and counted (docs/c-api.md, Targets).
"""

from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ctgen.build import host
from ctgen.codegen.pipeline import generate
from ctgen.common import progress
from ctgen.common.errors import BuildError
from ctgen.common.files import write_text
from ctgen.common.run_log import parse_csv
from ctgen.common.verification import relative_error
from ctgen.spec.types import RobotSpec

#: Warning flags of every target build (docs/contracts.md, "Files and compilers", plus
#: -Wconversion, which the generated code and the runtime keep in double and in float).
TARGET_WARNINGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion")
#: The floating-point unit of a Cortex-M4F: single precision in hardware, hard-float ABI;
#: -ffreestanding because there is no hosted C library (it also stops GCC turning copy
#: and zeroing loops into memcpy/memset calls, which the firmware library must not make).
CORTEX_M4F_FLAGS = ("-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-ffreestanding")
#: Two IEEE-754 builds of the same C (no FMA contraction under -std=c99) differ only where
#: their libm results do (newlib's sin is not glibc's): an ulp here and there, which the
#: stable closed loop does not amplify. Relative to the size of each quantity over all
#: joints (column_relative_difference), measured on Example 3.4-1: 0 for aarch64/glibc in
#: both precisions; for the Cortex-M4F/newlib 6.2e-16 in double and 4.0e-7 in float. 1e-12 in double and 1e-4 in
#: float (eps 6e-8: about 1700 ulps) leave wide margins that a miscompiled or wrongly
#: typed build would not stay within.
CROSS_RUN_RTOL = {"double": 1e-12, "float": 1e-4}
#: Samples of the float-versus-double comparison of every generated function.
PRECISION_SAMPLES = 200
PRECISIONS = ("double", "float")
#: The seed ctgen_call is run with (its own default): :func:`call_inputs` draws the same inputs.
CALL_SEED = 1
#: Lambda = (J_t M^-1 J_t^T)^-1 and the laws through it invert the task-space mobility
#: A = J_t M^-1 J_t^T: their rounding grows with its condition (:func:`task_condition`),
#: without bound at a singularity of J_t, where Lambda is not defined. States where it
#: exceeds this are set aside as near-singular, by ``ctgen validate`` (in double, where the
#: rest is held to 1e-16 x 1e6 amplified rounding) and by ``ctgen build --run`` (in either
#: precision): one threshold.
TASK_CONDITION_MAX = 1e6
#: Unit of rounding of each precision (the spacing of numbers at 1).
MACHINE_EPSILON = {"double": float(np.finfo(np.float64).eps), "float": float(np.finfo(np.float32).eps)}
#: Two builds of an inversion of A whose A differ by ``delta`` (relative) differ by up to
#: about cond delta in the result (first order): a few units of rounding in A, from a libm
#: result that differs by an ulp (the Cortex-M4F's newlib against glibc) or from float
#: against double. Measured on the UR3 in float (200 inputs, cond 33 to 4.2e4): 0.33 eps
#: cond at most where cond exceeds 1e3, target against host and float against double alike,
#: and at most 0.08 of what 4 allows (allowed_difference). 4 keeps that below 0.5 up to
#: TASK_CONDITION_MAX in float, so a difference of the size of Lambda itself still fails at
#: every input compared.
CONDITION_ULPS = 4
#: Generated functions whose output goes through (J_t M^-1 J_t^T + lambda^2 I)^-1: the name
#: of their damping input (None: undamped) and the matrix as printed (docs/kinematics.md).
#: ct_task inverts the kinematic J_t J_t^T + lambda^2 I instead, without M, and its
#: differences stay at the plain tolerance's level (2.4e-6 on the UR3 in float).
TASK_INERTIA_QUANTITIES = {"Lambda": (None, "J_t M^-1 J_t^T"), "osc": ("damping", "J_t M^-1 J_t^T + lambda^2 I")}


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
        Command prefix that runs a target program on this machine; empty for the host.
    size_tool : str
        The binutils ``size`` of the toolchain.
    packages : str
        Debian packages that provide the toolchain (and runner), for the error message.
    startup : str
        Start-up file of ``runtime_c`` linked first into the programs, or "".
    semihosting : bool
        The programs are bare-metal images: ``runner`` is a QEMU system emulator that
        loads them with ``-kernel`` and passes argv and stdio by semihosting. The
        firmware library is then freestanding and checked for libc calls.
    """

    name: str
    cc: str
    ar: str
    cflags: tuple
    ldflags: tuple
    runner: tuple
    size_tool: str
    packages: str
    startup: str = ""
    semihosting: bool = False

    def binutil(self, tool: str) -> str:
        """The toolchain's binutils program ``tool`` (``nm``): ``size_tool``'s prefix and
        ``tool``, so ``arm-none-eabi-nm`` beside ``arm-none-eabi-size`` and plain ``nm`` for
        the host's ``cc``, ``gcc`` and ``clang`` alike (the compiler's name says nothing)."""
        return self.size_tool[: -len("size")] + tool

    def command(self, program: Path, arguments: list) -> list:
        """The command line that runs ``program arguments`` for this target here."""
        if not self.semihosting:
            return [*self.runner, str(program), *arguments]
        # QEMU's option syntax: commas inside a value are written twice.
        argv = ",".join(f"arg={a.replace(',', ',,')}" for a in [program.name, *arguments])
        return [*self.runner, "-semihosting-config", f"enable=on,target=native,{argv}", "-kernel", str(program)]


TARGETS = {
    "host": Target("host", host.compiler(), "ar", (), (), (), "size", "gcc"),
    "host-gcc": Target("host-gcc", "gcc", "ar", (), (), (), "size", "gcc"),
    "host-clang": Target("host-clang", "clang", "ar", (), (), (), "size", "clang"),
    "aarch64-linux-gnu": Target("aarch64-linux-gnu", "aarch64-linux-gnu-gcc", "aarch64-linux-gnu-ar", (),
                                ("-static",), ("qemu-aarch64",), "aarch64-linux-gnu-size",
                                "gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user"),
    "cortex-m4f": Target("cortex-m4f", "arm-none-eabi-gcc", "arm-none-eabi-ar", CORTEX_M4F_FLAGS,
                         ("--specs=rdimon.specs", "-Wl,--section-start=.vectors=0x0"),
                         ("qemu-system-arm", "-M", "mps2-an386", "-nographic", "-monitor", "none",
                          "-serial", "none"),
                         "arm-none-eabi-size", "gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm",
                         startup="startup_mps2_an386.c", semihosting=True),
}


def require_tools(target: Target, run: bool) -> None:
    """BuildError naming the Debian packages when a tool of ``target`` is missing."""
    tools = [target.cc, target.ar, "make"] + (list(target.runner)[:1] if run else [])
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
    """Build the firmware library, ctgen_sim and ctgen_call for ``target`` in ``real``."""
    folder = Path(folder).resolve()
    cflags = " ".join((*TARGET_WARNINGS, *target.cflags))
    startup = [f"STARTUP={host.runtime_dir() / target.startup}"] if target.startup else []
    host.run_tool(["make", "--no-print-directory", f"-j{os.cpu_count() or 1}", "-C", str(host.runtime_dir()),
                    f"ROBOT={robot}",
                    f"GEN_DIR={Path(generated_dir).resolve()}", f"BUILD_DIR={folder}", f"CC={target.cc}",
                    f"AR={target.ar}", f"CFLAGS={cflags}", f"LDFLAGS={' '.join(target.ldflags)}",
                    f"REAL={real}", *startup, "firmware", "sim", "call"])
    return TargetBuild(target, real, folder, robot)


def run_program(built: TargetBuild, program: Path, arguments: list) -> str:
    """Run a program of ``built`` (under its runner) and return its standard output."""
    command = built.target.command(program, arguments)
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
    out = host.run_tool([target.size_tool, "-t", str(library)])
    sizes = {}
    for line in out.splitlines()[1:]:
        fields = line.split()
        text, data, bss = (int(v) for v in fields[:3])
        # "text data bss dec hex NAME (ex LIBRARY)", the last row "(TOTALS)"
        name = "total" if fields[5] == "(TOTALS)" else fields[5]
        sizes[name] = Sizes(text, data, bss)
    return sizes


def _defined_symbols(target: Target, archive: str) -> set:
    out = host.run_tool([target.binutil("nm"), "--defined-only", "-g", archive])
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
    out = host.run_tool([target.binutil("nm"), "-u", str(library)])
    undefined = {line.split()[-1] for line in out.splitlines() if line.strip().startswith("U ")}
    undefined -= _defined_symbols(target, str(library))
    libm = host.run_tool([target.cc, *flags, "-print-file-name=libm.a"]).strip()
    libgcc = host.run_tool([target.cc, *flags, "-print-libgcc-file-name"]).strip()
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


def sample_differences(reference_output: str, other_output: str) -> dict:
    """Relative difference of two ctgen_call runs per function, output port and sample:
    {(function, port): array over samples of max|y_other - y_reference| /
    max(max|y_reference|, SCALE_FLOOR)}."""
    reference, other = parse_call_output(reference_output), parse_call_output(other_output)
    if reference.keys() != other.keys() or any(reference[k].shape != other[k].shape for k in reference):
        raise BuildError("the two builds evaluated different functions")
    return {key: np.array([relative_error(o, r) for o, r in zip(other[key], reference[key])])
            for key in reference}


def call_differences(reference_output: str, other_output: str) -> dict:
    """Worst relative difference of two ctgen_call runs (float against double, or a target
    against the host) per function and output port: the maximum over samples of
    :func:`sample_differences`, every sample counted (the float-versus-double report)."""
    return {key: float(d.max()) for key, d in sample_differences(reference_output, other_output).items()}


# -- ctgen_call's inputs and the conditioning of the task-space quantities -------------------


def _xorshift64(state: int) -> int:
    """runtime_c/call_main.c's next_random: the same sequence on every target."""
    state ^= (state << 13) & 0xFFFFFFFFFFFFFFFF
    state ^= state >> 7
    return state ^ ((state << 17) & 0xFFFFFFFFFFFFFFFF)


_MASK = 0xFFFFFFFFFFFFFFFF


def function_stream(seed: int, name: str) -> int:
    """runtime_c/call_main.c's function_stream: the seed mixed with the FNV-1a hash of the
    function's C name by one splitmix64 step (never 0, which xorshift64 would keep)."""
    h = 14695981039346656037
    for byte in name.encode():
        h = ((h ^ byte) * 1099511628211) & _MASK
    z = (seed + h + 0x9E3779B97F4A7C15) & _MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    z ^= z >> 31
    return z or 1


#: The input ctgen_call draws as a step length, in [0, 2^-5] s (runtime_c/call_main.c):
#: over a 2 s RK4 step an arm's flow amplifies float rounding to 1e-3 (planar2's step),
#: which says nothing of the code.
STEP_LENGTH_PORT = "h"


def call_inputs(functions: tuple, samples: int, parameters: tuple = (), seed: int = CALL_SEED) -> dict:
    """The inputs ctgen_call (runtime_c/call_main.c) evaluates every function at, in double.

    ctgen_call draws, for each function from its own xorshift64 stream
    (:func:`function_stream` of ``seed`` and the function's C name), sample by sample, each
    entry of each input k 2^-19 with k = x mod (2^21 + 1) - 2^20, but a step length (the
    input STEP_LENGTH_PORT) with k = x mod (2^14 + 1), in [0, 2^-5] s; the last input is
    ``p`` at its nominal values when the robot has one. The draws are exact in both precisions, so
    these are the inputs of every build, and a function's do not depend on the others.

    Parameters
    ----------
    functions : tuple of FunctionInfo
        Every generated function in header order (``GeneratedCode.functions``).
    samples : int
    parameters : tuple of (str, float)
        ``GeneratedCode.parameters``: the nominal ``p`` (empty when compiled in).
    seed : int

    Returns
    -------
    dict
        ``{quantity: [[input arrays, column-major] for each sample]}``.
    """
    nominal = np.array([value for _, value in parameters], dtype=float)
    drawn = {f.quantity: [] for f in functions}
    streams = {f.quantity: function_stream(seed, f.name) for f in functions}
    for _ in range(samples):
        for f in functions:
            state = streams[f.quantity]
            arguments = []
            for i, port in enumerate(f.inputs):
                if len(parameters) > 0 and i == len(f.inputs) - 1:
                    arguments.append(nominal)
                    continue
                values = []
                for _ in range(port.rows * port.cols):
                    state = _xorshift64(state)
                    if port.name == STEP_LENGTH_PORT:
                        values.append((state % 16385) / 524288.0)
                    else:
                        values.append((state % 2097153 - 1048576) / 524288.0)
                arguments.append(np.array(values))
            streams[f.quantity] = state
            drawn[f.quantity].append(arguments)
    return drawn


def task_condition(mobility: np.ndarray) -> float:
    """The condition number of the task-space mobility A = J_t M^-1 J_t^T (+ lambda^2 I)
    with its units divided out: cond_2(D A D), D = diag(A)^-1/2.

    A's rows are in m and rad: its plain cond_2 measures the ratio of an arm's inertias
    and lengths as well as its distance from a singularity (with its light wrist the Puma
    560 exceeds TASK_CONDITION_MAX at 162 of the 300 states of its validation against
    Pinocchio, scaled at 4). Scaled to a unit diagonal (Jacobi scaling, within a factor n
    of the best diagonal scaling, van der Sluis 1969), A is singular where and only where
    A is, and it predicts the rounding of Lambda relative to Lambda's largest entry: on
    the UR3 in float at most 0.33 eps cond where cond exceeds 1e3, where the plain cond_2
    overstates it up to a hundredfold (inputs of plain cond 1.2e4 and scaled cond 90).
    inf where A is not finite or a diagonal entry is not positive (a zero row of J_t:
    singular).
    """
    mobility = np.asarray(mobility, dtype=float)
    diagonal = np.diag(mobility)
    if not np.all(np.isfinite(mobility)) or not np.all(diagonal > 0):
        return np.inf
    scale = 1 / np.sqrt(diagonal)
    return float(np.linalg.cond(scale[:, None] * mobility * scale[None, :]))


def mobility_condition(task_inertia: np.ndarray, damping: float = 0.0) -> float:
    """:func:`task_condition` of A + damping^2 I, A = J_t M^-1 J_t^T = Lambda^-1, from
    Lambda in double (inf where Lambda is not finite or not invertible: A singular)."""
    task_inertia = np.asarray(task_inertia, dtype=float)
    if not np.all(np.isfinite(task_inertia)):
        return np.inf
    try:
        mobility = np.linalg.inv(task_inertia)
    except np.linalg.LinAlgError:
        return np.inf
    return task_condition(mobility + damping**2 * np.eye(len(task_inertia)))


def task_conditions(generated_dir: Path, robot: str, functions: tuple, samples: int,
                    parameters: tuple = ()) -> dict:
    """:func:`task_condition` of J_t M^-1 J_t^T (+ lambda^2 I) at every ctgen_call input of
    each function of TASK_INERTIA_QUANTITIES: ``{(<robot>_<quantity>, 0): array over samples}``.

    Computed on the host in double from the generated Lambda at the same q (the inputs
    are reproduced by :func:`call_inputs`), so it depends on neither build compared.
    """
    present = {f.quantity: f for f in functions if f.quantity in TASK_INERTIA_QUANTITIES}
    if "Lambda" not in present:
        return {}
    task_inertia = host.load_library(generated_dir, robot, ("Lambda",))["Lambda"]
    inputs = call_inputs(functions, samples, parameters)
    conditions = {}
    for quantity, f in present.items():
        names = [port.name for port in f.inputs]
        damping = TASK_INERTIA_QUANTITIES[quantity][0]
        conditions[(f"{robot}_{quantity}", 0)] = np.array([
            mobility_condition(task_inertia(args[names.index("q")])[0],
                               float(args[names.index(damping)][0]) if damping else 0.0)
            for args in inputs[quantity]])
    return conditions


@dataclass(frozen=True)
class ConditionedDifference:
    """One output port through (J_t M^-1 J_t^T + lambda^2 I)^-1, judged on its conditioning.

    Attributes
    ----------
    key : (str, int)
        Function and output port.
    compared, set_aside : int
        Inputs judged, and inputs set aside as near-singular (cond > TASK_CONDITION_MAX).
    worst : float
        The largest relative difference at a compared input divided by what is allowed
        there, CROSS_RUN_RTOL + CONDITION_ULPS eps cond: passed when at most 1.
    difference, condition : float
        The relative difference and cond at that input.
    """

    key: tuple
    compared: int
    set_aside: int
    worst: float
    difference: float
    condition: float

    @property
    def passed(self) -> bool:
        return self.worst <= 1.0


def allowed_difference(real: str, condition) -> np.ndarray:
    """What two builds in ``real`` may differ by, relative, in a result of condition ``condition``:
    CROSS_RUN_RTOL plus CONDITION_ULPS units of rounding amplified by the condition."""
    return CROSS_RUN_RTOL[real] + CONDITION_ULPS * MACHINE_EPSILON[real] * np.asarray(condition, dtype=float)


def judge_conditioned(differences: np.ndarray, conditions: np.ndarray, real: str, key: tuple) -> ConditionedDifference:
    """Set aside the inputs with cond > TASK_CONDITION_MAX; judge the rest against
    :func:`allowed_difference` (a non-finite difference at a compared input fails)."""
    kept = conditions <= TASK_CONDITION_MAX
    if not kept.any():
        return ConditionedDifference(key, 0, len(conditions), 0.0, 0.0, np.nan)
    differences, conditions = differences[kept], conditions[kept]
    ratio = np.where(np.isfinite(differences), differences, np.inf) / allowed_difference(real, conditions)
    at = int(np.argmax(ratio))
    return ConditionedDifference(key, int(kept.sum()), int((~kept).sum()), float(ratio[at]),
                                 float(differences[at]), float(conditions[at]))


def compare_calls(reference_output: str, other_output: str, real: str, conditions: dict) -> tuple:
    """Two ctgen_call runs in ``real`` compared: the worst port of the plainly judged ones
    and the conditioned ports (the keys of ``conditions``) judged on their conditioning.

    Returns
    -------
    ((function, port), worst relative difference) of the ports held to CROSS_RUN_RTOL, and
    a list of :class:`ConditionedDifference`, one per key of ``conditions``.
    """
    differences = sample_differences(reference_output, other_output)
    samples = len(next(iter(differences.values())))
    conditioned = []
    for key, condition in conditions.items():
        if key not in differences or len(condition) != samples:
            raise BuildError(f"{key[0]}: no ctgen_call output at the {len(condition)} inputs expected")
        conditioned.append(judge_conditioned(differences[key], condition, real, key))
    plain = {key: float(np.where(np.isfinite(d), d, np.inf).max()) for key, d in differences.items()
             if key not in conditions}
    return max(plain.items(), key=lambda item: item[1]), conditioned


#: Columns of a logged run compared on a common scale (docs/contracts.md, "CSV columns"): each
#: quantity's columns share one, and e<i> = qr<i> - q<i> is rounded relative to the
#: positions it is the difference of, so it shares the positions' scale, as an adaptive
#: law's s<i> = e'_i + Lambda e_i shares the velocities'; its theta_hat.<name> share one.
COLUMN_GROUPS = (("t",), ("q", "qr", "e"), ("dq", "s"), ("tau",), ("theta_hat",))


def _group(column: str) -> str:
    prefix = column.partition(".")[0] if column.startswith("theta_hat.") else column.rstrip("0123456789")
    for group in COLUMN_GROUPS:
        if prefix in group:
            return group[0]
    return column


def column_relative_difference(csv_a: str, csv_b: str) -> tuple[float, str, int]:
    """Worst max|a - b| / scale over the columns of two logged runs, the column where it
    is, and the number of values compared.

    The scale of a column is that of its quantity over every joint and the whole run
    (:data:`COLUMN_GROUPS`: max |q|, |qr| together for positions and errors, max |dq| for
    velocities, max |tau| of all joints for torques), so that a joint whose torque stays
    near zero is judged against the arm's torques, not against its own rounding.
    """
    a, b = parse_csv(csv_a), parse_csv(csv_b)
    if a.columns != b.columns or a.data.shape != b.data.shape:
        raise BuildError("the two runs logged different tables")
    magnitude = np.abs(b.data).max(axis=0)
    groups = [_group(c) for c in b.columns]
    group_scale = {g: max(m for m, h in zip(magnitude, groups) if h == g) for g in set(groups)}
    scale = np.maximum(np.array([group_scale[g] for g in groups]), np.finfo(float).tiny)
    relative = np.abs(a.data - b.data).max(axis=0) / scale
    worst = int(np.argmax(relative))
    return float(relative[worst]), b.columns[worst], int(a.data.size)


# -- ctgen build --------------------------------------------------------------------------


def grouped_sizes(sizes: dict, robot: str) -> dict:
    """:func:`library_sizes` with the generated functions' objects (``<robot>_*.o``, one
    per function) summed into one row, ``<robot>_*.o (<count>)``; the rest as they are."""
    generated = [s for name, s in sizes.items() if name.startswith(f"{robot}_") and name.endswith(".o")]
    row = Sizes(*(sum(getattr(s, f) for s in generated) for f in ("text", "data", "bss")))
    rest = {name: s for name, s in sizes.items() if not (name.startswith(f"{robot}_") and name.endswith(".o"))}
    return {f"{robot}_*.o ({len(generated)})": row, **rest}


#: What a firmware's control loop calls in the firmware library: the binding's set-up and
#: the controller step (README's example).
CONTROLLER_STEP_SYMBOLS = ("ctgen_robot_init", "ctgen_robot_controller", "ctgen_controller_step")


def controller_step_link(built: TargetBuild, quantities: tuple) -> tuple[Sizes, tuple]:
    """What a firmware that calls CONTROLLER_STEP_SYMBOLS links from the firmware library
    (a relocatable link that pulls only the archive members those need; libm and the
    compiler runtime aside): its sizes and the generated functions in it."""
    linked = built.folder / "controller_step.o"
    host.run_tool([built.target.cc, "-nostdlib", "-r", *(f"-Wl,-u,{s}" for s in CONTROLLER_STEP_SYMBOLS),
                    str(built.firmware_library), "-o", str(linked)])
    text, data, bss = (int(v) for v in host.run_tool([built.target.size_tool, str(linked)]).splitlines()[1].split()[:3])
    defined = _defined_symbols(built.target, str(linked))
    return Sizes(text, data, bss), tuple(q for q in quantities if f"{built.robot}_{q}" in defined)


def _sizes_lines(built: TargetBuild, quantities: tuple) -> list[str]:
    sizes = grouped_sizes(library_sizes(built.target, built.firmware_library), built.robot)
    lines = [(f"{built.firmware_library.name} ({built.real}): text, data, bss in bytes; a program links "
              "only the functions it calls"),
             f"  {'object':<22} {'text':>7} {'data':>6} {'bss':>6}"]
    for name, s in sizes.items():
        lines.append(f"  {name:<22} {s.text:>7} {s.data:>6} {s.bss:>6}")
    step, linked = controller_step_link(built, quantities)
    lines.append(f"  a controller step links {step.text} bytes of text, {step.data} data, {step.bss} bss "
                 f"({len(linked)} of the {len(quantities)} generated functions: {' '.join(linked)})")
    if not built.target.semihosting:
        return lines  # a hosted C library provides memset and friends; nothing to check
    calls = external_calls(built.target, built.firmware_library)
    for kind in ("libm", "compiler runtime", "other"):
        lines.append(f"  calls into {kind}: {' '.join(calls[kind]) or '(none)'}")
    if calls["other"]:
        raise BuildError(f"{built.firmware_library.name} calls {' '.join(calls['other'])}, "
                         "which is neither libm nor the compiler runtime")
    return lines


def conditioned_line(result: ConditionedDifference, real: str) -> str:
    """One port of :func:`compare_calls` judged on its conditioning, as ``ctgen build`` prints it."""
    name = result.key[0] + ("" if result.key[1] == 0 else f" (output {result.key[1]})")
    quantity = result.key[0].rsplit("_", 1)[-1]  # <robot>_Lambda, <robot>_osc
    matrix = TASK_INERTIA_QUANTITIES[quantity][1] if quantity in TASK_INERTIA_QUANTITIES else "its matrix"
    head = (f"  {name} by cond({matrix}), unit diagonal: {result.set_aside} of "
            f"{result.compared + result.set_aside} inputs set aside as near-singular (cond > {TASK_CONDITION_MAX:g})")
    if result.compared == 0:
        return head + "; none compared"
    return (head + f"; nearest its tolerance {CROSS_RUN_RTOL[real]:g} + {CONDITION_ULPS} eps cond: "
            f"{result.difference:.3e} at cond {result.condition:.2e} (tolerance "
            f"{float(allowed_difference(real, result.condition)):.1e}) {'ok' if result.passed else 'FAILED'}")


def call_comparison_lines(label: str, reference_output: str, other_output: str, real: str,
                          conditions: dict) -> list[str]:
    """The lines ``ctgen build --run`` prints for two ctgen_call runs in ``real``: the worst
    difference of the functions held to CROSS_RUN_RTOL, then one line per function judged
    on its conditioning (:func:`compare_calls`)."""
    ((name, _port), worst), conditioned = compare_calls(reference_output, other_output, real, conditions)
    verdict = "ok" if worst <= CROSS_RUN_RTOL[real] else "FAILED"
    below = f"; {', '.join(r.key[0] for r in conditioned)} below" if conditioned else ""
    lines = [f"{label}, every generated function at {PRECISION_SAMPLES} inputs: "
             f"worst relative difference {worst:.3e} ({name}{below}) {verdict}"]
    return lines + [conditioned_line(result, real) for result in conditioned]


#: The closed loops ``build --run`` runs on the target and on the host, each (label, ctgen_sim
#: arguments): Example 3.4-1, then the adaptive laws and a robust law (1 s each: their own
#: state, the measured accelerations and the robust term on the target), when the robot has them.
CROSS_RUNS = (("Example 3.4-1", ("--controller", "ct_pd")),
              ("slotine_li", ("--controller", "slotine_li", "--duration", "1")),
              ("adaptive_ct", ("--controller", "adaptive_ct", "--duration", "1")),
              ("robust_ct", ("--controller", "robust_ct", "--rho", "5", "--duration", "1")))


def _cross_run_lines(built: TargetBuild, reference: TargetBuild, csv_dir: Path, label: str,
                     arguments: list) -> list[str]:
    """One closed loop on the target and, unless the target is the host, on the host reference
    build (same precision), compared column by column. The CSV comes through stdout, which
    semihosting carries too."""
    stem = "" if label.startswith("Example") else f"-{label}"
    target_csv = csv_dir / f"{built.target.name}{stem}.csv"
    target_text = run_program(built, built.simulator, arguments)
    write_text(target_csv, target_text)
    where = f"under {built.target.runner[0]}" if built.target.runner else "natively"
    lines = [f"ran {label} ({built.real}) {where}: wrote {target_csv}"]
    if reference is built:
        return lines
    tolerance = CROSS_RUN_RTOL[built.real]
    host_csv = csv_dir / f"host-reference-{built.real}{stem}.csv"  # kept beside the target's, to compare by hand
    host_text = run_program(reference, reference.simulator, arguments)
    write_text(host_csv, host_text)
    worst, column, count = column_relative_difference(target_text, host_text)
    verdict = "ok" if worst <= tolerance else "FAILED"
    in_column = f" in column {column}" if worst > 0 else ""
    return lines + [f"{built.target.name} vs host CSV ({host_csv.name}): worst relative difference {worst:.3e}"
                    f"{in_column} over {count} values (tolerance {tolerance:g}) {verdict}"]


def _run_lines(built: TargetBuild, reference: TargetBuild, csv_dir: Path, conditions: dict,
               quantities: tuple) -> list[str]:
    """The closed loops of CROSS_RUNS the robot has (``quantities``: its generated functions)
    and every generated function, on the target and on the host reference build, compared;
    ``conditions`` (:func:`task_conditions`) for the task-space quantities."""
    lines = []
    for label, arguments in CROSS_RUNS:
        if arguments[1] in quantities:
            lines += _cross_run_lines(built, reference, csv_dir, label, list(arguments))
    if reference is built:
        return lines
    arguments = [str(PRECISION_SAMPLES), str(CALL_SEED)]
    return lines + call_comparison_lines(f"{built.target.name} vs host",
                                         run_program(reference, reference.caller, arguments),
                                         run_program(built, built.caller, arguments), built.real, conditions)


def precision_report(double_build: TargetBuild, float_build: TargetBuild, samples: int) -> list[str]:
    errors = call_differences(run_program(double_build, double_build.caller, [str(samples)]),
                              run_program(float_build, float_build.caller, [str(samples)]))
    lines = [f"float vs double, {samples} seeded random inputs, worst relative error:"]
    lines += [f"  {name + ('' if port == 0 else f' (output {port})'):<28} {err:.3e}"
              for (name, port), err in errors.items()]
    return lines


def build_target(spec: RobotSpec, target: Target, reals: tuple, out: Path, run: bool) -> list[str]:
    """Generate ``spec`` into ``out/<robot>``, build every precision in ``reals`` into
    ``out/<real>``; sizes for every build; with ``run``, the target against the host;
    for float on a target that runs (the host, or any with ``run``), the float-versus-double
    error of every function, measured on that target."""
    with progress.stage(f"deriving and emitting {spec.name}'s C"):
        code = generate(spec)
    generated = out / spec.name
    code.write(generated, force=True)  # build products, regenerated at will
    sources = [name for name in code.files if name.endswith(".c")]
    lines = [f"wrote {generated} (CMakeLists.txt, {spec.name}.h, {len(sources)} sources {spec.name}_<quantity>.c)"]
    conditions = None
    for real in reals:
        with progress.stage(f"building {target.name} ({real}): {len(sources)} generated sources and the runtime"):
            built = make_target(target, real, generated, spec.name, out / real)
        lines.append(f"built {target.name} ({real}) with {target.cc}: " + ", ".join(
            str(p) for p in (built.firmware_library, built.simulator, built.caller) if p.exists()))
        lines += _sizes_lines(built, code.quantities)
        if run:
            with progress.stage(f"building the host reference ({real})"):
                host = built if target.name == "host" else make_target(
                    TARGETS["host"], real, generated, spec.name, out / f"host-reference-{real}")
            if host is not built and conditions is None:  # the same inputs in every precision
                conditions = task_conditions(generated, spec.name, code.functions, PRECISION_SAMPLES,
                                             code.parameters)
            with progress.stage(f"running {target.name} ({real}) against the host: every function, "
                                f"{len(CROSS_RUNS)} closed loops"):
                lines += _run_lines(built, host, out / real, conditions, code.quantities)
        if real == "float" and (run or not target.runner):
            with progress.stage(f"float against double on {target.name}"):
                double = make_target(target, "double", generated, spec.name, out / "double")
                lines += precision_report(double, built, PRECISION_SAMPLES)
    return lines
